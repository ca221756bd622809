"""The coupled REMUS-100 model against docs/vehicle.md and first principles (core, no ROS)."""

import math

import numpy as np
import pytest

from auv_common import propeller
from auv_common.vehicle_model import (added_mass_matrix, coupled_coefficients, coupled_rhs,
                                      mass_matrix)
from auv_dynamics import validation


def fossen_added_mass_forces(vehicle, nu_r):
    """-C_A(nu_r) nu_r in Fossen's matrix form built from M_A (C.5), 6 floats (N, N m).

    C_A = [[0, -S(a1)], [-S(a1), -S(a2)]] with [a1; a2] = M_A nu_r.
    """
    nu_r = np.asarray(nu_r, dtype=float)
    a = added_mass_matrix(vehicle) @ nu_r
    lin, ang = nu_r[:3], nu_r[3:]
    # C_A nu = [-a1 x w; -a1 x v - a2 x w] (S(a) b = a x b), so -C_A nu is:
    force = np.cross(a[:3], ang)
    moment = np.cross(a[:3], lin) + np.cross(a[3:], ang)
    return np.concatenate([force, moment])


def prestero_added_mass_forces(vehicle, nu_r):
    """The added-mass Coriolis force as Prestero's cross terms (C.6, C.8), 6 floats.

    Prestero keeps no roll (K) cross term: the K entry is 0.
    """
    u, v, w, p, q, r = (float(x) for x in nu_r)
    c = vehicle
    return np.array([
        c.X_wq * w * q + c.X_qq * q * q + c.X_vr * v * r + c.X_rr * r * r,
        c.Y_ura * u * r + c.Y_wp * w * p + c.Y_pq * p * q,
        c.Z_uqa * u * q + c.Z_vp * v * p + c.Z_rp * r * p,
        0.0,
        c.M_uwa * u * w + c.M_uqa * u * q + c.M_vp * v * p + c.M_rp * r * p,
        c.N_uva * u * v + c.N_ura * u * r + c.N_wp * w * p + c.N_pq * p * q])


@pytest.fixture(scope='module')
def vehicle():
    return validation.load_vehicle()


@pytest.fixture(scope='module')
def figures(vehicle):
    """The validation figures at the default step and at half of it."""
    step = validation.default_step()
    return validation.figures(vehicle, step), validation.figures(vehicle, step / 2.0)


def test_steady_speed_at_1500_rpm(figures):
    full, _ = figures
    assert full['steady_speed_m_s'] == pytest.approx(1.54, rel=0.03)
    assert full['straight_fins_deg'] < 0.1  # the hold feedback has vanished: fins at zero


def test_turn_with_4_deg_rudder(figures):
    full, _ = figures
    # Positive rudder: N_uudr < 0, so the vehicle turns to port (negative yaw rate).
    assert full['turn_yaw_rate_deg_s'] < 0.0
    assert 9.0 * 0.85 <= abs(full['turn_yaw_rate_deg_s']) <= 9.5 * 1.15
    assert 1.38 * 0.97 <= full['turn_surge_m_s'] <= 1.40 * 1.03
    assert 0.03 <= abs(full['turn_sway_m_s']) <= 0.08


def test_pitch_response_signs_and_size(figures):
    full, _ = figures
    up = [full[f'pitch_-4deg_at_{t:g}s_deg'] for t in validation.PITCH_TIMES]
    down = [full[f'pitch_+8deg_at_{t:g}s_deg'] for t in validation.PITCH_TIMES]
    assert all(p > 0.0 for p in up) and all(b > a for a, b in zip(up, up[1:]))
    assert all(p < 0.0 for p in down) and all(b < a for a, b in zip(down, down[1:]))
    # Loose checks (docs/vehicle.md: re-implementations run 20-25 % weaker than the thesis).
    assert 24.5 * 0.6 <= up[-1] <= 24.5 * 1.2
    assert -36.5 * 1.2 <= down[-1] <= -36.5 * 0.6
    assert full['depth_-4deg_at_3.8s_m'] < 0.0 < full['depth_+8deg_at_3.8s_m']


def test_steady_roll_from_propeller_torque(figures, vehicle):
    full, _ = figures
    assert -6.5 <= full['steady_roll_deg'] <= -3.5
    # Static balance: z_g W sin(phi) = K_prop.
    expected = math.degrees(math.asin(vehicle.prop_torque_nominal / (vehicle.z_g * vehicle.weight)))
    assert full['steady_roll_deg'] == pytest.approx(expected, abs=0.1)


def test_halving_the_step_changes_the_figures_by_less_than_one_percent(figures):
    full, half = figures
    for name, value in full.items():
        if name == 'straight_fins_deg':
            continue  # a residue near zero, not a figure
        assert abs(half[name] - value) <= 0.01 * abs(value), name


def test_propeller_law(vehicle):
    n = propeller.rpm_to_rad_s(1500.0)
    assert n == pytest.approx(157.07963, rel=1e-7)
    assert propeller.rad_s_to_rpm(n) == pytest.approx(1500.0, rel=1e-12)
    assert propeller.thrust(vehicle, n) == pytest.approx(3.86, rel=1e-9)
    assert propeller.thrust(vehicle, -n) == pytest.approx(-3.86, rel=1e-9)
    assert propeller.thrust(vehicle, n / 2) == pytest.approx(3.86 / 4, rel=1e-9)
    assert vehicle.K_T == pytest.approx(0.0157, rel=0.01)
    # the inverse of docs/method.md §5, ahead and (reverse) astern
    gain = propeller.thrust_gain(vehicle)
    assert propeller.speed_for(gain, 3.86) == pytest.approx(n, rel=1e-12)
    assert propeller.speed_for(gain, -3.86 / 4) == pytest.approx(-n / 2, rel=1e-12)
    # the plant's per-(rad/s)^2 form is the same law
    thrust, torque = propeller.gains_rad_s(vehicle)
    assert thrust * n * n == pytest.approx(3.86, rel=1e-12)
    assert torque * n * n == pytest.approx(-0.543, rel=1e-12)
    assert propeller.max_thrust(vehicle) == pytest.approx(3.86 * (1525.0 / 1500.0) ** 2,
                                                          rel=1e-12)


def _accel(c, x, ds=0.0, dr=0.0):
    return np.array(coupled_rhs(x, c, 0.0, 0.0, 0.0, 0.0, ds, dr, 0, 0, 0, 0, 0, 0))


def test_fin_signs_from_first_principles(vehicle):
    c = coupled_coefficients(vehicle)
    x = [0.0] * 6 + [1.5, 0.0, 0.0, 0.0, 0.0, 0.0]
    delta = math.radians(5.0)
    base = _accel(c, x)
    rudder = _accel(c, x, dr=delta) - base
    stern = _accel(c, x, ds=delta) - base
    minv = np.linalg.inv(mass_matrix(vehicle))
    # The change of acceleration is M^-1 times the fin force of C.10, nothing else.
    f_r = np.array([0, vehicle.Y_uudr, 0, 0, 0, vehicle.N_uudr]) * 1.5 ** 2 * delta
    f_s = np.array([0, 0, vehicle.Z_uuds, 0, vehicle.M_uuds, 0]) * 1.5 ** 2 * delta
    np.testing.assert_allclose(rudder[6:], minv @ f_r, atol=1e-12)
    np.testing.assert_allclose(stern[6:], minv @ f_s, atol=1e-12)
    # Positive rudder: yaw acceleration of the sign of N_uudr (< 0: to port).
    assert np.sign(rudder[11]) == np.sign(vehicle.N_uudr) == -1
    # Positive stern plane: pitch acceleration of the sign of M_uuds (< 0: nose down).
    assert np.sign(stern[10]) == np.sign(vehicle.M_uuds) == -1


def test_prestero_cross_terms_agree_with_fossen_added_mass_form(vehicle):
    rng = np.random.default_rng(3)
    for _ in range(200):
        nu = rng.uniform(-1.0, 1.0, 6) * np.array([2.0, 0.5, 0.5, 1.0, 1.0, 1.0])
        u, v, w, p, q, r = nu
        prestero = prestero_added_mass_forces(vehicle, nu)
        fossen = fossen_added_mass_forces(vehicle, nu)
        # The thesis rounds M_rp, N_pq (4.86 vs K_pdot - N_rdot = 4.81) and M_uwa, N_uva
        # (34.6 vs 34.57); everything else agrees exactly.
        tol = 0.06 * (abs(r * p) + abs(p * q)) + 0.04 * (abs(u * w) + abs(u * v)) + 1e-12
        assert np.all(np.abs(prestero - fossen) <= tol), (nu, prestero, fossen)
    # And the force is not trivially small: a sway-yaw state has a sizeable X force.
    nu = np.array([1.5, 0.2, 0.0, 0.0, 0.0, 0.3])
    assert abs(fossen_added_mass_forces(vehicle, nu)[0]) > 1.0


def test_rest_is_an_equilibrium_with_neutral_buoyancy(vehicle):
    c = coupled_coefficients(vehicle)
    assert vehicle.weight == vehicle.buoyancy
    assert np.all(_accel(c, [1.0, 2.0, 3.0, 0.0, 0.0, 0.7] + [0.0] * 6) == 0.0)
    # With B > W the vehicle rises (z decreases): the heave acceleration is negative.
    c_light = coupled_coefficients(vehicle.replace(buoyancy=vehicle.weight + 7.0))
    assert _accel(c_light, [0.0] * 12)[8] < 0.0


def test_froude_krylov_term_signs(vehicle):
    """A current accelerating north: a neutral body with CG = CB keeps up with the water
    (no relative acceleration); with the CG below the CB it pitches nose down."""
    x = [0.0] * 12
    neutral = coupled_coefficients(vehicle.replace(z_g=0.0))
    acc = coupled_rhs(x, neutral, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0.05, 0.0, 0.0)
    assert np.allclose(acc[6:], 0.0, atol=1e-15)
    pendulum = coupled_coefficients(vehicle)
    acc = coupled_rhs(x, pendulum, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0.05, 0.0, 0.0)
    assert acc[10] < 0.0
