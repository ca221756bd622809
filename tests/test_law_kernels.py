"""The laws' pure kernel functions (one instant of a law, floats and plain tuples in and
out) give, driven on their own over a recorded sequence, exactly the numbers the law
classes gave before the maths moved into the kernels (tests/data/law_kernels.json.gz,
written by tests/data/record_law_kernels.py from those classes: a closed loop on the
decoupled model (3) with saturated and free actuators, a segment switch and a retune).
And every autopilot law states its registered name, LAW."""

import gzip
import json
import os

import pytest

from auv_common.decoupled_model import model_coefficients
from auv_common.params import node_defaults, vehicle_from_parameters
from auv_controller import autopilot, basmc, basmc_aware, pid
from auv_controller.law_protocol import AutopilotLaw
from auv_guidance import projected_ilos
from auv_guidance.projected_ilos import ProjectedILOSGains

DATA = os.path.join(os.path.dirname(os.path.abspath(__file__)), 'data', 'law_kernels.json.gz')
KERNELS = {'basmc': basmc, 'basmc_aware': basmc_aware, 'pid': pid}
STEP = {'basmc': basmc.basmc_step, 'basmc_aware': basmc_aware.aware_step,
        'pid': pid.pid_step}


@pytest.fixture(scope='module')
def recorded():
    with gzip.open(DATA, 'rt') as data:
        return json.load(data)


@pytest.mark.parametrize('run', ['basmc', 'basmc_field', 'basmc_aware', 'pid'])
def test_each_autopilot_kernel_gives_the_recorded_numbers(recorded, run):
    record = recorded[run]
    law, params = record['law'], record['parameters']
    module, step = KERNELS[law], STEP[law]
    entry = autopilot.law_entry(law)
    vehicle = vehicle_from_parameters(params)
    mapping = autopilot.actuator_mapping_from(params, vehicle).constants()
    model = model_coefficients(vehicle)
    gains = module.kernel_gains(entry.gains_from(params))
    state = module.initial_state()
    saturated = 0
    for k, instant in enumerate(record['steps']):
        if k == record['retune_at']:
            gains = module.kernel_gains(entry.gains_from(dict(params, **record['retune'])))
        state, command, internals = step(state, tuple(instant['reference']),
                                         tuple(instant['eta']), tuple(instant['nu_r']),
                                         instant['dt'], gains, model, mapping)
        assert list(command) == instant['command'], (run, k)
        assert [float(v) for v in internals] == instant['internals'], (run, k)
        saturated += any(internals[module.INTERNAL_FIELDS.index(f'sat_{axis}')] != 0.0
                         for axis in 'XMN')
    # The record covers both branches of the actuators: limits reached and not.
    assert 0 < saturated < len(record['steps'])


def test_projected_ilos_kernel_gives_the_recorded_numbers(recorded):
    record = recorded['projected_ilos']
    gains = projected_ilos.kernel_gains(ProjectedILOSGains(**record['gains']))
    alpha_hat, beta_hat = record['initial']
    alpha_dot = beta_dot = 0.0
    for k, instant in enumerate(record['steps']):
        if k == record['retune_at']:
            gains = projected_ilos.kernel_gains(ProjectedILOSGains(**record['retune']))
        _x_e, y_e, z_e, theta_e, psi_e, _y_dot, _z_dot, u = instant['errors']
        (alpha_hat, beta_hat, theta_ed, psi_ed, alpha_dot, beta_dot, k_alpha,
         k_beta) = projected_ilos.projected_ilos_step(
            alpha_hat, beta_hat, alpha_dot, beta_dot, y_e, z_e, theta_e, psi_e, u,
            instant['dt'], *gains)
        assert [alpha_hat, beta_hat, k_alpha, k_beta] == instant['internals'][:4], k
        assert instant['internal_rates'][:2] == [alpha_dot, beta_dot], k
        assert (theta_ed, psi_ed) == (instant['reference'][1], instant['reference'][2]), k


@pytest.mark.parametrize('name', autopilot.LAWS)
def test_every_autopilot_law_states_its_registered_name(name):
    params = node_defaults('autopilot')
    vehicle = vehicle_from_parameters(params)
    law = autopilot.make_autopilot(name, params, vehicle)
    assert isinstance(law, AutopilotLaw) and law.LAW == name
    # The adaptive thrust map wraps a law and states the law's name.
    adaptive = autopilot.make_autopilot(
        name, dict(params, **{'actuators.thrust_adaptation': True}), vehicle)
    assert adaptive is not law and adaptive.LAW == name
    assert isinstance(adaptive, AutopilotLaw)
