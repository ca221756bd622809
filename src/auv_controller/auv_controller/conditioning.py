"""What the BASMC does on measured data (docs/field.md): the switching terms'
boundary layers and the smoothing of the reference signals it differentiates.

Both are options of the paper's law (`basmc.layer_*`, `basmc.reference_time_constant`),
off at 0: then `switching` is the paper's sig(x) = tanh(k7 x / 2) and the reference goes
straight into the filtered differentiator, as in docs/method.md (10)-(12).
"""

import math


def switching(x, k7, layer):
    """The near-sign term of (10)-(12): the paper's tanh(k7 x / 2) when layer is 0, else
    tanh(x / layer). Inside the layer the term is a linear feedback of slope eps / layer
    (the paper's slope is eps k7 / 2): a wider layer is a lower gain on the noise of x and
    on the delay of the measurements; outside it the term is still the bounded eps sign(x)."""
    if layer > 0.0:
        return math.tanh(x / layer)
    return math.tanh(0.5 * k7 * x)


def smoothing_step(smoothed, x, dt, smoothing, started):
    """One channel of the low-pass of time constant `smoothing` (> 0, exact in dt) at one
    instant, floats in and out (a compiled loop can run this source): x on the first
    instant (started false), then a smoothed + (1 - a) x with a = exp(-dt / smoothing)
    (unchanged for dt = 0)."""
    if not started:
        return x
    if dt > 0.0:
        a = math.exp(-dt / smoothing)
        return a * smoothed + (1.0 - a) * x
    return smoothed
