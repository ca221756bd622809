"""The autopilot core (auv_controller) on the decoupled model (3): Lyapunov decrease of
the BASMC, convergence and disturbance estimation under the +-20 % schedule, the actuator
mapping and its limits, anti-windup, and the PID baseline. No ROS here."""

import math

import numpy as np
import pytest

from auv_common.angles import wrap_to_pi
from auv_common.decoupled_model import decoupled_acceleration
from auv_common.params import ConfigError, merge_parameter_files, parameters_for, \
    vehicle_from_parameters
from auv_common.vehicle import HYDRODYNAMIC_COEFFICIENTS
from auv_controller.actuators import ActuatorMapping, moment_range, thrust_range
from auv_controller.autopilot import make_autopilot
from auv_controller.basmc import BASMC, BASMCGains
from auv_controller.differentiator import check_time_step, dirty_derivative
from auv_common.reference import Reference

from conftest import CONFIG

FILES = [f'{CONFIG}/remus100.yaml', f'{CONFIG}/run.yaml', f'{CONFIG}/autopilot.yaml']


@pytest.fixture(scope='module')
def params():
    return parameters_for('autopilot', merge_parameter_files(FILES))


@pytest.fixture(scope='module')
def vehicle(params):
    return vehicle_from_parameters(params)


def scaled(vehicle, factor):
    """The plant's vehicle with every hydrodynamic coefficient times `factor`."""
    return vehicle.replace(**{k: getattr(vehicle, k) * factor for k in HYDRODYNAMIC_COEFFICIENTS})


class DecoupledPlant:
    """The decoupled model (3) with the kinematics theta' = q, psi' = r / cos(theta)
    ((1) with phi = 0, v = w = p = 0), explicit Euler, zero-order hold of the command."""

    def __init__(self, u_r=0.0, theta=0.0, psi=0.0, q=0.0, r=0.0):
        self.nu_r = np.array([u_r, 0.0, 0.0, 0.0, q, r])
        self.theta, self.psi = theta, psi

    @property
    def eta(self):
        return np.array([0.0, 0.0, 0.0, 0.0, self.theta, self.psi])

    def advance(self, vehicle, command, dt, d=None):
        acc = decoupled_acceleration(vehicle, self.nu_r, 0.0, self.theta, command.X_tau,
                                     command.M_tau, command.N_tau, d)
        self.theta += dt * self.nu_r[4]
        self.psi += dt * self.nu_r[5] / math.cos(self.theta - dt * self.nu_r[4])
        self.nu_r = self.nu_r + dt * acc


class PathReference:
    """A smooth reference with known derivatives: {SF} turning at constant q_F, r_F,
    theta_ed, psi_ed and u_rd ramps. psi_F integrates psi_F' = r_F / cos(theta_F)."""

    def __init__(self, u_rd0, u_rd_dot, theta_F0, q_F, psi_F0, r_F, theta_ed0,
                 theta_ed_dot, psi_ed0, psi_ed_dot):
        self.__dict__.update(locals())
        del self.__dict__['self']
        self.psi_F = psi_F0

    def theta_F(self, t):
        return self.theta_F0 + self.q_F * t

    def at(self, t, plant):
        theta_F, psi_F = self.theta_F(t), self.psi_F
        theta_ed = self.theta_ed0 + self.theta_ed_dot * t
        psi_ed = self.psi_ed0 + self.psi_ed_dot * t
        return Reference(
            u_rd=self.u_rd0 + self.u_rd_dot * t, theta_ed=theta_ed, psi_ed=psi_ed,
            theta_d=theta_F + theta_ed, psi_d=psi_F + psi_ed / math.cos(theta_F),
            theta_e=plant.theta - theta_F,
            psi_e=math.cos(theta_F) * wrap_to_pi(plant.psi - psi_F),
            theta_F=theta_F, psi_F=psi_F, q_F=self.q_F, r_F=self.r_F,
            u_rd_dot=self.u_rd_dot, theta_ed_dot=self.theta_ed_dot,
            psi_ed_dot=self.psi_ed_dot)

    def advance(self, t, dt):
        self.psi_F += dt * self.r_F / math.cos(self.theta_F(t))


def constant_reference(plant, u_rd=1.0, theta_d=0.1, psi_d=0.3):
    """A straight level path heading north: the desired errors are the desired angles."""
    return Reference(u_rd=u_rd, theta_ed=theta_d, psi_ed=psi_d, theta_d=theta_d,
                     psi_d=psi_d, theta_e=plant.theta, psi_e=wrap_to_pi(plant.psi),
                     theta_F=0.0, psi_F=0.0, q_F=0.0, r_F=0.0)


def lyapunov(ref, plant, cmd, gains):
    """V3, V5, V7 of the paper at one instant (no disturbance: d_tilde = -d_hat); the
    virtual controls are recomputed here from (11), (12)."""
    u_r, q, r = plant.nu_r[0], plant.nu_r[4], plant.nu_r[5]
    i = cmd.internals
    psi_t = ref.psi_e - ref.psi_ed
    theta_t = ref.theta_e - ref.theta_ed
    r_d = (math.cos(plant.theta) / math.cos(ref.theta_F)) * (
        ref.psi_ed_dot + ref.q_F * ref.psi_e * math.tan(ref.theta_F) + ref.r_F
        - gains.k8 * psi_t)
    q_d = ref.theta_ed_dot + ref.q_F - gains.k11 * theta_t
    V3 = 0.5 * (u_r - ref.u_rd) ** 2 + i['d_u_hat'] ** 2 / (2 * gains.k5)
    V5 = 0.5 * psi_t ** 2 + 0.5 * (r - r_d) ** 2 + i['d_r_hat'] ** 2 / (2 * gains.k9)
    V7 = 0.5 * theta_t ** 2 + 0.5 * (q - q_d) ** 2 + i['d_q_hat'] ** 2 / (2 * gains.k12)
    return np.array([V3, V5, V7])


# --- BASMC: Lyapunov functions along the nominal closed loop ---

def test_basmc_lyapunov_functions_do_not_increase(vehicle):
    dt, duration = 2e-3, 30.0
    gains = BASMCGains.paper(diff_time_constant=0.05, diff_limit=10.0)
    # Limits far away: this checks the law, not the saturation.
    wide = vehicle.replace(prop_rpm_max=5000.0, fin_angle_max_deg=80.0)
    ctl = BASMC(gains, vehicle, ActuatorMapping(wide, reverse_thrust=True, min_speed=0.3))
    path = PathReference(u_rd0=1.0, u_rd_dot=0.005, theta_F0=0.05, q_F=0.004, psi_F0=0.2,
                         r_F=0.02, theta_ed0=0.02, theta_ed_dot=0.001, psi_ed0=-0.05,
                         psi_ed_dot=0.002)
    plant = DecoupledPlant(u_r=0.97, theta=0.05 + 0.02 + 0.05,
                           psi=0.2 + (-0.05 - 0.08) / math.cos(0.05), q=0.01, r=-0.01)
    V = []
    for k in range(int(duration / dt)):
        t = k * dt
        ref = path.at(t, plant)
        cmd = ctl.step(ref, plant.eta, plant.nu_r, 0.0 if k == 0 else dt)
        assert cmd.internals['sat_X'] == cmd.internals['sat_M'] == cmd.internals['sat_N'] == 0
        V.append(lyapunov(ref, plant, cmd, gains))
        plant.advance(vehicle, cmd, dt)
        path.advance(t, dt)
    V = np.array(V)
    increase = np.max(np.diff(V, axis=0), axis=0)
    print('V0', V[0], 'V_end', V[-1], 'max increase per step', increase,
          'relative to V0', increase / V[0])
    # Each V falls (the loop does something) and never rises beyond integration error.
    assert np.all(V[-1] < 0.2 * V[0])
    assert np.all(increase <= 1e-6 * V[0])


# --- BASMC: +-20 % schedule and constant disturbances ---

def test_basmc_converges_and_estimates_disturbances_under_schedule(params, vehicle):
    dt = params['control_period']
    ctl = make_autopilot('basmc', params, vehicle)
    d_u, d_r, d_q = 0.02, 0.004, -0.004
    d = np.array([d_u, 0.0, 0.0, 0.0, d_q, d_r])
    plant = DecoupledPlant(u_r=0.8, theta=0.0, psi=0.0)
    # The paper's schedule, with the nominal phase 600 s long instead of 120 s: with the
    # paper's gains the slowest mode of the yaw loop is 0.0077 1/s (d_r_hat settles with
    # a time constant of about 130 s), so 120 s would show only part of the convergence.
    phases = [(120.0, 1.2), (720.0, 1.0), (830.0, 0.8)]
    at_end = {}
    saturated_steps = 0
    t, k = 0.0, 0
    for end, factor in phases:
        true_vehicle = scaled(vehicle, factor)
        while t < end - 1e-9:
            ref = constant_reference(plant)
            cmd = ctl.step(ref, plant.eta, plant.nu_r, 0.0 if k == 0 else dt)
            saturated_steps += any(cmd.internals[s] != 0 for s in ('sat_X', 'sat_M', 'sat_N'))
            plant.advance(true_vehicle, cmd, dt, d)
            t, k = t + dt, k + 1
            if k == 2400:
                print('estimate errors at 240 s', cmd.internals['d_u_hat'] - d_u,
                      cmd.internals['d_r_hat'] - d_r, cmd.internals['d_q_hat'] - d_q)
        at_end[factor] = dict(cmd.internals)
    worst = {}
    for factor, i in at_end.items():
        errors = [i['u_re'], i['theta_tilde'], i['psi_tilde'], i['r_e'], i['q_e']]
        worst[factor] = max(abs(e) for e in errors)
        print(f'x{factor}: u_re {i["u_re"]:.2e} theta~ {i["theta_tilde"]:.2e} '
              f'psi~ {i["psi_tilde"]:.2e} r_e {i["r_e"]:.2e} q_e {i["q_e"]:.2e}  '
              f'd_hat {i["d_u_hat"]:.5f} {i["d_r_hat"]:.5f} {i["d_q_hat"]:.5f}')
    assert all(w < 1e-2 for w in worst.values()), worst
    nominal = at_end[1.0]
    est = np.array([nominal['d_u_hat'], nominal['d_r_hat'], nominal['d_q_hat']])
    true = np.array([d_u, d_r, d_q])
    print('estimate errors at the end of the nominal phase', est - true,
          'saturated steps', saturated_steps)
    assert saturated_steps > 0  # the start saturates: the anti-windup is exercised
    assert np.all(np.abs(est - true) < 0.05 * np.abs(true))


def test_basmc_stays_bounded_when_reference_jumps(params, vehicle):
    """A segment switch: psi_ed, its rate and r_F jump; the loop stays bounded and settles."""
    dt = params['control_period']
    ctl = make_autopilot('basmc', params, vehicle)
    plant = DecoupledPlant(u_r=1.0)
    worst = 0.0
    for k in range(1500):
        t = k * dt
        ref = constant_reference(plant, theta_d=0.0, psi_d=0.0)
        if 20.0 <= t < 30.0:   # psi_ed and its rate jump, ramp back to 0, stop
            ref = ref._replace(**{'psi_ed': -0.5 + 0.05 * (t - 20.0),
                               'psi_ed_dot': 0.05, 'theta_ed': 0.2})
        cmd = ctl.step(ref, plant.eta, plant.nu_r, 0.0 if k == 0 else dt)
        worst = max(worst, abs(cmd.internals['r_d_dot']), abs(plant.nu_r[5]))
        assert all(map(math.isfinite, (cmd.X_tau, cmd.M_tau, cmd.N_tau)))
        plant.advance(vehicle, cmd, dt)
    print('largest |r_d_dot|, |r| after the jump', worst, 'final psi~',
          cmd.internals['psi_tilde'])
    assert worst < 0.6  # the differentiator's clip (0.5) plus the feedback terms
    assert abs(cmd.internals['psi_tilde']) < 0.02 and abs(cmd.internals['r_e']) < 0.01


# --- Filtered differentiator ---

def test_differentiator_exact_on_ramps_and_bounded_on_steps():
    """dirty_derivative, one channel at a time as the laws call it (T 0.3 s, clip 0.5)."""
    state = [(0.0, 0.0), (0.0, 0.0)]          # (x_f, rate) of each channel
    dt = 0.1

    def step(x, k):
        out = []
        for i, v in enumerate(x):
            x_f, rate, d = dirty_derivative(*state[i], v, 0.0 if k == 0 else dt, 0.3, 0.5,
                                            k > 0)
            state[i] = (x_f, rate)
            out.append(d)
        return out
    for k in range(80):
        out = step([0.2 * k * dt, -0.03 * k * dt], k)
    assert out == pytest.approx([0.2, -0.03], abs=1e-9)
    peak = 0.0
    for k in range(80, 140):
        out = step([0.2 * 8.0 + 5.0, 0.0], k)   # a step of 5 and a stop
        peak = max(peak, abs(out[0]))
    assert peak == pytest.approx(0.5)               # clipped
    assert abs(out[0]) < 1e-6 and abs(out[1]) < 1e-6  # and gone afterwards
    with pytest.raises(ValueError, match='too long'):
        check_time_step(0.6, 0.3)
    check_time_step(0.59, 0.3)


# --- Actuator mapping ---

def plant_forces(vehicle, prop_speed, stern, rudder, u_r):
    """The plant's laws written out here:
    X = K_T rho n|n| D^4, M = M_uuds u^2 delta_s, N = N_uudr u^2 delta_r."""
    n = prop_speed / (2 * math.pi)
    return (vehicle.K_T * vehicle.rho * n * abs(n) * vehicle.prop_diameter ** 4,
            vehicle.M_uuds * u_r ** 2 * stern, vehicle.N_uudr * u_r ** 2 * rudder)


def test_mapping_round_trip_inside_limits(vehicle):
    mapping = ActuatorMapping(vehicle, reverse_thrust=True, min_speed=0.3)
    rng = np.random.default_rng(1)
    worst = 0.0
    for _ in range(500):
        u_r = rng.uniform(0.5, 2.0)
        x_max = thrust_range(mapping.constants())[1]
        m_max, n_max = moment_range(u_r, mapping.constants())
        tau = np.array([rng.uniform(-0.99, 0.99) * x_max, rng.uniform(-0.99, 0.99) * m_max,
                        rng.uniform(-0.99, 0.99) * n_max])
        act = mapping.map(*tau, u_r)
        assert (act.sat_X, act.sat_M, act.sat_N) == (0, 0, 0)
        back = np.array(plant_forces(vehicle, act.prop_speed, act.stern_plane, act.rudder, u_r))
        scale = np.array([x_max, m_max, n_max])
        worst = max(worst, float(np.max(np.abs(back - tau) / scale)))
    print('round-trip worst relative error', worst)
    assert worst < 0.01
    # The paper's formula and the signs: positive moment -> the fin angle whose lift says so.
    act = mapping.map(2.0, 0.5, 0.5, 1.0)
    assert act.prop_speed / (2 * math.pi) == pytest.approx(
        math.sqrt(2.0 / (vehicle.K_T * vehicle.rho * vehicle.prop_diameter ** 4)))
    assert act.stern_plane == pytest.approx(0.5 / vehicle.M_uuds) and act.stern_plane < 0
    assert act.rudder == pytest.approx(0.5 / vehicle.N_uudr) and act.rudder < 0


def test_mapping_limits(vehicle):
    mapping = ActuatorMapping(vehicle, reverse_thrust=False, min_speed=0.3)
    # Saturation: never beyond the vehicle's limits, flags say which side.
    act = mapping.map(100.0, 50.0, -50.0, 1.5)
    assert act.prop_speed == pytest.approx(vehicle.prop_speed_max)
    assert act.stern_plane == pytest.approx(-vehicle.fin_angle_max)  # M_uuds < 0
    assert act.rudder == pytest.approx(vehicle.fin_angle_max)
    assert (act.sat_X, act.sat_M, act.sat_N) == (1, 1, -1)
    # u_r -> 0: finite angles, computed at the floor speed.
    for u_r in (0.0, 1e-9, -0.1):
        act = mapping.map(1.0, 0.01, 0.01, u_r)
        assert math.isfinite(act.stern_plane) and math.isfinite(act.rudder)
        assert act.rudder == pytest.approx(0.01 / (vehicle.N_uudr * 0.09))
    # X_tau < 0: the propeller stops by default, turns backwards when allowed.
    act = mapping.map(-2.0, 0.0, 0.0, 1.0)
    assert act.prop_speed == 0.0 and act.X == 0.0 and act.sat_X == -1
    reverse = ActuatorMapping(vehicle, reverse_thrust=True, min_speed=0.3)
    act = reverse.map(-2.0, 0.0, 0.0, 1.0)
    assert act.prop_speed < 0.0 and act.sat_X == 0
    assert plant_forces(vehicle, act.prop_speed, 0, 0, 1.0)[0] == pytest.approx(-2.0)
    act = reverse.map(-100.0, 0.0, 0.0, 1.0)
    assert act.prop_speed == pytest.approx(-vehicle.prop_speed_max) and act.sat_X == -1
    with pytest.raises(ValueError, match='min_speed'):
        ActuatorMapping(vehicle, min_speed=0.0)
    with pytest.raises(ValueError, match='N_tau'):
        mapping.map(0.0, 0.0, float('nan'), 1.0)


# --- Anti-windup ---

def test_basmc_anti_windup_holds_estimates_while_saturated(params, vehicle):
    dt = params['control_period']
    ctl = make_autopilot('basmc', params, vehicle)
    # A vehicle held slow and off course (say, stuck): every actuator saturates.
    eta = np.array([0, 0, 0, 0, 0.0, 0.0])
    nu_r = np.array([0.2, 0, 0, 0, 0.0, 0.0])
    ref = Reference(u_rd=1.0, theta_ed=0.5, psi_ed=-1.0, theta_d=0.5, psi_d=-1.0,
                    theta_e=0.0, psi_e=0.0, theta_F=0.0, psi_F=0.0, q_F=0.0, r_F=0.0)
    for k in range(300):
        cmd = ctl.step(ref, eta, nu_r, 0.0 if k == 0 else dt)
        i = cmd.internals
        assert (i['sat_X'], i['sat_M'], i['sat_N']) == (1, 1, -1)
        assert (i['freeze_u'], i['freeze_r'], i['freeze_q']) == (1, 1, 1)
    assert (i['d_u_hat'], i['d_r_hat'], i['d_q_hat']) == (0.0, 0.0, 0.0)
    # Back inside the limits the estimate moves again (no latch).
    for _ in range(2):
        cmd = ctl.step(ref, eta, np.array([0.99, 0, 0, 0, 0, 0]), dt)
    assert cmd.internals['sat_X'] == 0 and cmd.internals['d_u_hat'] < 0.0


# --- PID baseline ---

def test_pid_converges_on_decoupled_plant(params, vehicle):
    dt = params['control_period']
    ctl = make_autopilot('pid', params, vehicle)
    plant = DecoupledPlant(u_r=0.0)
    d = np.array([0.01, 0, 0, 0, -0.003, 0.003])   # constant: the integrators take it
    i_max = np.array([ctl.gains.surge.i_max, ctl.gains.pitch.i_max, ctl.gains.yaw.i_max])
    worst_I = np.zeros(3)
    saturated = 0
    for k in range(2500):
        ref = constant_reference(plant)
        cmd = ctl.step(ref, plant.eta, plant.nu_r, 0.0 if k == 0 else dt)
        integ = np.array([cmd.internals[n] for n in ('I_u', 'I_theta', 'I_psi')])
        worst_I = np.maximum(worst_I, np.abs(integ))
        saturated += any(cmd.internals[s] != 0 for s in ('sat_X', 'sat_M', 'sat_N'))
        plant.advance(vehicle, cmd, dt, d)
    i = cmd.internals
    print('PID final errors', i['e_u'], i['e_theta'], i['e_psi'], 'max |I|', worst_I,
          'saturated steps', saturated)
    assert saturated > 0
    assert abs(i['e_u']) < 5e-3 and abs(i['e_theta']) < 5e-3 and abs(i['e_psi']) < 5e-3
    assert np.all(worst_I <= i_max + 1e-12)


def test_pid_anti_windup_bounded(params, vehicle):
    dt = params['control_period']
    ctl = make_autopilot('pid', params, vehicle)
    eta = np.array([0, 0, 0, 0, 0.0, 0.0])
    nu_r = np.array([0.2, 0, 0, 0, 0, 0])
    ref = Reference(u_rd=1.0, theta_ed=0.5, psi_ed=2.5, theta_d=0.5, psi_d=2.5,
                    theta_e=0.0, psi_e=0.0, theta_F=0.0, psi_F=0.0, q_F=0.0, r_F=0.0)
    for k in range(1000):
        cmd = ctl.step(ref, eta, nu_r, 0.0 if k == 0 else dt)
    i = cmd.internals
    # Saturated from the first step: the integrators hold at their first value (0).
    assert (i['sat_X'], i['sat_M'], i['sat_N']) == (1, 1, 1)
    assert (i['I_u'], i['I_theta'], i['I_psi']) == (0.0, 0.0, 0.0)
    # Unsaturated but never satisfied: the clamp bounds the integrator.
    ctl = make_autopilot('pid', {**params, 'pid.surge.i_max': 0.1}, vehicle)
    ref = ref._replace(u_rd=0.3)
    for k in range(300):
        cmd = ctl.step(ref, eta, nu_r, 0.0 if k == 0 else dt)
        assert cmd.internals['sat_X'] == 0 and cmd.internals['I_u'] >= -0.1
    assert cmd.internals['I_u'] == pytest.approx(-0.1)


# --- Construction ---

def test_make_autopilot_rejects_bad_parameters(params, vehicle):
    assert isinstance(make_autopilot('basmc', params, vehicle), BASMC)
    with pytest.raises(ConfigError, match='law'):
        make_autopilot('lqr', params, vehicle)
    with pytest.raises(ConfigError, match='basmc.k6'):
        make_autopilot('basmc', {**params, 'basmc.k6': -1.0}, vehicle)
    with pytest.raises(ConfigError, match='basmc.k9'):
        make_autopilot('basmc', {k: v for k, v in params.items() if k != 'basmc.k9'}, vehicle)
    with pytest.raises(ConfigError, match='pid.yaw.kd'):
        make_autopilot('pid', {**params, 'pid.yaw.kd': 'x'}, vehicle)
    with pytest.raises(ConfigError, match='reverse_thrust'):
        make_autopilot('pid', {**params, 'actuators.reverse_thrust': 1}, vehicle)
    ctl = make_autopilot('basmc', params, vehicle)
    ref = constant_reference(DecoupledPlant(u_r=1.0))
    with pytest.raises(ValueError, match='time step'):
        ctl.step(ref, np.zeros(6), np.ones(6), -0.1)
    with pytest.raises(ValueError, match='90 deg'):
        ctl.step(ref, np.array([0, 0, 0, 0, math.pi / 2, 0]), np.ones(6), 0.0)
