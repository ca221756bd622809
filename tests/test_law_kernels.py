"""The laws' pure kernel functions (one instant of a law, floats and plain tuples in and
out) give, driven on their own over a recorded sequence, exactly the numbers the law
classes gave before the maths moved into the kernels (tests/data/law_kernels.json.gz,
written by tests/data/record_law_kernels.py from those classes: a closed loop on the
decoupled model (3) with saturated and free actuators, a segment switch and a retune);
compiled by numba's njit unchanged, they give the same numbers. And every autopilot law
states its registered name, LAW."""

import gzip
import importlib
import json
import os
import sys
import types

import numba
import pytest

from auv_common.decoupled_model import model_coefficients
from auv_common.params import node_defaults, vehicle_from_parameters
from auv_controller import autopilot, basmc, basmc_aware, pid
from auv_controller.law_protocol import AutopilotLaw
from auv_guidance import projected_ilos
from auv_guidance.projected_ilos import ProjectedILOSGains

DATA = os.path.join(os.path.dirname(os.path.abspath(__file__)), 'data', 'law_kernels.json.gz')
KERNELS = {'basmc': (basmc, 'basmc_step'), 'basmc_aware': (basmc_aware, 'aware_step'),
           'pid': (pid, 'pid_step')}


# The kernels and every function they call: what a compiled loop has to compile.
PURE = {
    'auv_common.propeller': ('signed_square', 'rad_s_to_rev_s', 'rev_s_to_rad_s',
                             'speed_for'),
    'auv_common.angles': ('wrap_to_pi',),
    'auv_common.decoupled_model': ('decoupled_terms_of', 'restoring_moment_of'),
    'auv_controller.actuators': ('thrust_range', 'fin_speed_of', 'moment_range',
                                 'propeller_command', 'fin_command', 'map_demand',
                                 'map_demand_rate_limited', 'forces_of', '_within', '_flag'),
    'auv_controller.differentiator': ('dirty_derivative',),
    'auv_controller.conditioning': ('switching', 'smoothing_step'),
    'auv_controller.command_filter': ('clip', 'command_filter_step'),
    'auv_controller.basmc': ('surge_law', 'yaw_virtual_control', 'yaw_law',
                             'pitch_virtual_control', 'pitch_law', 'reference_derivatives',
                             'frozen_rate', 'basmc_step'),
    'auv_controller.basmc_aware': ('sat', 'sliding', 'advance', 'shaped_limits_of',
                                   'filter_step', 'shaped_references', 'accelerations',
                                   'next_rates', 'aware_step', 'effectiveness_rate',
                                   'shaped_pitch_error'),
    'auv_controller.pid': ('pid_force', 'integrate', 'conditional_rate', 'pid_step'),
    'auv_guidance.ilos': ('los_pitch_error', 'los_yaw_error'),
    'auv_guidance.projected_ilos': ('adaptation_schedule', 'smooth_projection', 'alpha_rate',
                                    'beta_rate', 'projected_ilos_step'),
}


@pytest.fixture(scope='module')
def recorded():
    with gzip.open(DATA, 'rt') as data:
        return json.load(data)


_JITTED = {}


def njit_pure():
    """{id(function): numba.njit(function)} of PURE, made once (compiled at first call)."""
    if not _JITTED:
        for module, names in PURE.items():
            for name in names:
                function = getattr(importlib.import_module(module), name)
                _JITTED[id(function)] = numba.njit(function)
    return _JITTED


@pytest.fixture(params=['python', 'njit'])
def compiled(request, monkeypatch):
    """'python': the kernels as they are; 'njit': every function of PURE replaced, in
    every auv_* module that holds it, by numba.njit of its source (undone after the test):
    a kernel that used an object, a dict or a generator would not compile."""
    if request.param == 'njit':
        jitted = njit_pure()
        for module in list(sys.modules.values()):
            if getattr(module, '__name__', '').startswith('auv_'):
                for name, value in list(vars(module).items()):
                    if isinstance(value, types.FunctionType) and id(value) in jitted:
                        monkeypatch.setattr(module, name, jitted[id(value)])
    return request.param


@pytest.mark.parametrize('run', ['basmc', 'basmc_field', 'basmc_aware', 'pid'])
def test_each_autopilot_kernel_gives_the_recorded_numbers(recorded, run, compiled):
    record = recorded[run]
    law, params = record['law'], record['parameters']
    module, kernel = KERNELS[law]
    step = getattr(module, kernel)       # (after `compiled` has replaced it, or not)
    assert isinstance(step, numba.core.dispatcher.Dispatcher) == (compiled == 'njit')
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
                                         float(instant['dt']), gains, model, mapping)
        assert list(command) == instant['command'], (run, k)
        assert [float(v) for v in internals] == instant['internals'], (run, k)
        saturated += any(internals[module.INTERNAL_FIELDS.index(f'sat_{axis}')] != 0.0
                         for axis in 'XMN')
    # The record covers both branches of the actuators: limits reached and not.
    assert 0 < saturated < len(record['steps'])


def test_projected_ilos_kernel_gives_the_recorded_numbers(recorded, compiled):
    record = recorded['projected_ilos']
    assert isinstance(projected_ilos.projected_ilos_step,
                      numba.core.dispatcher.Dispatcher) == (compiled == 'njit')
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
            float(instant['dt']), *gains)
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
