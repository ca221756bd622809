"""The actuator-activity metrics (auv_eval.metrics, docs/compare.md) on made-up series
with answers known by hand, and a run with the sensor model judged on the truth."""

import math

import numpy as np
import pytest

from auv_bag.bag_reader import RunData, Series
from auv_eval.compute import compute_metrics, truth_view
from auv_eval.metrics import MetricSettings
from auv_eval.signal_stats import step_count
from auv_path.error_model import tracking_errors

DT = 0.1
RPM = 2.0 * math.pi / 60.0
SCENARIO = {'/**': {'ros__parameters': {'vehicle': {
    'prop_rpm_max': 1525.0, 'fin_angle_max_deg': 13.6, 'prop_rpm_rate_max': 1000.0,
    'fin_rate_max_deg_s': 30.0}}},
    '/**/autopilot': {'ros__parameters': {'actuators': {'reverse_thrust': False}}}}


def _series(t, **fields):
    return Series(np.rint(np.asarray(t) * 1e9).astype(np.int64),
                  {k: np.asarray(v, dtype=float) for k, v in fields.items()})


def test_step_count():
    x = np.array([0.0, 500.0, 600.0, 100.0, 100.0, 1525.0]) * RPM
    assert step_count(x, 500.0 * RPM * (1 - 1e-12)) == 3     # +500, -500, +1425
    assert step_count(x, 501.0 * RPM) == 1
    assert step_count(x[:1], 1.0) == 0


def made_up(t_end=120.0):
    """Commanded rudder: still until 60 s, then a 1 deg square wave flipping every
    instant (10 deg/s of travel); stern plane: a 2 deg/s ramp all along; the propeller
    command bangs between 0 and 1525 rpm every 10 instants after 60 s; the actual
    actuators follow the commands at half their amplitude."""
    t = np.arange(0.0, t_end + 1e-9, DT)
    late = t >= 60.0
    rudder = np.where(late, math.radians(1.0) * (np.arange(t.size) % 2), 0.0)
    stern = math.radians(2.0) * t * 0.01
    prop = np.where(late & ((np.arange(t.size) // 10) % 2 == 1), 1525.0 * RPM, 0.0)
    cmd = _series(t, propeller=prop, stern_plane=stern, rudder=rudder)
    act = _series(t, propeller=0.5 * prop, stern_plane=0.5 * stern, rudder=0.5 * rudder)
    errors = _series(t, x_e=np.zeros_like(t), y_e=np.where(t >= 100.0, 0.3, 0.1),
                     z_e=np.where(t >= 100.0, 0.4, 0.0), segment=np.zeros_like(t))
    return RunData(name='made_up', bag_dir='-', scenario=SCENARIO,
                   series={'path/errors': errors, 'actuator_cmd': cmd, 'actuator_state': act})


def test_activity_metrics_of_a_made_up_run():
    m = compute_metrics(made_up(), MetricSettings())
    # after 60 s: 600 flips of 1 deg in 60 s
    assert math.degrees(m.rudder_cmd_tv_after_radps) == pytest.approx(10.0)
    assert math.degrees(m.rudder_tv_after_radps) == pytest.approx(5.0)
    assert math.degrees(m.stern_plane_cmd_tv_after_radps) == pytest.approx(0.02)
    assert math.degrees(m.stern_plane_tv_after_radps) == pytest.approx(0.01)
    # the whole run's travel counts the still first minute too
    assert math.degrees(m.rudder_cmd_tv_radps) == pytest.approx(600 / 120.0)
    # propeller: a step every 10 instants from 61 s to 120 s (0 -> 1525 -> 0 ...)
    assert m.propeller_steps == m.propeller_steps_after == 60
    # at a limit: always (0 and 1525 rpm are its limits)
    assert m.propeller_sat_share_after == 1.0
    # the actual propeller jumps 762.5 rpm in 0.1 s, above its 1000 rpm/s: rate-limited
    assert m.propeller_rate_limited_share_after == pytest.approx(60 / 600)
    assert m.rudder_sat_share_after == 0.0
    # a later settle time: only what is after it
    m2 = compute_metrics(made_up(), MetricSettings(activity_after_s=100.0))
    assert m2.propeller_steps == 60 and m2.propeller_steps_after == 20
    assert math.degrees(m2.rudder_cmd_tv_after_radps) == pytest.approx(10.0)
    # the mean distance to the path: hypot(y_e, z_e) over t >= tracking_after_s
    assert math.isnan(m.path_distance_mean_after_m)          # 150 s: after the run
    m3 = compute_metrics(made_up(), MetricSettings(tracking_after_s=100.0))
    assert m3.path_distance_mean_after_m == pytest.approx(0.5)
    m4 = compute_metrics(made_up(), MetricSettings(tracking_after_s=80.0))
    assert m4.path_distance_mean_after_m == pytest.approx((200 * 0.1 + 201 * 0.5) / 401)
    with pytest.raises(ValueError, match='tracking_after_s'):
        MetricSettings(tracking_after_s=math.nan)
    with pytest.raises(ValueError, match='activity_after_s'):
        MetricSettings(activity_after_s=-1.0)
    with pytest.raises(ValueError, match='prop_step_rpm'):
        MetricSettings(prop_step_rpm=0.0)


def test_a_run_with_the_truth_is_judged_on_it():
    """odometry and path/errors measured (0.3 m off to starboard); truth/odometry on the
    path: the metrics see the truth's errors, recomputed against the target."""
    t = np.arange(0.0, 30.0, DT)
    n = t.size
    x = t * 1.0
    target = _series(t, x=x, y=np.zeros(n), z=np.full(n, 5.0), theta_F=np.zeros(n),
                     psi_F=np.zeros(n), u_F=np.ones(n), q_F=np.zeros(n), r_F=np.zeros(n))
    true = _series(t, x=x - 0.2, y=np.full(n, 0.05), z=np.full(n, 5.1), phi=np.zeros(n),
                   theta=np.zeros(n), psi=np.full(n, 0.01), u=np.ones(n), v=np.zeros(n),
                   w=np.zeros(n), p=np.zeros(n), q=np.zeros(n), r=np.zeros(n))
    measured = _series(t, **{k: true[k] + (0.3 if k == 'y' else 0.0) for k in true.values})
    errors = _series(t, x_e=np.full(n, -0.2), y_e=np.full(n, 0.35), z_e=np.full(n, 0.1),
                     theta_e=np.zeros(n), psi_e=np.full(n, 0.01), s=x, segment=np.zeros(n),
                     path_length=np.full(n, 100.0))
    run = RunData(name='noisy', bag_dir='-', series={
        'path/errors': errors, 'target': target, 'odometry': measured,
        'truth/odometry': true})
    view = truth_view(run)
    assert view.series['odometry'] is true and run.series['odometry'] is measured
    e = view.series['path/errors']
    want = tracking_errors((x[7] - 0.2, 0.05, 5.1, 0.0, 0.0, 0.01), (x[7], 0.0, 5.0), 0.0, 0.0)
    assert (e['x_e'][7], e['y_e'][7], e['z_e'][7]) == pytest.approx(want[:3])
    assert e['y_e'][7] == pytest.approx(0.05) and np.array_equal(e['s'], x)
    m = compute_metrics(run)
    assert m.judged_on_truth == 1.0
    assert m.rms_y_e_m == pytest.approx(0.05) and m.rms_z_e_m == pytest.approx(0.1)
    # without the truth: the recorded errors
    del run.series['truth/odometry']
    m = compute_metrics(run)
    assert m.judged_on_truth == 0.0 and m.rms_y_e_m == pytest.approx(0.35)
