"""The plant core (no ROS): actuators and their limits, current, uncertainty schedule,
the decoupled model, the Euler-angle guard, configuration errors."""

import math

import numpy as np
import pytest

from auv_common.propeller import rad_s_to_rpm, rpm_to_rad_s
from auv_common.vehicle_model import AttitudeSingularityError
from auv_dynamics import validation
from auv_dynamics.current import GaussMarkovCurrent
from auv_dynamics.plant import ActuatorCommand, Plant, PlantConfig, WrenchCommand
from auv_dynamics.uncertainty import MultiplierSchedule, scaled_vehicle

GM = (('speed', (0.3, 0.1, 20.0, 0.1, 0.45)), ('direction', (0.5, 0.4, 30.0, 0.0, 1.0)),
      ('elevation', (0.0, 0.05, 20.0, -0.04, 0.04)))


@pytest.fixture(scope='module')
def vehicle():
    return validation.load_vehicle()


def run(plant, command, seconds):
    outs = [plant.output()]
    for _ in range(int(round(seconds / plant.config.control_period))):
        outs.append(plant.step(command))
    return outs


def test_at_rest_stays_at_rest(vehicle):
    plant = Plant(vehicle, PlantConfig.still_water(initial_eta=(3.0, -2.0, 10.0, 0.0, 0.0, 1.0)))
    outs = run(plant, ActuatorCommand(0.0, 0.0, 0.0), 20.0)
    assert outs[-1].eta == pytest.approx((3.0, -2.0, 10.0, 0.0, 0.0, 1.0), abs=1e-12)
    assert max(abs(v) for v in outs[-1].nu) < 1e-12


def test_moving_with_the_current_stays_with_it(vehicle):
    """nu_r = 0 at the start, no thrust: the vehicle drifts exactly with the current."""
    current = (0.2, 0.2, 0.0)
    plant = Plant(vehicle, PlantConfig.still_water(current_velocity=current,
                                                   initial_nu=(0.2, 0.2, 0.0, 0.0, 0.0, 0.0)))
    outs = run(plant, ActuatorCommand(0.0, 0.0, 0.0), 30.0)
    assert max(abs(v) for v in outs[-1].nu_r) < 1e-12
    assert outs[-1].eta[:3] == pytest.approx((6.0, 6.0, 0.0), abs=1e-9)


def test_from_rest_in_a_current_it_drifts_with_the_current(vehicle):
    current = (0.2, 0.2, 0.0)
    # at rest over ground
    plant = Plant(vehicle, PlantConfig.still_water(current_velocity=current))
    outs = run(plant, ActuatorCommand(0.0, 0.0, 0.0), 200.0)
    speed_r = [math.hypot(*o.nu_r[:3]) for o in outs]
    assert speed_r[0] == pytest.approx(math.hypot(0.2, 0.2))
    assert all(b <= a + 1e-12 for a, b in zip(speed_r[::50], speed_r[50::50]))  # decays
    assert speed_r[-1] < 0.25 * speed_r[0]
    # Over the last 50 s the position moved with the current, up to the (small, decaying)
    # relative speed: |displacement - v_c dt| <= max|nu_r| dt. (Axial drag is weak: the
    # vehicle weathervanes and still backs through the water at ~0.05 m/s.)
    window = outs[-501:]
    moved = np.array(window[-1].eta[:2]) - np.array(window[0].eta[:2])
    slip = max(math.hypot(*o.nu_r[:3]) for o in window)
    assert np.linalg.norm(moved - np.array(current[:2]) * 50.0) <= slip * 50.0
    assert np.linalg.norm(moved) > 0.7 * math.hypot(*current) * 50.0


def test_froude_krylov_keeps_a_neutral_body_with_a_changing_current(vehicle):
    """Time-varying current, W = B, CG = CB, moving with the water: nu_r stays 0."""
    neutral = vehicle.replace(z_g=0.0)
    mean = GaussMarkovCurrent.vector(0.3, 0.5, 0.0)
    config = PlantConfig.still_water(current_model='gauss_markov', current_gauss_markov=GM,
                                     current_seed=4, initial_nu=mean + (0.0, 0.0, 0.0))
    plant = Plant(neutral, config)
    outs = run(plant, ActuatorCommand(0.0, 0.0, 0.0), 30.0)
    currents = {o.current_ned for o in outs}
    assert len(currents) > 100  # it did vary
    assert max(abs(v) for o in outs for v in o.nu_r) < 1e-9
    # And the absolute velocity equals the current (in body axes).
    assert outs[-1].nu[:3] == pytest.approx(outs[-1].current_body, abs=1e-9)


def test_gauss_markov_current_is_bounded_and_seeded():
    def samples(seed, n=5000):
        c = GaussMarkovCurrent(GM[0][1], GM[1][1], GM[2][1], seed, 0.1)
        return np.array([c.next() for _ in range(n)])

    a, b, other = samples(7), samples(7), samples(8)
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, other)
    speed = np.linalg.norm(a, axis=1)
    assert speed.min() >= 0.1 - 1e-12 and speed.max() <= 0.45 + 1e-12
    direction = np.arctan2(a[:, 1], a[:, 0])
    assert direction.min() >= -1e-12 and direction.max() <= 1.0 + 1e-12
    elevation = np.arcsin(a[:, 2] / speed)
    assert np.abs(elevation).max() <= 0.04 + 1e-9
    assert speed.std() > 0.02  # it moves


def test_uncertainty_schedule_values(vehicle):
    schedule = MultiplierSchedule([0.0, 120.0, 240.0], [1.2, 1.0, 0.8])
    assert [schedule(t) for t in (0.0, 119.99, 120.0, 239.9, 240.0, 350.0, 1000.0)] == \
        [1.2, 1.2, 1.0, 1.0, 0.8, 0.8, 0.8]
    scaled = scaled_vehicle(vehicle, 1.2)
    assert scaled.X_uu == pytest.approx(1.2 * vehicle.X_uu)
    assert scaled.N_uudr == pytest.approx(1.2 * vehicle.N_uudr)
    assert scaled.X_udot == pytest.approx(1.2 * vehicle.X_udot)
    assert scaled.mass == vehicle.mass and scaled.K_T == pytest.approx(vehicle.K_T)
    with pytest.raises(ValueError, match='uncertainty.times'):
        MultiplierSchedule([5.0, 10.0], [1.0, 1.0])
    with pytest.raises(ValueError, match='multipliers'):
        MultiplierSchedule([0.0], [-1.0])


def test_multiplier_in_force_and_its_effect(vehicle):
    config = PlantConfig.still_water(model='decoupled', uncertainty_times=(0.0, 30.0),
                                     uncertainty_multipliers=(1.2, 0.8), initial_rpm=1500.0,
                                     initial_nu=(1.4, 0, 0, 0, 0, 0))
    plant = Plant(vehicle, config)
    outs = run(plant, ActuatorCommand(rpm_to_rad_s(1500.0), 0.0, 0.0), 60.0)
    assert outs[0].multiplier == 1.2 and outs[299].multiplier == 1.2
    assert outs[300].multiplier == 0.8 and outs[-1].multiplier == 0.8
    # Drag scaled, thrust not: steady speed 1.544 / sqrt(multiplier).
    assert outs[299].nu_r[0] == pytest.approx(1.5436 / math.sqrt(1.2), rel=0.01)
    assert outs[-1].nu_r[0] == pytest.approx(1.5436 / math.sqrt(0.8), rel=0.01)


def test_actuator_limits(vehicle):
    plant = Plant(vehicle, PlantConfig.still_water(initial_nu=(1.5, 0, 0, 0, 0, 0)))
    command = ActuatorCommand(rpm_to_rad_s(3000.0), math.radians(40.0), math.radians(-40.0))
    outs = run(plant, command, 3.0)
    T = plant.config.control_period
    rpm = [rad_s_to_rpm(o.actuators[0]) for o in outs]
    stern = [math.degrees(o.actuators[1]) for o in outs]
    rudder = [math.degrees(o.actuators[2]) for o in outs]
    assert max(rpm) == pytest.approx(vehicle.prop_rpm_max)
    assert max(stern) == pytest.approx(13.6) and min(rudder) == pytest.approx(-13.6)
    for series, rate in ((rpm, vehicle.prop_rpm_rate_max), (stern, vehicle.fin_rate_max_deg_s),
                         (rudder, vehicle.fin_rate_max_deg_s)):
        steps = np.abs(np.diff(series))
        assert steps.max() <= rate * T + 1e-9
        assert steps.max() == pytest.approx(rate * T)  # it does move at the limit
    # The fins reach the limit after 13.6 / 30 s, not at once.
    assert stern[4] == pytest.approx(12.0) and stern[5] == pytest.approx(13.6)
    with pytest.raises(ValueError, match='not finite'):
        plant.step(ActuatorCommand(float('nan'), 0.0, 0.0))


def test_decoupled_plant_follows_model_3_exactly(vehicle):
    """Against an independent fine integration of (3) written from docs/method.md here."""
    from scipy.integrate import solve_ivp
    v = vehicle
    m = v.mass
    X_tau, M_tau, N_tau = 2.0, 0.3, -0.2
    current = (0.1, -0.05, 0.02)
    nu0 = (0.5, 0.1, -0.05, 0.2, 0.05, -0.1)
    eta0 = (1.0, 2.0, 3.0, 0.1, 0.05, 0.3)

    def f(t, s):
        x, y, z, phi, th, psi, u, vv, w, p, q, r = s
        J1 = np.array([
            [math.cos(psi) * math.cos(th), -math.sin(psi) * math.cos(phi)
             + math.cos(psi) * math.sin(th) * math.sin(phi),
             math.sin(psi) * math.sin(phi) + math.cos(psi) * math.cos(phi) * math.sin(th)],
            [math.sin(psi) * math.cos(th), math.cos(psi) * math.cos(phi)
             + math.sin(phi) * math.sin(th) * math.sin(psi),
             -math.cos(psi) * math.sin(phi) + math.sin(th) * math.sin(psi) * math.cos(phi)],
            [-math.sin(th), math.cos(th) * math.sin(phi), math.cos(th) * math.cos(phi)]])
        pos = J1 @ [u, vv, w] + np.array(current)
        ang = [p + math.sin(phi) * math.tan(th) * q + math.cos(phi) * math.tan(th) * r,
               math.cos(phi) * q - math.sin(phi) * r,
               (math.sin(phi) * q + math.cos(phi) * r) / math.cos(th)]
        M_HS = -v.z_g * v.weight * math.sin(th)
        acc = [v.X_uu * abs(u) * u / (m - v.X_udot) + X_tau / (m - v.X_udot),
               v.Y_vv * abs(vv) * vv / (m - v.Y_vdot),
               v.Z_ww * abs(w) * w / (m - v.Z_wdot),
               v.K_pp * abs(p) * p / (v.I_xx - v.K_pdot),
               ((v.M_qq * abs(q) + v.M_uq * u) * q + M_HS + M_tau) / (v.I_yy - v.M_qdot),
               ((v.N_rr * abs(r) + v.N_ur * u) * r + N_tau) / (v.I_zz - v.N_rdot)]
        return list(pos) + ang + acc

    uc = np.array(validation_body_current(eta0, current))
    nu_abs = tuple(np.array(nu0) + np.concatenate([uc, [0, 0, 0]]))
    config = PlantConfig.still_water(model='decoupled', command_input='wrench',
                                     current_velocity=current, initial_eta=eta0,
                                     initial_nu=nu_abs)
    plant = Plant(vehicle, config)
    outs = run(plant, WrenchCommand(X_tau, M_tau, N_tau), 10.0)
    ref = solve_ivp(f, (0.0, 10.0), list(eta0) + list(nu0), rtol=1e-11, atol=1e-12,
                    t_eval=[o.t for o in outs], method='DOP853')
    got = np.array([o.eta + o.nu_r for o in outs]).T
    np.testing.assert_allclose(got, ref.y, atol=1e-7)
    assert abs(outs[-1].nu_r[0] - nu0[0]) > 0.1  # it did evolve


def validation_body_current(eta, current):
    from auv_dynamics.plant import body_current
    return body_current(eta, current)


def test_decoupled_rhs_is_auv_common_model(vehicle):
    from auv_common.decoupled_model import decoupled_acceleration
    from auv_dynamics.plant import decoupled_rhs
    x = (0.0, 0.0, 0.0, 0.1, -0.2, 0.3, 1.1, 0.1, -0.1, 0.05, 0.02, -0.03)
    got = decoupled_rhs(x, vehicle, 3.0, 0.5, -0.4, 0.0, 0.0, 0.0)
    want = decoupled_acceleration(vehicle, x[6:], x[3], x[4], 3.0, 0.5, -0.4)
    np.testing.assert_array_equal(np.array(got[6:]), want)


def test_euler_singularity_fails_naming_theta(vehicle):
    # An initial pitch there is a configuration error naming the key (the loader's one line).
    with pytest.raises(ValueError, match=r'initial\.eta\[4\] \(pitch\).*theta = 86\.00 deg'):
        Plant(vehicle, PlantConfig.still_water(initial_eta=(0, 0, 0, 0, math.radians(86.0), 0)))
    plant = Plant(vehicle, PlantConfig.still_water(command_input='wrench',
                                                   initial_eta=(0, 0, 0, 0, math.radians(80.0), 0)))
    with pytest.raises(AttitudeSingularityError, match='theta'):
        run(plant, WrenchCommand(0.0, 20.0, 0.0), 10.0)


def test_configuration_errors_name_the_setting(vehicle):
    with pytest.raises(ValueError, match='model'):
        Plant(vehicle, PlantConfig.still_water(model='linear'))
    with pytest.raises(ValueError, match='integration_step'):
        Plant(vehicle, PlantConfig.still_water(integration_step=0.03))
    with pytest.raises(ValueError, match='command_input'):
        Plant(vehicle, PlantConfig.still_water(command_input='joystick'))
    with pytest.raises(ValueError, match='initial.eta'):
        Plant(vehicle, PlantConfig.still_water(initial_eta=(0.0, 0.0)))
    with pytest.raises(ValueError, match='current.velocity'):
        Plant(vehicle, PlantConfig.still_water(current_velocity=(0.1, float('nan'), 0.0)))
    with pytest.raises(ValueError, match='WrenchCommand'):
        Plant(vehicle, PlantConfig.still_water(command_input='wrench')).step(
            ActuatorCommand(0, 0, 0))


def test_config_from_the_default_parameter_file():
    from auv_common.params import default_files, merge_parameter_files, parameters_for
    config = PlantConfig.from_parameters(parameters_for('plant', merge_parameter_files(
        default_files())))
    assert config.model == 'coupled' and config.command_input == 'actuator'
    assert config.current_velocity == (0.2, 0.2, 0.0)
    assert config.uncertainty_times == (0.0, 120.0, 240.0)
    assert config.uncertainty_multipliers == (1.2, 1.0, 0.8)
    assert config.initial_eta == (0.0,) * 6
    assert config.substeps() == round(0.1 / config.integration_step)


def test_multiplier_schedule_knows_where_it_is_constant():
    from auv_dynamics.uncertainty import MultiplierSchedule
    schedule = MultiplierSchedule([0.0, 120.0, 240.0], [1.2, 1.0, 0.8])
    assert schedule.constant_over(0.0, 119.99) and schedule.constant_over(250.0, 1e6)
    assert not schedule.constant_over(119.9, 120.0)      # the switch at 120 s is inside
    assert schedule.constant_over(120.0, 120.08)         # starts at the switch: 1.0 throughout
    assert not schedule.constant_over(100.0, 250.0)


def test_still_water_takes_its_settings_from_config():
    """One default per setting: still_water is config/plant.yaml's, calm and at rest."""
    from auv_common.params import node_defaults
    defaults = node_defaults('plant')
    config = PlantConfig.still_water(initial_rpm=900.0)
    assert (config.control_period, config.integration_step, config.model,
            config.command_input) == (defaults['control_period'],
                                      defaults['integration_step'], defaults['model'],
                                      defaults['command_input'])
    assert config.current_velocity == (0.0, 0.0, 0.0) and config.uncertainty_multipliers == (1.0,)
    assert config.initial_rpm == 900.0 and config.initial_eta == (0.0,) * 6
    with pytest.raises(TypeError):
        PlantConfig(model='coupled')     # no defaults in code
