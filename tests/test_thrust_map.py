"""The adaptive thrust map (actuators.thrust_adaptation, auv_controller.thrust_map): the
estimator recovers a thrust gain on the decoupled surge model, the option is off by
default (the paper's map), bad settings are refused, and in batch on the paper's
scenario a plant with 2x, 0.5x and 6x the model's thrust (the autopilot not told) does
not cycle the propeller and tracks as well as with the nominal map."""

import math
import os

import numpy as np
import pytest

from auv_batch.batch import BatchRun, batch_metrics
from auv_bringup.scenario import load_scenario
from auv_common.decoupled_model import decoupled_terms
from auv_common.params import ConfigError, config_dir, node_defaults, vehicle_from_parameters
from auv_controller.actuators import ActuatorMapping
from auv_controller.autopilot import make_autopilot
from auv_controller.thrust_map import AdaptiveThrustLaw, ThrustGainEstimator

SCENARIOS = os.path.join(config_dir(), 'scenarios')


@pytest.fixture(scope='module')
def params():
    return node_defaults('autopilot')


@pytest.fixture(scope='module')
def vehicle(params):
    return vehicle_from_parameters(params, 'autopilot')


@pytest.mark.parametrize('gain', [0.5, 2.0, 6.0])
def test_estimator_recovers_the_gain_on_the_surge_model(vehicle, gain):
    """u' = F_u u + k F_X K n|n| with a propeller speed that varies: k_hat -> k."""
    mapping = ActuatorMapping(vehicle)
    est = ThrustGainEstimator(vehicle, mapping, 20.0, 1.0, 0.2, 10.0)
    u, dt = 0.5, 0.02
    est.update(u, 0.0, 0.0)
    for k in range(int(120.0 / dt)):
        t = k * dt
        n = (10.0 + 4.0 * math.sin(0.3 * t)) / math.sqrt(gain)   # rev/s
        f = decoupled_terms(vehicle, (u, 0, 0, 0, 0, 0))
        u += dt * (f.F_u * u + gain * f.F_X * mapping.thrust_coefficient * n * abs(n))
        est.update(u, 2.0 * math.pi * n, dt)
    assert est.k_hat == pytest.approx(gain, rel=0.02)


def test_off_by_default_and_bad_settings_refused(params, vehicle):
    assert params['actuators.thrust_adaptation'] is False
    law = make_autopilot('basmc', params, vehicle)
    assert not isinstance(law, AdaptiveThrustLaw)
    on = dict(params, **{'actuators.thrust_adaptation': True})
    assert isinstance(make_autopilot('pid', on, vehicle), AdaptiveThrustLaw)
    for key, value, message in (
            ('actuators.thrust_gain_min', 1.5, 'thrust_gain_min <= 1 <='),
            ('actuators.thrust_adaptation_window', 0.0, 'thrust_adaptation_window must be'),
            ('actuators.thrust_adaptation', 'yes', 'thrust_adaptation must be true or false')):
        with pytest.raises(ConfigError, match=message):
            make_autopilot('basmc', dict(on, **{key: value}), vehicle)


def paper_run(law, gain, adapt):
    scenario = load_scenario(None, overrides={
        'autopilot': {'law': law, 'actuators.thrust_adaptation': adapt},
        'plant': {'vehicle.prop_thrust_nominal': 3.86 * gain,
                  'vehicle.prop_torque_nominal': -0.543 * gain}})
    run = BatchRun(scenario, fast=True)
    result = run.run(True)
    rpm = result.actuators[:, 0] * 60.0 / (2.0 * math.pi)
    return run, result, batch_metrics(result), float(np.std(rpm[result.t > 60.0]))


@pytest.mark.parametrize('gain', [0.5, 2.0, 6.0])
def test_the_papers_basmc_with_a_mismatched_propeller(gain):
    """Method 1 (the paper's BASMC), plant thrust x gain, the autopilot's vehicle
    nominal. With the fixed map the propeller cycles at 6x (in a limit cycle on the whole
    run, rpm std 224); adapted, it does not, k_hat is near the gain (the paper's +-20 %
    schedule moves the plant), and RMS cross-track after convergence stays within 5 %
    (plus 1 cm) of the fixed map's."""
    _, _, fixed, fixed_std = paper_run('basmc', gain, False)
    run, result, adapted, std = paper_run('basmc', gain, True)
    assert result.complete
    assert adapted.propeller_limit_cycle_share == 0.0
    assert run.autopilot.thrust_gain == pytest.approx(gain, rel=0.25)
    assert adapted.rms_y_e_conv_m < 1.05 * fixed.rms_y_e_conv_m + 0.01
    assert adapted.rms_z_e_conv_m < 1.05 * fixed.rms_z_e_conv_m + 0.01
    if gain == 6.0:
        assert fixed.propeller_limit_cycle_share > 0.9 and fixed_std > 150.0
        assert std < 0.25 * fixed_std
    else:
        assert std < 1.1 * fixed_std
