"""The simulated vehicle: model (coupled 6-DOF or the decoupled (3)), actuators, current
and the model-uncertainty schedule, advanced one control period at a time with fixed-step
RK4. No ROS: the plant node and a batch runner call the same `Plant.step`.

Per control period [t_k, t_{k+1}] with the command held:
* the actuator command is saturated (angle, rpm) and the actual fin angles and propeller
  speed slew towards it at the rate limits; they are evaluated exactly at every RK4 stage
  time (`ActuatorLimits.at`), so they are plant state but no extra ODE states;
* the current is linear between its samples at t_k and t_{k+1} (constant acceleration);
* the multiplier in force at the start of each RK4 substep scales the hydrodynamic
  coefficients (their coefficient tuple and mass-matrix inverse are computed once per
  multiplier value and cached);
* after each substep |theta| > 85 deg raises AttitudeSingularityError.
"""

import dataclasses
import math
from dataclasses import dataclass, replace
from typing import NamedTuple

from auv_common import propeller
from auv_common.decoupled_model import decoupled_acceleration
from auv_common.params import node_defaults
from auv_common.propeller import signed_square
from auv_common.schema import FLOATS, POSITIVE, STR, Schema, Spec, check_fields, specified
from auv_common.vehicle_model import (AttitudeSingularityError, check_pitch,
                                      coupled_coefficients, coupled_rhs, kinematics)
from auv_dynamics import current, uncertainty
from auv_dynamics.actuators import ActuatorLimits, slew
from auv_dynamics.current import ConstantCurrent, GaussMarkovCurrent
from auv_dynamics.uncertainty import MultiplierSchedule, scaled_vehicle

MODELS = ('coupled', 'decoupled')
COMMAND_INPUTS = ('actuator', 'wrench')
CURRENT_MODELS = current.MODELS
GM_CHANNELS, GM_FIELDS = current.GM_CHANNELS, current.GM_FIELDS


class ActuatorCommand(NamedTuple):
    """Propeller speed (rad/s), stern plane and rudder angles (rad)."""

    propeller: float
    stern_plane: float
    rudder: float


class WrenchCommand(NamedTuple):
    """Generalized forces applied directly: X_tau (N), M_tau, N_tau (N m), body FRD."""

    X: float
    M: float
    N: float


# The plant core's own parameters (the current's and the uncertainty's are their modules').
PARAMETERS = Schema({
    'model': Spec('coupled (Prestero 6-DOF) or decoupled (model (3) of docs/method.md)',
                  kind=STR, choices=MODELS),
    'command_input': Spec('actuator (actuator_cmd through the actuator model) or wrench '
                          '(wrench_cmd applied as X_tau, M_tau, N_tau)', kind=STR,
                          choices=COMMAND_INPUTS),
    'control_period': Spec('control period (run.yaml): the plant advances one period per '
                           'command', 's', **POSITIVE),
    'integration_step': Spec('RK4 step; must divide control_period', 's', **POSITIVE),
    'initial.eta': Spec('initial pose [x y z] m (world_ned), [phi theta psi] rad',
                        kind=FLOATS, size=6),
    'initial.nu': Spec('initial ABSOLUTE body velocity [u v w] m/s, [p q r] rad/s '
                       '(base_link_frd)', kind=FLOATS, size=6),
    'initial.rpm': Spec('initial propeller speed', 'rpm'),
    'initial.stern_plane': Spec('initial stern-plane angle', 'rad'),
    'initial.rudder': Spec('initial rudder angle', 'rad'),
}) | current.PARAMETERS | uncertainty.PARAMETERS


def _field(key):
    """A PlantConfig field: the parameter `key`'s Spec (its name the Spec's key)."""
    return specified(dataclasses.replace(PARAMETERS[key], key=key))


@dataclass(frozen=True)
class PlantConfig:
    """Every setting of the plant core (config/plant.yaml has the defaults and their
    meaning: `from_parameters`; `still_water` for a vehicle at rest in calm water). Each
    field but the Gauss-Markov table carries its parameter's Spec (`PARAMETERS`)."""

    model: str = _field('model')
    command_input: str = _field('command_input')
    control_period: float = _field('control_period')
    integration_step: float = _field('integration_step')
    initial_eta: tuple = _field('initial.eta')
    initial_nu: tuple = _field('initial.nu')
    initial_rpm: float = _field('initial.rpm')
    initial_stern_plane: float = _field('initial.stern_plane')
    initial_rudder: float = _field('initial.rudder')
    current_model: str = _field('current.model')
    current_velocity: tuple = _field('current.velocity')
    current_seed: int = _field('current.seed')
    # ((channel, (mean, sigma, time_constant, min, max)), ...) of the Gauss-Markov current
    current_gauss_markov: tuple
    uncertainty_times: tuple = _field('uncertainty.times')
    uncertainty_multipliers: tuple = _field('uncertainty.multipliers')

    @classmethod
    def still_water(cls, **changes):
        """The defaults of config/ (model, input, control period, RK4 step, ...) for a
        vehicle at rest at the origin, propeller stopped, fins neutral, in still water,
        with the nominal coefficients throughout; `changes`: fields set otherwise. (The
        conditions of the validation runs and of most plant tests.)"""
        calm = dict(initial_eta=(0.0,) * 6, initial_nu=(0.0,) * 6, initial_rpm=0.0,
                    initial_stern_plane=0.0, initial_rudder=0.0, current_model='constant',
                    current_velocity=(0.0, 0.0, 0.0), uncertainty_times=(0.0,),
                    uncertainty_multipliers=(1.0,))
        config = replace(cls.from_parameters(node_defaults('plant')), **{**calm, **changes})
        return config

    def substeps(self):
        """Number of RK4 substeps per control period (both > 0 s: `check`); ValueError
        unless the step divides it."""
        n = round(self.control_period / self.integration_step)
        if n < 1 or abs(n * self.integration_step - self.control_period) > 1e-9:
            raise ValueError(f'integration_step {self.integration_step} s must divide '
                             f'control_period {self.control_period} s')
        return n

    def check(self):
        """ConfigError (a ValueError) naming the setting that is wrong: each field
        against its Spec, each Gauss-Markov value against its own, then the pitch and
        the RK4 step."""
        check_fields(self)
        gm = tuple((channel, tuple(PARAMETERS[key].check(value, key) for key, value in zip(
            (f'current.gauss_markov.{channel}.{f}' for f in GM_FIELDS), values)))
            for channel, values in self.current_gauss_markov)
        object.__setattr__(self, 'current_gauss_markov', gm)
        try:
            check_pitch(float(self.initial_eta[4]))
        except AttitudeSingularityError as error:
            raise ValueError(f'initial.eta[4] (pitch) = {self.initial_eta[4]} rad: {error}') \
                from None
        self.substeps()

    @classmethod
    def from_parameters(cls, values):
        """From the plant node's flat parameters ({dotted.name: value}); ValueError names
        the parameter that is wrong or missing."""
        def get(name):
            if name not in values:
                raise ValueError(f'missing plant parameter {name}')
            return values[name]

        gm = tuple((ch, tuple(get(f'current.gauss_markov.{ch}.{f}') for f in GM_FIELDS))
                   for ch in GM_CHANNELS)
        fields = {f.name: get(f.metadata['spec'].key) for f in dataclasses.fields(cls)
                  if 'spec' in f.metadata}
        config = cls(current_gauss_markov=gm, **fields)
        config.check()
        return config


class PlantOutput(NamedTuple):
    """What the plant reports at one control instant (SI units, rad)."""

    k: int                      # control instant index, t = k * control_period
    t: float                    # s
    eta: tuple                  # [x y z phi theta psi], NED
    nu: tuple                   # absolute body velocity [u v w p q r], FRD
    nu_r: tuple                 # relative to the water
    current_ned: tuple          # v_c^I, m/s
    current_body: tuple         # [u_c v_c w_c] = J1^T v_c^I, m/s
    multiplier: float           # hydrodynamic-coefficient multiplier in force
    actuators: tuple            # actual (propeller rad/s, stern plane rad, rudder rad)
    actuator_rates: tuple       # mean rates over the last period (rad/s^2, rad/s, rad/s)
    alpha: float                # -atan(w/u) over ground (docs/method.md §2)
    beta: float                 # atan(v/u) over ground
    alpha_r: float              # the same from nu_r
    beta_r: float


def flow_angles(u, v, w):
    """(alpha, beta) = (-atan(w/u), atan(v/u)), rad; for u < 0 the same ratio's angle,
    and +-pi/2 (or 0) at u = 0 (atan2 with the sign of u moved to the numerator)."""
    s = 1.0 if u >= 0.0 else -1.0
    return -math.atan2(s * w, abs(u)), math.atan2(s * v, abs(u))


def body_current(eta, current_ned):
    """[u_c v_c w_c] = J1^T(eta) v_c^I, m/s."""
    phi, theta, psi = eta[3], eta[4], eta[5]
    sf, cf = math.sin(phi), math.cos(phi)
    st, ct = math.sin(theta), math.cos(theta)
    ss, cs = math.sin(psi), math.cos(psi)
    n, e, d = current_ned
    return (cs * ct * n + ss * ct * e - st * d,
            (cs * st * sf - ss * cf) * n + (ss * st * sf + cs * cf) * e + ct * sf * d,
            (cs * st * cf + ss * sf) * n + (ss * st * cf - cs * sf) * e + ct * cf * d)


def make_current(config):
    """The current model of `config`."""
    if config.current_model == 'constant':
        return ConstantCurrent(config.current_velocity)
    channels = dict(config.current_gauss_markov)
    missing = [c for c in GM_CHANNELS if c not in channels]
    if missing:
        raise ValueError(f'current.gauss_markov lacks {missing}')
    return GaussMarkovCurrent(channels['speed'], channels['direction'], channels['elevation'],
                              config.current_seed, config.control_period)


def decoupled_rhs(x, vehicle, X_tau, M_tau, N_tau, vc_n, vc_e, vc_d):
    """Time derivative of x = (eta, nu_r) for the decoupled model (3) of docs/method.md with
    d = 0 (auv_common.decoupled_model, the controller's model) and kinematics (1)."""
    eta, nu_r = x[:6], x[6:]
    acc = decoupled_acceleration(vehicle, nu_r, x[3], x[4], X_tau, M_tau, N_tau)
    return kinematics(eta, nu_r, (vc_n, vc_e, vc_d)) + tuple(float(a) for a in acc)


def actuator_stage_input(tau, act0, target, rates, gains, vc0, ac):
    """The coupled rhs inputs (X_ext, K_ext, M_ext, N_ext, delta_s, delta_r, vc_n, vc_e,
    vc_d, ac_n, ac_e, ac_d) at t_k + tau for actuators slewing from act0 towards target
    (prop rad/s, stern plane, rudder rad) at `rates`: propeller thrust and torque
    gains[0] n|n|, gains[1] n|n| (n rad/s, auv_common.propeller), the current vc0 + ac tau
    (NED, m/s) and its acceleration ac. Plain arithmetic on tuples (a batch runner
    compiles it as it is)."""
    n = slew(act0[0], target[0], rates[0], tau)
    ds = slew(act0[1], target[1], rates[1], tau)
    dr = slew(act0[2], target[2], rates[2], tau)
    nn = signed_square(n)
    return (gains[0] * nn, gains[1] * nn, 0.0, 0.0, ds, dr,
            vc0[0] + ac[0] * tau, vc0[1] + ac[1] * tau, vc0[2] + ac[2] * tau,
            ac[0], ac[1], ac[2])


class StageInputs(NamedTuple):
    """The rhs inputs over one control period: `inputs(tau)` at t_k + tau (s). `target`
    (clipped actuator command) is None when the `wrench` (X, M, N) is applied instead."""

    act0: tuple
    target: tuple
    wrench: tuple
    vc0: tuple
    ac: tuple
    rates: tuple       # prop accel rad/s^2, fin rate, fin rate rad/s
    gains: tuple       # thrust, torque per (rad/s)^2

    def __call__(self, tau):
        if self.wrench is not None:
            w, vc0, ac = self.wrench, self.vc0, self.ac
            return (w[0], 0.0, w[1], w[2], 0.0, 0.0,
                    vc0[0] + ac[0] * tau, vc0[1] + ac[1] * tau, vc0[2] + ac[2] * tau) + ac
        return actuator_stage_input(tau, self.act0, self.target, self.rates, self.gains,
                                    self.vc0, self.ac)


class Plant:
    """The simulated REMUS-100. `step(command)` advances one control period."""

    def __init__(self, vehicle, config):
        config.check()
        self.vehicle = vehicle
        self.config = config
        self.n_sub = config.substeps()
        self.h = config.control_period / self.n_sub
        self.limits = ActuatorLimits(vehicle)
        self.schedule = MultiplierSchedule(config.uncertainty_times,
                                           config.uncertainty_multipliers)
        self.current = make_current(config)
        self._cache = {}
        self.k = 0
        self.vc = tuple(self.current.initial())
        eta = tuple(float(v) for v in config.initial_eta)
        uc = body_current(eta, self.vc)
        nu = [float(v) for v in config.initial_nu]
        self.x = list(eta) + [nu[0] - uc[0], nu[1] - uc[1], nu[2] - uc[2]] + nu[3:]
        if config.command_input == 'actuator':
            self.act = self.limits.clip_command(propeller.rpm_to_rad_s(config.initial_rpm),
                                                config.initial_stern_plane, config.initial_rudder)
        else:
            self.act = (0.0, 0.0, 0.0)
        self.act_rates = (0.0, 0.0, 0.0)

    @property
    def t(self):
        """Simulated time of the current instant, s."""
        return self.k * self.config.control_period

    def model_for(self, multiplier):
        """(scaled vehicle, coupled coefficient tuple) for a multiplier (cached)."""
        entry = self._cache.get(multiplier)
        if entry is None:
            vehicle = scaled_vehicle(self.vehicle, multiplier)
            entry = (vehicle, coupled_coefficients(vehicle))
            self._cache[multiplier] = entry
        return entry

    def output(self):
        """The state at the current instant as a PlantOutput."""
        x = self.x
        eta, nu_r = tuple(x[:6]), tuple(x[6:])
        uc = body_current(eta, self.vc)
        nu = (nu_r[0] + uc[0], nu_r[1] + uc[1], nu_r[2] + uc[2]) + nu_r[3:]
        alpha, beta = flow_angles(nu[0], nu[1], nu[2])
        alpha_r, beta_r = flow_angles(nu_r[0], nu_r[1], nu_r[2])
        return PlantOutput(self.k, self.t, eta, nu, nu_r, self.vc, uc, self.schedule(self.t),
                           self.act, self.act_rates, alpha, beta, alpha_r, beta_r)

    def step(self, command):
        """Advance from t_k to t_{k+1} holding `command` (ActuatorCommand or WrenchCommand,
        according to config.command_input); returns the output at t_{k+1}."""
        cfg = self.config
        T = cfg.control_period
        if cfg.command_input == 'actuator':
            if not isinstance(command, ActuatorCommand):
                raise ValueError(f'command_input is actuator: expected an ActuatorCommand, '
                                 f'got {type(command).__name__}')
            target = self.limits.clip_command(command.propeller, command.stern_plane,
                                              command.rudder)
            wrench = None
        else:
            if not isinstance(command, WrenchCommand):
                raise ValueError(f'command_input is wrench: expected a WrenchCommand, '
                                 f'got {type(command).__name__}')
            wrench = (float(command.X), float(command.M), float(command.N))
            if not all(math.isfinite(v) for v in wrench):
                raise ValueError(f'wrench command is not finite: {wrench}')
            target = None
        vc0 = self.vc
        vc1 = tuple(self.current.next())
        ac = ((vc1[0] - vc0[0]) / T, (vc1[1] - vc0[1]) / T, (vc1[2] - vc0[2]) / T)
        act0 = self.act
        t_k = self.t
        x = self.x
        inputs = self._stage_inputs(act0, target, wrench, vc0, ac)
        x = self.integrate(x, t_k, inputs)

        self.x = x
        self.vc = vc1
        self.k += 1
        if target is not None:
            self.act = self.limits.at(act0, target, T)
            self.act_rates = tuple((b - a) / T for a, b in zip(act0, self.act))
        return self.output()

    def integrate(self, x, t_k, inputs):
        """The RK4 substeps of one period from state x (12 floats) at t_k, with the rhs
        inputs `inputs(tau)`; returns the state (list) at t_k + control_period.
        (A batch runner may override this with a compiled equivalent.)"""
        h, half = self.h, 0.5 * self.h
        coupled = self.config.model == 'coupled'
        stage0 = inputs(0.0)
        h6 = h / 6.0
        for i in range(self.n_sub):
            tau0 = i * h
            vehicle, coeffs = self.model_for(self.schedule(t_k + tau0))
            stage1 = inputs(tau0 + half)
            stage2 = inputs(tau0 + h)
            if coupled:
                k1 = coupled_rhs(x, coeffs, *stage0)
                xs = [x[j] + half * k1[j] for j in range(12)]
                k2 = coupled_rhs(xs, coeffs, *stage1)
                xs = [x[j] + half * k2[j] for j in range(12)]
                k3 = coupled_rhs(xs, coeffs, *stage1)
                xs = [x[j] + h * k3[j] for j in range(12)]
                k4 = coupled_rhs(xs, coeffs, *stage2)
            else:
                k1 = self._decoupled(x, vehicle, stage0)
                xs = [x[j] + half * k1[j] for j in range(12)]
                k2 = self._decoupled(xs, vehicle, stage1)
                xs = [x[j] + half * k2[j] for j in range(12)]
                k3 = self._decoupled(xs, vehicle, stage1)
                xs = [x[j] + h * k3[j] for j in range(12)]
                k4 = self._decoupled(xs, vehicle, stage2)
            x = [x[j] + h6 * (k1[j] + 2.0 * (k2[j] + k3[j]) + k4[j]) for j in range(12)]
            stage0 = stage2
            check_pitch(x[4])
            if not math.isfinite(sum(x)):  # any NaN or inf makes the sum non-finite
                raise FloatingPointError(f'plant state became non-finite at t = {t_k + tau0 + h} s')
        return x

    def _stage_inputs(self, act0, target, wrench, vc0, ac):
        """A StageInputs: tau -> the rhs inputs at t_k + tau. The actuators slew from
        `act0` towards `target` (actuator input), or the `wrench` is applied."""
        vehicle = self.vehicle  # the propeller is not a hydrodynamic coefficient: nominal
        gains = propeller.gains_rad_s(vehicle)
        limits = self.limits
        rates = (limits.prop_accel_max, limits.fin_rate_max, limits.fin_rate_max)
        return StageInputs(tuple(act0), None if target is None else tuple(target),
                           wrench, tuple(vc0), tuple(ac), rates, gains)

    def _decoupled(self, x, vehicle, stage):
        """Derivative of x for the decoupled model (3); fins give M_tau = M_uuds u_r^2
        delta_s, N_tau = N_uudr u_r^2 delta_r (with the coefficients in force)."""
        X_ext, _, M_ext, N_ext, ds, dr, vc_n, vc_e, vc_d = stage[:9]
        uu = x[6] * x[6]
        return decoupled_rhs(x, vehicle, X_ext, M_ext + vehicle.M_uuds * uu * ds,
                             N_ext + vehicle.N_uudr * uu * dr, vc_n, vc_e, vc_d)
