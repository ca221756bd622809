"""A filtered differentiator for reference signals whose derivative nobody publishes.

It estimates the time derivative of a signal x(t) sampled at the control instants: a
first-order low-pass x_f with time constant T and the estimate

    D = clip((x - x_f) / T, -limit, limit),     x_f' = (x - x_f) / T

(the 'dirty derivative' s / (T s + 1)). For a ramp x = a t it settles to D = a exactly,
also in discrete time; a step of x gives a transient bounded by `limit` that decays with
T, so a jump of the reference (a path segment switch) cannot give an impulse.

Euler order of the protocol: each instant first advances x_f by dt with the derivative
computed at the previous instant, then computes D from the new x. Explicit Euler is
stable for dt < 2 T (check_time_step). The laws (auv_controller.basmc, .pid) call
dirty_derivative one channel at a time.
"""


def check_time_step(dt, time_constant):
    """ValueError unless 0 <= dt < 2 time_constant (explicit Euler's stability)."""
    if dt < 0.0:
        raise ValueError(f'time step must be >= 0, got {dt}')
    if dt >= 2.0 * time_constant:
        raise ValueError(f'time step {dt} s too long for the differentiator time constant '
                         f'{time_constant} s (explicit Euler needs dt < 2 T)')


def dirty_derivative(x_f, rate, x, dt, time_constant, limit, started):
    """One channel of the differentiator at one instant, floats in and out (a compiled
    loop can run this source): x_f advanced by dt with the previous instant's rate (set to
    x on the first instant, started false), then the new rate (x - x_f) / T and the
    estimate D, the rate clipped to +-limit. Returns (x_f, rate, D)."""
    if started:
        x_f = x_f + dt * rate
    else:
        x_f = x
    rate = (x - x_f) / time_constant
    return x_f, rate, min(max(rate, -limit), limit)
