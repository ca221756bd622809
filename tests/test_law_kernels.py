"""The laws' pure kernel functions (one instant of a law, floats and plain tuples in and
out: the BASMC, the aware BASMC, the PID, the adaptive thrust map's estimator, the
projected, improved and classic ILOS) give, driven on their own over a recorded
sequence, exactly the numbers the law classes gave before the maths moved into the
kernels (tests/data/law_kernels.json.gz, written by tests/data/record_law_kernels.py from
those classes: a closed loop on the decoupled model (3) with saturated and free
actuators, a segment switch and a retune); compiled by numba's njit unchanged, they give
the same numbers. And every autopilot law states its registered name, LAW."""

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
from auv_controller import autopilot, basmc, basmc_aware, pid, thrust_map
from auv_controller.law_protocol import AutopilotLaw
from auv_guidance import ilos, projected_ilos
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
    'auv_controller.thrust_map': ('thrust_gain_step',),
    'auv_guidance.ilos': ('los_pitch_error', 'los_yaw_error', 'alpha_hat_rate',
                          'beta_hat_rate', 'improved_ilos_step', 'ilos_angle',
                          'ilos_integral_rate', 'ilos_angle_rate', 'classic_ilos_step'),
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


def is_compiled(function):
    return isinstance(function, numba.core.dispatcher.Dispatcher)


class ThrustMap:
    """auv_controller.thrust_map.AdaptiveThrustLaw's composition, on the kernels: k_hat of
    thrust_gain_step (from the previous command's propeller speed) scales the mapping's
    thrust coefficient (element 0 of ActuatorMapping.constants())."""

    def __init__(self, params, mapping, model):
        self.settings = (mapping[0],) + tuple(float(params[f'actuators.{key}']) for key in (
            'thrust_adaptation_window', 'thrust_filter_time', 'thrust_gain_min',
            'thrust_gain_max'))
        self.mapping, self.model = mapping, model
        self.state, self.prop_speed = thrust_map.INITIAL_STATE, None

    def mapping_at(self, u_r, dt):
        step = thrust_map.thrust_gain_step
        if self.prop_speed is not None:
            self.state = step(self.state, u_r, self.prop_speed, dt, self.model, self.settings)
        elif dt == 0.0:
            self.state = step(self.state, u_r, 0.0, 0.0, self.model, self.settings)
        return (self.state[6] * self.settings[0],) + self.mapping[1:]


@pytest.mark.parametrize('run', ['basmc', 'basmc_field', 'basmc_aware', 'pid', 'basmc_thrust'])
def test_each_autopilot_kernel_gives_the_recorded_numbers(recorded, run, compiled):
    record = recorded[run]
    law, params = record['law'], record['parameters']
    module, kernel = KERNELS[law]
    step = getattr(module, kernel)       # (after `compiled` has replaced it, or not)
    assert is_compiled(step) == is_compiled(thrust_map.thrust_gain_step) == (
        compiled == 'njit')
    entry = autopilot.law_entry(law)
    vehicle = vehicle_from_parameters(params)
    mapping = autopilot.actuator_mapping_from(params, vehicle).constants()
    model = model_coefficients(vehicle)
    thrust = ThrustMap(params, mapping, model) if params['actuators.thrust_adaptation'] \
        else None
    gains = module.kernel_gains(entry.gains_from(params))
    state = module.initial_state()
    saturated = 0
    for k, instant in enumerate(record['steps']):
        if k == record['retune_at']:
            gains = module.kernel_gains(entry.gains_from(dict(params, **record['retune'])))
        u_r, dt = instant['nu_r'][0], float(instant['dt'])
        if thrust is not None:
            mapping = thrust.mapping_at(u_r, dt)
        state, command, internals = step(state, tuple(instant['reference']),
                                         tuple(instant['eta']), tuple(instant['nu_r']), dt,
                                         gains, model, mapping)
        assert list(command) == instant['command'], (run, k)
        assert [float(v) for v in internals] == instant['internals'], (run, k)
        if thrust is not None:
            thrust.prop_speed = command[3]
            assert thrust.state[6] == instant['thrust_gain'], (run, k)
        saturated += any(internals[module.INTERNAL_FIELDS.index(f'sat_{axis}')] != 0.0
                         for axis in 'XMN')
    # The record covers both branches of the actuators: limits reached and not.
    assert 0 < saturated < len(record['steps'])
    if thrust is not None:      # and the estimate moved far from the model's 1
        assert max(abs(i['thrust_gain'] - 1.0) for i in record['steps']) > 0.5


def improved(state, errors, frame, dt, gains):
    """((alpha_hat, beta_hat, alpha_dot, beta_dot), internals, rates, (theta_ed, psi_ed))
    of ilos.improved_ilos_step; `state` the first four."""
    _x_e, y_e, z_e, theta_e, _psi_e, _y_dot, _z_dot, _u = errors
    g = gains
    (alpha_hat, beta_hat, theta_ed, psi_ed, alpha_dot, beta_dot, k_alpha,
     k_beta) = ilos.improved_ilos_step(*state, y_e, z_e, theta_e, dt, g['u_rd'], g['k3'],
                                       g['k4'], g['delta_theta'], g['delta_psi'],
                                       g['delta_z'], g['delta_y'])
    return ((alpha_hat, beta_hat, alpha_dot, beta_dot), [alpha_hat, beta_hat, k_alpha, k_beta],
            [alpha_dot, beta_dot], (theta_ed, psi_ed))


def projected(state, errors, frame, dt, gains):
    """The same of projected_ilos.projected_ilos_step."""
    _x_e, y_e, z_e, theta_e, psi_e, _y_dot, _z_dot, u = errors
    (alpha_hat, beta_hat, theta_ed, psi_ed, alpha_dot, beta_dot, k_alpha,
     k_beta) = projected_ilos.projected_ilos_step(
        *state, y_e, z_e, theta_e, psi_e, u, dt,
        *projected_ilos.kernel_gains(ProjectedILOSGains(**gains)))
    return ((alpha_hat, beta_hat, alpha_dot, beta_dot), [alpha_hat, beta_hat, k_alpha, k_beta],
            [alpha_dot, beta_dot], (theta_ed, psi_ed))


def classic(state, errors, frame, dt, gains):
    """((y_int, z_int, y_int_dot, z_int_dot), internals, rates, (theta_ed, psi_ed,
    theta_ed_dot, psi_ed_dot)) of ilos.classic_ilos_step."""
    _x_e, y_e, z_e, _theta_e, _psi_e, y_e_dot, z_e_dot, _u = errors
    theta_F, _psi_F, q_F, _r_F = frame
    g = gains
    (y_int, z_int, y_int_dot, z_int_dot, theta_ed, theta_ed_dot, psi_ed,
     psi_ed_dot) = ilos.classic_ilos_step(*state, y_e, z_e, y_e_dot, z_e_dot, theta_F, q_F,
                                          dt, g['delta_y'], g['sigma_y'], g['delta_z'],
                                          g['sigma_z'])
    return ((y_int, z_int, y_int_dot, z_int_dot), [y_int, z_int], [y_int_dot, z_int_dot],
            (theta_ed, psi_ed, theta_ed_dot, psi_ed_dot))


@pytest.mark.parametrize('law, kernel', [('projected_ilos', projected),
                                         ('improved_ilos', improved),
                                         ('classic_ilos', classic)])
def test_each_guidance_kernel_gives_the_recorded_numbers(recorded, law, kernel, compiled):
    record = recorded[law]
    assert is_compiled(projected_ilos.projected_ilos_step) == is_compiled(
        ilos.classic_ilos_step) == (compiled == 'njit')
    gains = record['gains']
    state = tuple(record['initial']) + (0.0, 0.0)
    adapted = 0
    for k, instant in enumerate(record['steps']):
        if k == record['retune_at']:
            gains = record['retune']
        state, internals, rates, angles = kernel(state, instant['errors'], instant['frame'],
                                                 float(instant['dt']), gains)
        assert internals == instant['internals'][:len(internals)], (law, k)
        assert rates == instant['internal_rates'][:2], (law, k)
        # theta_ed, psi_ed (and their rates, the reference's 12 and 13)
        reference = instant['reference']
        assert list(angles) == [reference[i] for i in (1, 2, 12, 13)][:len(angles)], (law, k)
        adapted += rates[0] != 0.0
    assert adapted > 100          # the estimates (integrals) moved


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
