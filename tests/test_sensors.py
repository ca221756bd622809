"""The sensor model (auv_dynamics.sensors, docs/sensors.md): its statistics, timing and
parameters; off = the paper bit for bit; the batch runner's measurements and truth."""

import math
import os
from collections import namedtuple

import numpy as np
import pytest

from auv_bringup.scenario import load_scenario
from auv_common.params import ConfigError, config_dir, node_defaults
from auv_dynamics.sensors import SensorConfig, SensorModel, wrap_angle

Out = namedtuple('Out', 'k eta nu nu_r')
T = 0.1
SENSORS_DIR = os.path.join(config_dir(), 'sensors')
PAPER = os.path.join(config_dir(), 'scenarios', 'paper_method1.yaml')


_DEFAULTS = {}


def model(seed=1, **settings):
    """A SensorModel of the defaults (all zero) with `settings` {'sensor.field': value}."""
    if not _DEFAULTS:
        _DEFAULTS.update(node_defaults('plant'))
    values = dict(_DEFAULTS)
    values['sensors.enabled'] = True
    values['sensors.seed'] = seed
    values.update({f'sensors.{k}': v for k, v in settings.items()})
    return SensorModel(SensorConfig.from_parameters(values), T)


def still(k, psi=0.3):
    return Out(k, (1.0, 2.0, 3.0, 0.01, 0.02, psi), (1.5, 0.1, 0.05, 0.01, 0.02, 0.03),
               (1.2, 0.0, 0.0, 0.01, 0.02, 0.03))


def run(m, n, truth=still):
    """(truth outputs, measurements) over n instants."""
    outs = [truth(k) for k in range(n)]
    return outs, [m.measure(o) for o in outs]


def test_white_noise_has_the_set_standard_deviations():
    m = model(**{'position.noise': 0.1, 'depth.noise': 0.05, 'attitude.noise_deg': 0.1,
                 'heading.noise_deg': 0.5, 'gyro.noise_deg_s': 0.2, 'dvl.noise': 0.02,
                 'water.noise': 0.03})
    outs, meas = run(m, 20000)
    eta = np.array([x.eta for x in meas]) - np.array([o.eta for o in outs])
    nu = np.array([x.nu for x in meas]) - np.array([o.nu for o in outs])
    nu_r = np.array([x.nu_r for x in meas]) - np.array([o.nu_r for o in outs])
    want = {'x': (eta[:, 0], 0.1), 'y': (eta[:, 1], 0.1), 'z': (eta[:, 2], 0.05),
            'phi': (eta[:, 3], math.radians(0.1)), 'theta': (eta[:, 4], math.radians(0.1)),
            'psi': (eta[:, 5], math.radians(0.5)), 'r': (nu[:, 5], math.radians(0.2)),
            'u': (nu[:, 0], 0.02), 'w': (nu[:, 2], 0.02), 'u_r': (nu_r[:, 0], 0.03)}
    for name, (error, sigma) in want.items():
        assert np.std(error) == pytest.approx(sigma, rel=0.03), name
        assert abs(np.mean(error)) < 4 * sigma / math.sqrt(len(error)), name
    # the gyro sample is the same in both messages; channels are independent
    assert np.array_equal(nu[:, 3:], nu_r[:, 3:])
    assert abs(np.corrcoef(eta[:, 0], eta[:, 1])[0, 1]) < 0.03


def test_a_bias_is_drawn_per_run_and_held():
    biases = []
    for seed in range(400):
        m = model(seed, **{'gyro.bias_sigma_deg_s': 0.5, 'depth.bias_sigma': 0.2})
        outs, meas = run(m, 50)
        gyro = np.array([x.nu[4] - o.nu[4] for x, o in zip(meas, outs)])
        assert np.ptp(gyro) < 1e-15      # no white noise set: the bias alone, constant
        biases.append((gyro[0], meas[0].eta[2] - 3.0))
    biases = np.array(biases)
    assert np.std(biases[:, 0]) == pytest.approx(math.radians(0.5), rel=0.1)
    assert np.std(biases[:, 1]) == pytest.approx(0.2, rel=0.1)
    assert abs(np.mean(biases[:, 1])) < 0.04


def test_position_drift_grows_as_a_random_walk():
    """Var(drift at t) = random_walk^2 t per axis: at 5 s and 20 s over 300 seeds."""
    ends = {50: [], 200: []}
    for seed in range(300):
        m = model(seed, **{'position.random_walk': 0.05})
        _, meas = run(m, 201)
        for k in ends:
            ends[k].append(meas[k].eta[0] - 1.0)
    for k, values in ends.items():
        assert np.var(values) == pytest.approx(0.05 ** 2 * k * T, rel=0.2), k
    assert np.var(ends[200]) > 3 * np.var(ends[50])


def moving(k):
    """1 m/s north-east at 45 deg."""
    d = k * T / math.sqrt(2.0)
    return Out(k, (d, d, 0.0, 0.0, 0.0, math.pi / 4), (1.0, 0.0, 0.0, 0.0, 0.0, 0.0),
               (1.0, 0.0, 0.0, 0.0, 0.0, 0.0))


def test_drift_with_distance_and_position_fixes():
    m = model(**{'position.drift_fraction': 0.01})
    outs, meas = run(m, 1001, moving)           # 100 m travelled
    error = [math.hypot(x.eta[0] - o.eta[0], x.eta[1] - o.eta[1]) for x, o in zip(meas, outs)]
    assert error[1000] == pytest.approx(1.0, rel=1e-9)   # 1 % of 100 m
    assert error[500] == pytest.approx(0.5, rel=1e-9)
    # a fix every 20 s resets the drift: never more than 1 % of 20 m (+ the fix's error)
    m = model(**{'position.drift_fraction': 0.01, 'position.fix_period': 20.0,
                 'position.fix_noise': 0.01})
    outs, meas = run(m, 1001, moving)
    error = [math.hypot(x.eta[0] - o.eta[0], x.eta[1] - o.eta[1]) for x, o in zip(meas, outs)]
    assert max(error) < 0.2 + 0.05
    assert max(error[150:200]) > 0.15              # it grows between fixes
    assert error[200] < 0.05                       # the fix at t = 20 s


def ramp(k):
    return Out(k, (float(k), 0.0, 2.0 * k, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 0.0, 0.0, 0.01 * k),
               (0.5 * k, 0.0, 0.0, 0.0, 0.0, 0.01 * k))


def test_rate_holds_and_latency_delays():
    m = model(**{'position.latency': 0.3, 'depth.rate': 2.0, 'gyro.rate': 5.0,
                 'gyro.latency': 0.1, 'water.rate': 1.0, 'water.latency': 0.5})
    _, meas = run(m, 60, ramp)
    x = [v.eta[0] for v in meas]
    assert x[:4] == [0.0] * 4 and x[3:] == [float(k - 3) for k in range(3, 60)]
    z = [v.eta[2] for v in meas]                  # 2 Hz: a new sample every 5 instants
    assert z == [2.0 * (k - k % 5) for k in range(60)]
    r = [v.nu[5] for v in meas]                   # 5 Hz, 0.1 s late
    assert r[0] == 0.0 and all(r[k] == pytest.approx(0.01 * (k - 1 - (k - 1) % 2))
                               for k in range(1, 60))
    u_r = [v.nu_r[0] for v in meas]               # 1 Hz, 0.5 s late
    assert u_r[:15] == [0.0] * 15 and u_r[15] == 5.0 and u_r[24] == 5.0 and u_r[25] == 10.0
    assert meas[20].nu[:3] == (0.0, 0.0, 0.0)     # untouched sensors give the truth


def test_dvl_noise_grows_with_speed_and_drops_out():
    def fast(k):
        return Out(k, (0.0,) * 6, (2.0, 0.0, 0.0, 0.0, 0.0, 0.0), (0.0,) * 6)
    m = model(**{'dvl.noise': 0.003, 'dvl.noise_fraction': 0.002, 'dvl.dropout': 0.3})
    _, meas = run(m, 20000, fast)
    u = np.array([v.nu[0] for v in meas])
    held = np.diff(u) == 0.0
    assert np.mean(held) == pytest.approx(0.3, abs=0.015)
    fresh = u[1:][~held]
    assert np.std(fresh) == pytest.approx(math.hypot(0.003, 0.004), rel=0.04)


def test_repeated_instants_give_the_same_measurement_and_order_is_checked():
    m = model(**{'position.noise': 1.0})
    first = m.measure(still(0))
    assert m.measure(still(0)) is first           # a re-published t_0
    m.measure(still(1))
    with pytest.raises(ValueError, match='instant 0 after 1'):
        m.measure(still(0))


def test_the_declared_depth_variance_is_bias_and_noise():
    assert model(**{'depth.noise': 0.03, 'depth.bias_sigma': 0.04}).depth_variance() == \
        pytest.approx(0.05 ** 2)
    assert model().depth_variance() == 0.0


def test_heading_is_wrapped():
    assert wrap_angle(math.pi + 0.1) == pytest.approx(-math.pi + 0.1)
    assert wrap_angle(math.pi) == pytest.approx(-math.pi)
    assert wrap_angle(0.5) == 0.5
    m = model(**{'heading.bias_sigma_deg': 0.0, 'heading.noise_deg': 1.0})
    _, meas = run(m, 500, lambda k: still(k, psi=math.pi - 1e-4))
    psi = np.array([v.eta[5] for v in meas])
    assert np.all((psi >= -math.pi) & (psi < math.pi)) and np.any(psi < 0)


def test_one_sensors_settings_leave_the_others_noise_unchanged():
    a = run(model(**{'position.noise': 0.1, 'heading.noise_deg': 0.5}), 50)[1]
    b = run(model(**{'position.noise': 0.1, 'heading.noise_deg': 0.5,
                     'gyro.noise_deg_s': 1.0, 'dvl.dropout': 0.5}), 50)[1]
    assert [v.eta for v in a] == [v.eta for v in b]
    c = run(model(2, **{'position.noise': 0.1, 'heading.noise_deg': 0.5}), 50)[1]
    assert [v.eta for v in a] != [v.eta for v in c]


@pytest.mark.parametrize('key, value, message', [
    ('sensors.dvl.dropout', 1.0, r'sensors.dvl.dropout must be in \[0, 1\)'),
    ('sensors.gyro.rate', 0.0, 'sensors.gyro.rate must be > 0, got 0.0'),
    ('sensors.position.noise', -0.1, 'sensors.position.noise must be >= 0'),
    ('sensors.seed', -1, 'sensors.seed must be >= 0'),
    ('sensors.enabled', 'yes', 'plant.sensors.enabled: expected bool'),
])
def test_bad_sensor_settings_are_refused_naming_the_key(key, value, message):
    with pytest.raises(ConfigError, match=message):
        load_scenario(PAPER, overrides={'plant': {key: value}})


def test_unknown_sensor_keys_are_refused(tmp_path):
    bad = tmp_path / 'bad.yaml'
    bad.write_text('/**/plant:\n  ros__parameters:\n    sensors:\n      dvl:\n'
                   '        noize: 0.1\n')
    with pytest.raises(ConfigError, match='noize'):
        load_scenario([PAPER, str(bad)])


# --- Through the batch runner ---
def batch(*layers, duration=None, **plant):
    from auv_batch.batch import BatchRun
    overrides = {'plant': plant} if plant else {}
    if duration is not None:
        overrides['runner'] = {'duration': duration, 'stop_at_path_end': False}
    scenario = load_scenario([PAPER] + [os.path.join(SENSORS_DIR, f) for f in layers],
                             overrides=overrides)
    return BatchRun(scenario, fast=False).run(
        bool(scenario.runner['stop_at_path_end']))


def test_off_and_a_noiseless_model_give_the_papers_trajectory_bit_for_bit():
    paper = batch(duration=40.0)
    off = batch('off.yaml', duration=40.0)
    silent = batch(duration=40.0, **{'sensors.enabled': True})   # every sensor exact
    for other in (off, silent):
        assert np.array_equal(paper.eta, other.eta)
        assert np.array_equal(paper.commands, other.commands)
    assert 'measured_eta' not in off.extra and 'measured_eta' in silent.extra


def test_presets_load_and_the_batch_sees_the_measurements(tmp_path):
    from auv_batch.batch import batch_metrics, run_data
    for name in sorted(os.listdir(SENSORS_DIR)):
        load_scenario([PAPER, os.path.join(SENSORS_DIR, name)])
    noisy = batch('white_0.1m.yaml', duration=40.0)
    again = batch('white_0.1m.yaml', duration=40.0)
    assert np.array_equal(noisy.eta, again.eta)            # seeded
    other = batch('white_0.1m.yaml', duration=40.0, **{'sensors.seed': 2})
    assert not np.array_equal(noisy.eta, other.eta)
    measured = noisy.extra['measured_eta']
    error = measured[1:, 0] - noisy.eta[:-1, 0]            # 0.1 s late, 0.1 m noise
    assert np.std(error) == pytest.approx(0.1, rel=0.15)
    assert abs(np.mean(measured[1:, 0] - noisy.eta[1:, 0])) > abs(np.mean(error))
    data = run_data(noisy)
    assert np.array_equal(data.get('truth/odometry')['x'], noisy.eta[:, 0])
    assert np.array_equal(data.get('odometry')['x'], measured[:, 0])
    metrics = batch_metrics(noisy)
    assert metrics.judged_on_truth == 1.0


def test_sensor_presets_are_documented():
    text = open(os.path.join(os.path.dirname(__file__), '..', 'docs', 'sensors.md'),
                encoding='utf-8').read()
    for name in os.listdir(SENSORS_DIR):
        assert f'config/sensors/{name}' in text, name
