"""The metric definitions on synthetic arrays with answers known by hand."""

import math

import numpy as np
import pytest

from auv_bag.bag_reader import RunData, Series
from auv_eval.compute import compute_metrics
from auv_eval.metrics import MetricSettings
from auv_eval.signal_stats import (convergence_time, max_abs, overshoot_after_switch, rms,
                                   settling_time, switch_indices, total_variation_rate,
                                   zoh_integral)


def test_rms_and_max():
    assert rms([3.0, -4.0]) == pytest.approx(math.sqrt(12.5))
    assert rms(np.ones(7) * -2.0) == pytest.approx(2.0)
    assert max_abs([1.0, -5.0, 2.0]) == 5.0
    assert math.isnan(rms([])) and math.isnan(max_abs([]))


def test_convergence_time_needs_the_hold():
    t = np.arange(0.0, 30.0, 0.5)
    e = np.full_like(t, 5.0)
    e[(t >= 4.0) & (t < 6.0)] = 0.5        # enters at 4 s, leaves again at 6 s
    e[t >= 10.0] = 0.2                     # enters for good at 10 s
    assert convergence_time(t, e, band=1.0, hold=5.0) == 10.0
    assert convergence_time(t, e, band=1.0, hold=1.0) == 4.0   # 2 s inside is enough
    assert math.isnan(convergence_time(t, np.full_like(t, 2.0), band=1.0, hold=1.0))


def test_settling_time_enter_and_stay():
    t = np.arange(0.0, 20.0, 0.1)
    e = 2.0 * np.exp(-t)                   # |e| <= 0.5 from t = ln 4 = 1.386 s on
    ts = settling_time(t, e, band=0.5, t_start=0.0, t_end=t[-1])
    assert ts == pytest.approx(1.4)        # first sample after ln 4
    # A later excursion outside the band moves the settling time past it.
    e2 = e.copy()
    e2[(t > 5.0) & (t < 6.0)] = 0.8
    assert settling_time(t, e2, 0.5, 0.0, t[-1]) == pytest.approx(6.0)
    # Measured from a later start (a switch at 3 s): already inside -> 0.
    assert settling_time(t, e, 0.5, 3.0, t[-1]) == 0.0
    # Outside at the end of the interval: not settled.
    assert math.isnan(settling_time(t, e, 0.5, 0.0, 1.0))


def test_overshoot_after_a_switch():
    t = np.arange(0.0, 100.0, 1.0)
    y = np.zeros_like(t)
    y[:50] = 0.3                           # before the switch at k = 50: |y| = 0.3
    y[50:] = 0.3 + 2.0 * np.exp(-(t[50:] - 55.0) ** 2 / 4.0)   # peak 2.3 at 55 s
    peak, before, over = overshoot_after_switch(t, -y, 50, window=30.0)
    assert (peak, before) == (pytest.approx(2.3), 0.3)
    assert over == pytest.approx(2.0)
    # A window that ends before the peak sees less of it.
    _peak, _before, short = overshoot_after_switch(t, y, 50, window=3.0)
    assert short == pytest.approx(2.0 * math.exp(-1.0))
    # The next switch ends the window too.
    assert overshoot_after_switch(t, y, 50, window=30.0, t_next=52.0)[2] == pytest.approx(
        2.0 * math.exp(-9.0 / 4.0))
    # Decreasing error: no overshoot.
    assert overshoot_after_switch(t, np.linspace(3, 0, t.size), 50, 30.0)[2] == 0.0
    with pytest.raises(ValueError, match='switch index'):
        overshoot_after_switch(t, y, 0, 30.0)


def test_total_variation_and_zoh_integral():
    t = np.arange(0.0, 10.1, 0.1)          # 10 s
    chatter = 0.01 * (-1.0) ** np.arange(t.size)   # jumps of 0.02 rad every 0.1 s
    assert total_variation_rate(t, chatter) == pytest.approx(100 * 0.02 / 10.0)
    smooth = np.sin(2 * np.pi * t / 10.0)  # one period: TV = 4
    assert total_variation_rate(t, smooth) == pytest.approx(0.4, rel=1e-3)
    assert zoh_integral(t, np.full_like(t, 3.0)) == pytest.approx(30.0)
    assert zoh_integral([0.0, 1.0, 3.0], [2.0, 5.0, 100.0]) == pytest.approx(2.0 + 10.0)
    assert switch_indices([0, 0, 1, 1, 1, 2, 2.0000001]) == [2, 5]
    with pytest.raises(ValueError, match='equal length'):
        total_variation_rate([0.0, 1.0], [1.0])


def _series(t, **fields):
    return Series(np.rint(np.asarray(t) * 1e9).astype(np.int64),
                  {k: np.asarray(v, dtype=float) for k, v in fields.items()})


def test_compute_metrics_on_a_made_up_run():
    dt = 0.1
    t = np.arange(0.0, 100.0, dt)
    seg = np.where(t < 50.0, 0.0, 1.0)
    y = 5.0 * np.exp(-t / 2.0) + np.where(t >= 50.0, 1.2 * np.exp(-(t - 50.0)), 0.0)
    y += np.where(t >= 25.0, 0.05, 0.0)    # steady 0.05 m on both segments
    z = np.zeros_like(t)
    x = np.zeros_like(t)
    errors = _series(t, x_e=x, y_e=y, z_e=z, segment=seg, u_F=np.ones_like(t),
                     s=t, path_length=np.full_like(t, 200.0))
    # Segment 0 is an arc (r_F != 0), segment 1 a line.
    target = _series(t, q_F=np.zeros_like(t), r_F=np.where(seg == 0, 0.1, 0.0))
    water = _series(t, u_r=np.full_like(t, 0.9))
    reference = _series(t, u_rd=np.ones_like(t))
    stern = np.where(np.arange(t.size) % 2 == 0, 0.1, -0.1)
    act = _series(t, propeller=np.full_like(t, -100.0), stern_plane=stern,
                  rudder=np.zeros_like(t))
    wrench = _series(t, X_tau=np.full_like(t, -4.0))
    status = _series(t, steps=np.arange(t.size), missed_deadlines=np.where(t > 60, 3.0, 0.0),
                     real_time_factor=np.full_like(t, 12.0))
    run = RunData(name='made_up', bag_dir='-', series={
        'path/errors': errors, 'target': target, 'water_velocity': water,
        'guidance/reference': reference, 'actuator_state': act, 'actuator_cmd': act,
        'wrench_cmd': wrench, 'plant/status': status})
    s = MetricSettings(converge_band_m=1.0, converge_hold_s=10.0, settle_band_m=0.5,
                       overshoot_window_s=30.0, steady_fraction=0.5)
    m = compute_metrics(run, s)
    # |P_e1| = y = 5 exp(-t/2) <= 1 (before 25 s) from t = 2 ln 5 = 3.22 s -> sample 3.3 s;
    # the bump after the switch (1.25 m) leaves the band but 10 s have passed by then.
    assert m.t_converge_s == pytest.approx(3.3)
    # Into 0.5 m at 2 ln 10 = 4.61 s -> 4.7 s, and it stays there until the switch.
    assert m.settling_start_s == pytest.approx(4.7)
    assert m.switches_count == 1
    sw = m.switches[0]
    assert sw['t_s'] == pytest.approx(50.0) and (sw['from_segment'], sw['to_segment']) == (0, 1)
    assert sw['overshoot_y_m'] == pytest.approx(1.2, abs=1e-9)
    assert sw['settling_s'] == pytest.approx(math.log(1.2 / 0.45), abs=dt)
    assert m.max_overshoot_y_m == pytest.approx(1.2, abs=1e-9)
    assert m.max_overshoot_z_m == 0.0
    # Steady errors only on the line (segment 1), over its last half (75 - 100 s).
    assert [d['segment'] for d in m.line_segments] == [1]
    assert m.line_segments[0]['t_from_s'] == pytest.approx(75.0)
    assert m.steady_y_mean_m == pytest.approx(0.05, abs=1e-9)
    assert m.steady_y_max_m == pytest.approx(0.05, abs=1e-9)
    assert m.rms_y_e_m == pytest.approx(rms(y))
    assert m.max_y_e_conv_m == pytest.approx(1.25, abs=1e-9)
    assert m.speed_error_mean_mps == pytest.approx(-0.1)
    assert m.speed_error_rms_mps == pytest.approx(0.1)
    assert m.path_fraction == pytest.approx(99.9 / 200.0)
    assert m.stern_plane_rms_rad == pytest.approx(0.1)
    assert m.stern_plane_tv_radps == pytest.approx(0.2 * (t.size - 1) / t[-1])
    assert m.propeller_mean_radps == 100.0
    assert m.x_tau_abs_integral_ns == pytest.approx(4.0 * t[-1])
    assert (m.missed_deadlines, m.real_time_factor) == (3.0, 12.0)
    # What the run lacks is NaN with a note, not an error.
    assert math.isnan(m.alpha_hat_error_rms_rad)
    assert any('alpha estimate' in n for n in m.notes)
    assert math.isnan(m.target_speed_error_rms_mps)


def test_bad_settings_are_rejected():
    with pytest.raises(ValueError, match='settle_band_m'):
        MetricSettings(settle_band_m=0.0)
    with pytest.raises(ValueError, match='steady_fraction'):
        MetricSettings(steady_fraction=1.5)
