"""The actuator-aware BASMC (law basmc_aware, docs/autopilot.md): its Lyapunov function
on the decoupled model, the command filter, commands the plant's limiters never have to
cut, anti-windup on the achieved command, bad gains, and (batch) no limit cycle on the
mismatched plants and the sharp turn, where the paper's BASMC has them."""

import math
import os

import numpy as np
import pytest

from auv_batch.batch import BatchRun, batch_metrics
from auv_eval.saturation import ACTUATOR_JOINTS
from auv_bringup.scenario import load_scenario
from auv_common.params import ConfigError, config_dir, merge_parameter_files, \
    parameters_for, vehicle_from_parameters
from auv_common.reference import Reference
from auv_controller.actuators import ActuatorMapping
from auv_controller.autopilot import aware_gains_from, make_autopilot
from auv_controller.basmc_aware import AwareBASMC, AwareGains
from auv_controller.command_filter import command_filter_step

from conftest import CONFIG
from test_controller_core import DecoupledPlant, PathReference

FILES = [f'{CONFIG}/remus100.yaml', f'{CONFIG}/run.yaml', f'{CONFIG}/autopilot.yaml']
SCENARIOS = os.path.join(config_dir(), 'scenarios')
AWARE = os.path.join(config_dir(), 'methods', 'method1_aware.yaml')


@pytest.fixture(scope='module')
def params():
    return parameters_for('autopilot', merge_parameter_files(FILES))


@pytest.fixture(scope='module')
def vehicle(params):
    return vehicle_from_parameters(params)


# --- Core ---

def filtered(commands, dt, limits, rate_limits, start, frequency=2.0):
    """(x_c, x_c') of command_filter_step over the raw `commands`, one instant each."""
    x, rate, out = (0.0, 0.0), (0.0, 0.0), []
    for k, x0 in enumerate(commands):
        x1, x2, rate1, rate2 = command_filter_step(
            x, rate, k > 0, x0, dt, *limits, *rate_limits, frequency, 1.0,
            x0 if start is None else start)
        x, rate = (x1, x2), (rate1, rate2)
        out.append((x1, x2))
    return np.array(out)


def test_command_filter_limits_and_exact_derivative():
    dt = 0.1
    out = filtered([0.0] + [5.0] * 199, dt, (-1.0, 1.0), (-0.2, 0.3), start=0.0)
    x, rates = out[:, 0], out[:, 1]           # a step 0 -> 1 through limits
    assert rates.max() <= 0.3 + 1e-12 and rates.min() >= -0.2 - 1e-12
    assert x.max() <= 1.0 + 1e-3 and abs(x[-1] - 1.0) < 1e-6    # clipped command reached
    assert np.abs(np.diff(x) - dt * rates[:-1]).max() < 1e-12    # x' is the Euler rate
    # Unlimited, a ramp is followed with the ramp's slope (exact derivative).
    ramp = filtered([0.05 * k * dt for k in range(300)], dt, (-1e9, 1e9), (-1e9, 1e9), None)
    assert ramp[-1, 1] == pytest.approx(0.05, rel=1e-9)


def aware_gains(**changes):
    values = dict(k5=0.1, k6=1.0, k8=0.1, k9=0.1, k10=1.0, k11=0.1, k12=0.1, k13=1.5,
                  yaw_coupling=0.25, pitch_coupling=1.0, eps1=0.05, eps2=0.05, eps3=0.05,
                  input_gain_min=0.3, input_gain_max=3.0, input_gain_adaptation=100.0,
                  input_gain_leakage=0.02,
                  loop_gain_margin=0.6, control_period=0.1, filter_frequency=2.0,
                  authority=0.5, turn_radius=7.0, pitch_max=0.5, period_gain_share=0.9,
                  period_filter_share=0.5)
    values.update(changes)
    return AwareGains(**values)


def test_lyapunov_function_does_not_increase(vehicle):
    """Exact model (3), no disturbance, limits out of reach: the weighted V of the
    compensated errors and of the estimates' and effectiveness' errors does not increase
    (to the Euler error of dt = 2 ms), though the command filters make r_c, q_c lag the
    raw r_d, q_d; and the vehicle's errors converge."""
    dt, steps = 2e-3, 15000
    # (No leakage: it only adds -sigma b rho_tilde^2 / gamma here, and would hide a wrong
    # sign elsewhere.)
    gains = aware_gains(control_period=dt, turn_radius=1e-3, authority=1.0,
                        input_gain_leakage=0.0)
    wide = vehicle.replace(fin_angle_max_deg=80.0, fin_rate_max_deg_s=1e5,
                           prop_rpm_max=1e5, prop_rpm_rate_max=1e8)
    ctl = AwareBASMC(gains, wide, ActuatorMapping(wide, reverse_thrust=True))
    # The bumpless start makes the compensated errors 0 at t = 0: V starts from wrong
    # estimates instead (d = 0 in this plant, the effectiveness is 1).
    ctl.d_hat = (0.05, 0.02, -0.02)
    ctl.b_hat = (0.8, 0.6, 0.9)
    plant = DecoupledPlant(u_r=0.7, theta=0.05, psi=0.2, q=0.02, r=-0.03)
    path = PathReference(u_rd0=1.0, u_rd_dot=0.002, theta_F0=-0.1, q_F=0.004, psi_F0=0.0,
                         r_F=0.01, theta_ed0=0.05, theta_ed_dot=-0.001, psi_ed0=-0.1,
                         psi_ed_dot=0.002)

    def V(i):
        """(V_surge, V_yaw, V_pitch): each channel's part of V, each its own Lyapunov
        function (the channels couple only through bounded terms that vanish here)."""
        def rho(key):
            return (1.0 / i[key] - 1.0) ** 2 / gains.input_gain_adaptation
        return np.array([
            i['z_u'] ** 2 + i['d_u_hat'] ** 2 / gains.k5 + rho('b_u_hat'),
            gains.yaw_coupling * i['z_psi'] ** 2 + i['z_r'] ** 2
            + i['d_r_hat'] ** 2 / gains.k9 + rho('b_r_hat'),
            gains.pitch_coupling * i['z_theta'] ** 2 + i['z_q'] ** 2
            + i['d_q_hat'] ** 2 / gains.k12 + rho('b_q_hat')]) / 2.0

    values = []
    for k in range(steps):
        t = k * dt
        cmd = ctl.step(path.at(t, plant), plant.eta, plant.nu_r, 0.0 if k == 0 else dt)
        i = cmd.internals
        # Nothing limits but the first command: at t_0 (dt = 0) it is the actuators' rest.
        assert k == 0 or (i['sat_X'], i['sat_M'], i['sat_N']) == (0, 0, 0)
        values.append(V(i))
        plant.advance(vehicle, cmd, dt)
        path.advance(t, dt)
    v = np.array(values)
    rise = np.diff(v, axis=0)
    # (The first steps rise by < 1e-6 of V(0): the protocol's Euler order applies a
    # state's rate one step late, and the first command is the actuators' rest.)
    assert (rise[:3] < 1e-6 * v[0]).all()
    assert rise[3:].max() < 1e-12, rise[3:].max(axis=0)
    assert (v[-1] < 0.98 * v[0]).all()      # the estimate errors decay slowly (k = 0.1)
    # The tracking errors themselves converge (the filters' lag is transient).
    assert abs(plant.nu_r[0] - path.at(steps * dt, plant).u_rd) < 5e-3     # from 0.3 m/s


def test_commands_are_within_the_rate_limits(params, vehicle):
    """From rest, every command is within the rate limits of the previous one, so the
    plant's slew limiter never cuts it."""
    ctl = make_autopilot('basmc_aware', params, vehicle)
    dt = params['control_period']
    ref = Reference(u_rd=1.0, theta_ed=0.4, psi_ed=-1.0, theta_d=0.4, psi_d=-1.0,
                    theta_e=0.0, psi_e=0.0, theta_F=0.0, psi_F=0.0, q_F=0.05, r_F=-0.1)
    previous = None
    for k in range(100):
        u_r = 0.3 + 0.7 * k / 100
        cmd = ctl.step(ref, np.zeros(6), np.array([u_r, 0, 0, 0, 0.01 * math.sin(k), 0]),
                       0.0 if k == 0 else dt)
        now = np.array([cmd.prop_speed, cmd.stern_plane, cmd.rudder])
        if previous is not None:
            step = np.abs(now - previous)
            assert step[0] <= vehicle.prop_accel_max * dt + 1e-9
            assert max(step[1:]) <= vehicle.fin_rate_max * dt + 1e-12
        previous = now
    assert abs(cmd.rudder) > 0.5 * vehicle.fin_angle_max      # it did ask for a lot


def test_anti_windup_on_the_achieved_command(params, vehicle):
    """A vehicle held slow and off course: the actuators stay at their limits, the
    compensating signals take the difference and the estimates stay small; released,
    the compensating signals decay."""
    ctl = make_autopilot('basmc_aware', params, vehicle)
    dt = params['control_period']
    ref = Reference(u_rd=1.0, theta_ed=0.5, psi_ed=-1.0, theta_d=0.5, psi_d=-1.0,
                    theta_e=0.0, psi_e=0.0, theta_F=0.0, psi_F=0.0, q_F=0.0, r_F=0.0)
    held = np.array([0.2, 0, 0, 0, 0.0, 0.0])
    for k in range(300):
        cmd = ctl.step(ref, np.zeros(6), held, 0.0 if k == 0 else dt)
    i = cmd.internals
    assert (i['sat_X'], i['sat_M'], i['sat_N']) == (1, 1, -1)
    assert cmd.prop_speed == pytest.approx(vehicle.prop_speed_max)
    assert abs(cmd.rudder) == pytest.approx(vehicle.fin_angle_max)
    # The errors are large (u_re -0.8 m/s, r_e, q_e) but the compensated ones are not.
    assert abs(i['u_re']) > 0.5 and abs(i['z_u']) < 0.05 * abs(i['u_re'])
    assert abs(i['xi_u']) > 0.5
    assert max(abs(i['d_u_hat']), abs(i['d_r_hat']), abs(i['d_q_hat'])) < 0.02
    # Released (the vehicle at speed and on course), the compensation decays.
    on_course = Reference(u_rd=1.0, theta_ed=0.0, psi_ed=0.0, theta_d=0.0, psi_d=0.0,
                          theta_e=0.0, psi_e=0.0, theta_F=0.0, psi_F=0.0, q_F=0.0, r_F=0.0)
    for _ in range(100):
        cmd = ctl.step(on_course, np.zeros(6), np.array([1.0, 0, 0, 0, 0, 0]), dt)
    assert abs(cmd.internals['xi_u']) < 0.01 and abs(cmd.internals['xi_r']) < 0.01


def test_retune_keeps_the_state(params, vehicle):
    ctl = make_autopilot('basmc_aware', params, vehicle)
    dt = params['control_period']
    ref = Reference(u_rd=1.0, theta_ed=0.1, psi_ed=-0.2, theta_d=0.1, psi_d=-0.2,
                    theta_e=0.0, psi_e=0.0, theta_F=0.0, psi_F=0.0, q_F=0.0, r_F=0.0)
    for k in range(50):
        ctl.step(ref, np.zeros(6), np.array([0.9, 0, 0, 0, 0, 0]), 0.0 if k == 0 else dt)
    before = (ctl.d_hat, ctl.xi, ctl.b_hat, ctl.previous, [f.x for f in ctl.filters])
    stronger = dict(params, **{'basmc_aware.k10': 1.7})
    ctl.retune(aware_gains_from(stronger), ctl.mapping)
    assert (ctl.d_hat, ctl.xi, ctl.b_hat, ctl.previous, [f.x for f in ctl.filters]) == before
    assert ctl.gains.k10 == 1.7


@pytest.mark.parametrize('key, value, message', [
    ('basmc_aware.period_gain_share', 1.0, 'period_gain_share must be in (0, 1)'),
    ('basmc_aware.period_filter_share', 0.0, 'period_filter_share must be in (0, 1)'),
    ('basmc_aware.k6', 0.0, 'k6 must be > 0'),
    ('basmc_aware.eps2', -0.1, 'eps2 must be >= 0'),
    ('basmc_aware.loop_gain_margin', 1.2, 'loop_gain_margin must be in (0, 1)'),
    ('basmc_aware.input_gain_min', 1.5, 'input_gain_min must be in (0, 1]'),
    ('basmc_aware.input_gain_max', 0.5, 'input_gain_max must be >= 1'),
    ('basmc_aware.authority', 1.5, 'authority must be in (0, 1]'),
    ('basmc_aware.pitch_max', 2.0, 'pitch_max must be in (0, 1.5708)'),
    ('basmc_aware.turn_radius', 'seven', 'turn_radius must be a number'),
])
def test_bad_gains_are_refused(params, vehicle, key, value, message):
    bad = dict(params, **{key: value})
    with pytest.raises(ConfigError, match=message.replace('(', r'\(').replace(')', r'\)')
                       .replace('*', r'\*')):
        make_autopilot('basmc_aware', bad, vehicle)


def test_bad_gains_are_refused_by_the_scenario_loader(params, vehicle):
    with pytest.raises(ConfigError,
                       match=r'method1_aware.yaml.*basmc_aware\.period_gain_share must be'):
        load_scenario(AWARE, overrides={'autopilot': {'basmc_aware.period_gain_share': 1.5}})
    missing = {k: v for k, v in params.items() if k != 'basmc_aware.pitch_max'}
    with pytest.raises(ConfigError, match='missing basmc_aware.pitch_max'):
        make_autopilot('basmc_aware', missing, vehicle)


# --- Batch: the plants apart from the model, the sharp turn ---

def batch(*files, law='basmc_aware'):
    scenario = load_scenario([os.path.join(SCENARIOS, f) for f in files],
                             overrides={'autopilot': {'law': law}})
    result = BatchRun(scenario, fast=True).run(bool(scenario.runner['stop_at_path_end']))
    return result, batch_metrics(result)


# (scenario files, per-actuator bounds on the share at a limit after convergence, the
# longest burst (s), and on the returns to a limit of all three: the propeller's start
# from rest, at its lower limit 0, to full thrust within 2 s is one). The 0.3x-thrust
# plant cannot reach u_rd (0.86 m/s at full thrust): its propeller is at the limit
# throughout, by physics. The 0.3x fins cannot hold the helix's pitch: the stern plane
# sits at its limit there.
CASES = [
    (('turn120_climb.yaml',), (0.01, 0.01, 0.06), (4.0, 3.0, 8.0), 1),
    (('turn120_climb.yaml', 'plant_thrust_3x.yaml'), (0.01, 0.01, 0.06), (4.0, 3.0, 8.0), 1),
    (('turn120_climb.yaml', 'plant_thrust_0.3x.yaml'), (1.0, 0.04, 0.04), (250.0, 6.0, 15.0),
     1),
    (('turn120_climb.yaml', 'plant_finlift_3x.yaml'), (0.01, 0.01, 0.01), (4.0, 2.0, 4.0), 1),
    (('turn120_climb.yaml', 'plant_finlift_0.3x.yaml'), (0.01, 0.1, 0.3), (4.0, 10.0, 30.0),
     3),
    (('plant_thrust_6x.yaml',), (0.01, 0.015, 0.03), (4.0, 12.0, 8.0), 2),
    (('plant_finlift_3x.yaml',), (0.01, 0.015, 0.01), (4.0, 8.0, 4.0), 1),
]


@pytest.mark.parametrize('files, share, burst, returns', CASES,
                         ids=['+'.join(c[0]) for c in CASES])
def test_no_limit_cycle_on_mismatched_plants(files, share, burst, returns):
    result, m = batch(*files)
    assert result.status == 'complete'
    for joint, s, b in zip(ACTUATOR_JOINTS, share, burst):
        assert getattr(m, f'{joint}_limit_cycle_share') == 0.0, joint
        assert getattr(m, f'{joint}_sat_share_conv') <= s, joint
        assert getattr(m, f'{joint}_sat_burst_max_s') <= b, joint
    assert sum(getattr(m, f'{j}_limit_returns') for j in ACTUATOR_JOINTS) <= returns


def test_the_paper_basmc_limit_cycles_where_the_aware_law_does_not():
    """The same bounds fail for the paper's law: on the 3x fin plant in the sharp turn
    the BASMC bangs the rudder between its limits."""
    _result, m = batch('turn120_climb.yaml', 'plant_finlift_3x.yaml', law='basmc')
    assert m.rudder_limit_cycle_share > 0.3 and m.rudder_sat_share_conv > 0.3
    _result, a = batch('turn120_climb.yaml', 'plant_finlift_3x.yaml')
    assert a.rudder_limit_cycle_share == 0.0 and a.rudder_sat_share_conv < 0.01
    # ... while the aware law still tracks: RMS cross-track after convergence.
    assert a.rms_y_e_conv_m < 0.5 * m.rms_y_e_conv_m


# --- The control period: the defaults run at 2-20 Hz ---

@pytest.mark.parametrize('period, gain, frequency', [
    (0.05, None, None), (0.1, None, None), (0.2, 0.9, None), (0.5, 0.36, 1.0)])
def test_gains_are_capped_by_the_control_period(params, vehicle, period, gain, frequency):
    """K = 0.6 / (3 T): k6, k10, k13 <= 0.9 K, filter_frequency <= 0.5 / T; nothing
    changes where the given gains are below the caps (T <= 0.1 s)."""
    ctl = make_autopilot('basmc_aware', dict(params, control_period=period), vehicle)
    g = ctl.gains
    for key, given in (('k6', 1.0), ('k10', 1.0), ('k13', 1.5)):
        assert getattr(g, key) == pytest.approx(given if gain is None else min(given, gain),
                                                rel=1e-12)
        assert getattr(g, key) < g.loop_gain
    assert g.filter_frequency == pytest.approx(frequency or 2.0, rel=1e-12)
    assert g.filter_frequency * period < 1.0
    assert len(g.capped) == (0 if gain is None else 3) + (frequency is not None)
    if gain is not None:
        assert g.capped[0] == f'k6 1 -> {gain:.4g} 1/s'


@pytest.mark.parametrize('period', [0.05, 0.5])
def test_defaults_follow_the_paper_path_at_other_control_periods(period):
    """The paper's scenario, basmc_aware with its defaults at 20 Hz and 2 Hz: the run
    completes at the end of the path, no actuator in a limit cycle, the propeller steady
    after convergence (rpm std well below the 0-1525 rpm swing of a cycle)."""
    scenario = load_scenario(AWARE, overrides={
        '/**': {'control_period': period},
        'plant': {'integration_step': 0.01 if period < 0.1 else 0.02}})
    result = BatchRun(scenario, fast=True).run(True)
    m = batch_metrics(result)
    assert result.complete
    assert m.propeller_limit_cycle_share == 0.0
    assert m.stern_plane_limit_cycle_share == 0.0
    assert m.rudder_limit_cycle_share == 0.0
    # 0.51 m at 20 Hz, 0.81 m at 2 Hz; method 2 (ILOS + PID) gives 0.94 m at either
    assert m.rms_y_e_conv_m < {0.05: 0.6, 0.5: 0.88}[period] and m.rms_z_e_conv_m < 0.35
