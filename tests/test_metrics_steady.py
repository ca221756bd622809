"""Chattering in steady tracking: fin total variation away from the start and from
segment-switch transients (known answers)."""

import math

import numpy as np
import pytest

from auv_eval.signal_stats import steady_tracking_mask, total_variation_rate_on


def test_steady_mask_drops_before_convergence_and_switch_transients():
    t = np.arange(0.0, 100.0, 0.5)
    keep = steady_tracking_mask(t, 20.0, [50.0], 15.0)
    assert not keep[t < 20.0].any()
    assert not keep[(t >= 49.0) & (t < 65.0)].any()
    assert keep[(t >= 20.0) & (t < 49.0)].all() and keep[t >= 65.0].all()
    assert not steady_tracking_mask(t, math.nan, [], 15.0).any()


def test_total_variation_on_kept_stretches_only():
    t = np.arange(0.0, 10.0, 1.0)          # 10 samples, 1 s apart
    x = np.array([0, 1, 0, 1, 0, 5, 0, 0, 0, 0], dtype=float)
    keep = np.array([1, 1, 1, 1, 1, 0, 0, 1, 1, 1], dtype=bool)
    # Kept pairs: (0,1)..(3,4) with variation 4 over 4 s, (7,8),(8,9) with 0 over 2 s.
    assert total_variation_rate_on(t, x, keep) == pytest.approx(4.0 / 6.0)
    assert math.isnan(total_variation_rate_on(t, x, np.zeros(10, bool)))
