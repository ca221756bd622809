"""Elementary statistics of recorded time series (t in s, arrays of equal length): RMS,
max |x|, convergence and settling times, total variation per second, steps, overshoot
after a segment switch, the zero-order-hold integral, samples aligned by stamp. Their
definitions are auv_eval.metrics' (docs/compare.md)."""

import math

import numpy as np

NAN = math.nan


def time_and_signal(t, x):
    """t and x as float arrays; ValueError unless both are 1-D of equal length."""
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    if t.shape != x.shape or t.ndim != 1:
        raise ValueError(f'time and signal must be 1-D of equal length, got {t.shape} and '
                         f'{x.shape}')
    return t, x


def rms(x):
    """Root mean square of the samples; NaN for no samples."""
    x = np.asarray(x, dtype=float)
    return float(np.sqrt(np.mean(x * x))) if x.size else NAN


def max_abs(x):
    """max |x|; NaN for no samples."""
    x = np.asarray(x, dtype=float)
    return float(np.max(np.abs(x))) if x.size else NAN


def mean(x):
    """Mean of the samples; NaN for no samples."""
    x = np.asarray(x, dtype=float)
    return float(np.mean(x)) if x.size else NAN


def convergence_time(t, error_norm, band, hold):
    """First t_i with error_norm <= band on every sample of [t_i, t_i + hold] (cut at the
    end of the run); NaN if there is none."""
    t, e = time_and_signal(t, error_norm)
    inside = e <= band
    n = len(t)
    # For each i, the index of the next sample outside the band (n if none).
    next_out = np.full(n + 1, n)
    for i in range(n - 1, -1, -1):
        next_out[i] = next_out[i + 1] if inside[i] else i
    for i in range(n):
        if not inside[i]:
            continue
        j = next_out[i]
        if j == n or t[j] > t[i] + hold:
            return float(t[i])
    return NAN


def settling_time(t, error, band, t_start, t_end):
    """Time from t_start until |error| enters the band and stays in it up to t_end
    (samples with t_start <= t < t_end, or <= t_end when t_end is the last sample):
    0 if it never leaves it, NaN if it is outside at the last sample or has no samples."""
    t, e = time_and_signal(t, error)
    if t.size == 0:
        return NAN
    before_end = (t <= t_end) if t_end >= t[-1] else (t < t_end)
    window = (t >= t_start) & before_end
    tw, ew = t[window], np.abs(e[window])
    if tw.size == 0:
        return NAN
    outside = np.nonzero(ew > band)[0]
    if outside.size == 0:
        return 0.0
    last = outside[-1]
    if last == tw.size - 1:
        return NAN
    return float(tw[last + 1] - t_start)


def total_variation_rate(t, x):
    """sum |x_{k+1} - x_k| / (t_last - t_first): units of x per s; NaN below 2 samples."""
    t, x = time_and_signal(t, x)
    if t.size < 2 or t[-1] <= t[0]:
        return NAN
    return float(np.sum(np.abs(np.diff(x))) / (t[-1] - t[0]))


def total_variation_rate_on(t, x, keep):
    """Total variation per second over the stretches where `keep` holds: the sum of
    |x_{k+1} - x_k| for k, k+1 both kept, over the kept time; NaN if nothing is kept."""
    t, x = time_and_signal(t, x)
    keep = np.asarray(keep, dtype=bool)
    both = keep[:-1] & keep[1:]
    duration = float(np.sum(np.diff(t)[both]))
    if duration <= 0.0:
        return NAN
    return float(np.sum(np.abs(np.diff(x))[both]) / duration)


def step_count(x, threshold):
    """The number of k with |x_k - x_{k-1}| >= threshold."""
    x = np.asarray(x, dtype=float)
    return int(np.sum(np.abs(np.diff(x)) >= threshold)) if x.size > 1 else 0


def steady_tracking_mask(t, t_converge, switch_times, transient_s):
    """True where the run is in steady tracking: after convergence and not within
    [t_switch - 1 s, t_switch + transient_s) of a segment switch."""
    t = np.asarray(t, dtype=float)
    keep = t >= t_converge if math.isfinite(t_converge) else np.zeros(t.shape, bool)
    for ts in switch_times:
        keep &= ~((t >= ts - 1.0) & (t < ts + transient_s))
    return keep


def zoh_integral(t, x):
    """Integral of x dt with x held from each sample to the next (the plant holds a
    command for one period): sum x_k (t_{k+1} - t_k)."""
    t, x = time_and_signal(t, x)
    if t.size < 2:
        return 0.0
    return float(np.sum(x[:-1] * np.diff(t)))


def switch_indices(segment):
    """Sample indices k where the segment index differs from sample k-1."""
    seg = np.rint(np.asarray(segment, dtype=float))
    return (np.nonzero(np.diff(seg) != 0)[0] + 1).tolist()


def overshoot_after_switch(t, error, k, window, t_next=math.inf):
    """(peak, before, overshoot) of |error| after the switch at sample k: peak over
    t_k <= t <= min(t_k + window, t_next), before = |error[k-1]|,
    overshoot = max(0, peak - before)."""
    t, e = time_and_signal(t, error)
    if not 1 <= k < t.size:
        raise ValueError(f'switch index {k} outside 1..{t.size - 1}')
    t_stop = min(t[k] + window, t_next)
    sel = (t >= t[k]) & (t <= t_stop)
    peak = float(np.max(np.abs(e[sel])))
    before = float(abs(e[k - 1]))
    return peak, before, max(0.0, peak - before)


def align(a, b):
    """Indices (ia, ib) of the samples of Series a and b with equal stamps."""
    _common, ia, ib = np.intersect1d(a.stamp_ns, b.stamp_ns, assume_unique=True,
                                     return_indices=True)
    return ia, ib
