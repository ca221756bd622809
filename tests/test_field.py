"""Control on measured data (docs/field.md): the navigation filter, the
BASMC's options for noise, and config/methods/field.yaml's targets in batch on the
project's sensor presets."""

import math
import os

import numpy as np
import pytest

from auv_batch.field_table import field_figures
from auv_common.angles import wrap_to_pi
from auv_common.navigation import NavigationFilter, NavigationSettings, make_navigation
from auv_common.params import ConfigError, config_dir
from auv_controller.basmc import sig
from auv_controller.basmc import initial_state, reference_derivatives
from auv_controller.conditioning import switching
from auv_controller.differentiator import dirty_derivative

CONFIG = config_dir()
PAPER1 = os.path.join(CONFIG, 'scenarios', 'paper_method1.yaml')
FIELD = os.path.join(CONFIG, 'methods', 'field.yaml')
# the presets of the repository (config/sensors/ is not installed with auv_common)
REPO_CONFIG = os.path.join(os.path.dirname(__file__), '..', 'config')
SENSORS = {case: os.path.join(REPO_CONFIG, 'sensors', f'white_{case}.yaml')
           for case in ('0.1m', '0.5m')}
DT = 0.1


SETTINGS = dict(filter='complementary', position_time_constant=20.0, depth_time_constant=2.0,
                attitude_time_constant=5.0, velocity_time_constant=0.6,
                rate_time_constant=0.2, latency=0.0)


def _filter(**settings):
    return NavigationFilter(NavigationSettings(**{**SETTINGS, **settings}))


def test_filter_follows_a_steady_turn_and_climb_without_lag():
    """No noise: the kinematic prediction carries the motion, so the estimate of a steady
    turn (r = 0.05 rad/s) with constant pitch and a constant body velocity stays on the
    measurement (only the Euler step of the prediction differs from the exact motion)."""
    nav = _filter(position_time_constant=20.0, attitude_time_constant=5.0)
    theta, r, u = 0.1, 0.05, 1.0
    worst_pos = worst_psi = 0.0
    pos = np.zeros(3)
    for k in range(600):
        psi = wrap_to_pi(2.5 + r * k * DT)
        eta = (*pos, 0.0, theta, psi)
        # the body rates of psi' = r at constant roll 0 and pitch theta
        nu = (u, 0.0, 0.0, -math.sin(theta) * r, 0.0, r * math.cos(theta))
        est, nu_f, _ = nav.step(eta, nu, nu, DT if k else 0.0)
        worst_pos = max(worst_pos, float(np.max(np.abs(np.array(est[:3]) - pos))))
        worst_psi = max(worst_psi, abs(wrap_to_pi(est[5] - psi)))
        velocity = np.array([math.cos(theta) * math.cos(psi), math.cos(theta) * math.sin(psi),
                             -math.sin(theta)]) * u
        pos = pos + DT * velocity      # the same Euler step as the filter's prediction
    assert worst_psi < 1e-9          # across +-pi too
    assert worst_pos < 0.01          # the heading change within a step: r u dt^2 / 2 ...
    assert abs(est[3]) < 1e-12
    assert nu_f[0] == pytest.approx(u) and nu_f[5] == pytest.approx(r * math.cos(theta))


def test_filter_reduces_white_noise_on_heading_position_and_rates():
    rng = np.random.default_rng(3)
    nav = _filter(position_time_constant=20.0, attitude_time_constant=5.0,
                  velocity_time_constant=0.6, rate_time_constant=0.2)
    psi0 = math.pi - 0.001              # at the wrap
    errors = []
    for k in range(2000):
        eta = (rng.normal(0, 0.1), rng.normal(0, 0.1), 0.0, 0.0, 0.0,
               wrap_to_pi(psi0 + rng.normal(0, math.radians(0.5))))
        nu = (0.0, 0.0, 0.0, 0.0, 0.0, rng.normal(0, math.radians(0.2)))
        est, nu_f, _ = nav.step(eta, nu, nu, DT if k else 0.0)
        errors.append((est[0], est[1], wrap_to_pi(est[5] - psi0), nu_f[5]))
    e = np.array(errors[200:])
    assert np.std(e[:, 0]) < 0.1 * 0.35 and np.std(e[:, 1]) < 0.1 * 0.35
    assert np.max(np.abs(e[:, 2])) < math.radians(0.5)           # never wraps to -pi
    assert np.std(e[:, 2]) < 0.35 * math.radians(0.5)
    assert np.std(e[:, 3]) < 0.6 * math.radians(0.2)


def test_navigation_off_is_none_and_bad_settings_are_named():
    values = {'navigation.filter': 'off', 'navigation.position_time_constant': 1.0,
              'navigation.depth_time_constant': 1.0, 'navigation.attitude_time_constant': 1.0,
              'navigation.velocity_time_constant': 0.1, 'navigation.rate_time_constant': 0.1,
              'navigation.latency': 0.0}
    assert make_navigation(values) is None
    assert isinstance(make_navigation({**values, 'navigation.filter': 'complementary'}),
                      NavigationFilter)
    with pytest.raises(ConfigError, match='navigation.filter must be one of'):
        make_navigation({**values, 'navigation.filter': 'kalman'})
    with pytest.raises(ConfigError, match='navigation.rate_time_constant must be > 0'):
        make_navigation({**values, 'navigation.rate_time_constant': 0.0})
    with pytest.raises(ConfigError, match='navigation.latency must be >= 0'):
        make_navigation({**values, 'navigation.latency': -0.1})


def test_switching_without_a_layer_is_the_papers_sigmoid():
    for x in (-0.3, -0.01, 0.0, 0.002, 0.5):
        assert switching(x, 25.0, 0.0) == sig(x, 25.0)
    assert switching(0.01, 25.0, 0.3) == pytest.approx(math.tanh(0.01 / 0.3))


def test_smoothed_differentiator():
    """basmc.reference_derivatives (the differentiator of the BASMC's 4 reference
    signals): with smoothing 0 it is the plain dirty derivative; with 0.5 s its noise
    falls, its mean slope stays."""
    rng = np.random.default_rng(0)
    diffs = {s: initial_state()[3] for s in (0.0, 0.5)}   # the differentiator's part
    out = {0.0: [], 0.5: []}
    x_f, rate = 0.0, 0.0
    for k in range(400):
        x = 0.01 * k * DT + rng.normal(0, 0.003)
        dt = DT if k else 0.0
        for smoothing in out:
            diffs[smoothing], d = reference_derivatives(diffs[smoothing], (x,) * 4, dt, 0.3,
                                                        0.5, smoothing, k > 0)
            out[smoothing].append(d[0])
        x_f, rate, plain = dirty_derivative(x_f, rate, x, dt, 0.3, 0.5, k > 0)
        assert out[0.0][-1] == plain
    late = slice(100, None)
    assert np.mean(out[0.5][late]) == pytest.approx(0.01, abs=0.002)   # the ramp's slope
    assert np.std(out[0.5][late]) < 0.3 * np.std(out[0.0][late])


# The field configuration's targets (paper's scenario, project plant and current), in batch.
@pytest.mark.parametrize('case, fin_max, distance_max', [('0.1m', 3.0, 0.35), ('0.5m', 5.0, 0.5)])
def test_field_meets_the_targets_on_measured_data(case, fin_max, distance_max):
    f = field_figures([PAPER1, FIELD, SENSORS[case]])
    assert f['complete']
    assert f['stern_deg_s'] <= fin_max and f['rudder_deg_s'] <= fin_max, f
    assert f['prop_steps'] == 0, f
    assert f['distance_m'] <= distance_max, f


def test_method1_on_the_same_data_misses_them():
    """The baseline the targets are against: the paper's method 1 on the 0.1 m data."""
    f = field_figures([PAPER1, SENSORS['0.1m']])
    assert f['stern_deg_s'] > 10.0 and f['rudder_deg_s'] > 10.0 and f['prop_steps'] > 100, f


def test_field_without_noise_tracks_as_method1():
    f = field_figures([PAPER1, FIELD])
    assert f['complete'] and f['prop_steps'] == 0
    assert f['distance_m'] <= 0.3 and max(f['stern_deg_s'], f['rudder_deg_s']) <= 1.5, f


def test_a_bad_navigation_setting_is_refused_before_anything_starts(tmp_path):
    from auv_bringup.scenario import load_scenario
    bad = tmp_path / 'bad.yaml'
    bad.write_text('/**:\n  ros__parameters:\n    navigation:\n'
                   '      attitude_time_constant: -1.0\n')
    with pytest.raises(ConfigError, match='navigation.attitude_time_constant must be > 0'):
        load_scenario([str(bad)])
    node_section = tmp_path / 'node.yaml'
    node_section.write_text('/**/path:\n  ros__parameters:\n    navigation:\n      filter: "off"\n')
    with pytest.raises(ConfigError, match='set it in /\\*\\*'):
        load_scenario([str(node_section)])
