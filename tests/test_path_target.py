"""The Serret-Frenet error model (auv_path.error_model) and the virtual target (7)
(auv_path.virtual_target), stepped in discrete time as the lockstep protocol does."""

import math

import numpy as np
import pytest

from auv_path.error_model import (attitude_error, error_rates, position_error,
                                  tracking_errors)
from auv_path.waypoint_path import build_path
from auv_path.virtual_target import VirtualTarget

TABLE1 = [0, -20, 5, 0, -20, 45, 80, -20, 45, 80, 0, 45, 40, 0, 45, 40, 20, 45, 80, 20, 45]
TYPES1 = ['helix'] + ['line'] * 5
DT = 0.1


@pytest.fixture(scope='module')
def table1():
    return build_path(TABLE1, TYPES1, 10.0)


def straight(length=400.0):
    return build_path([0, 0, 10, length, 0, 10], ['line'], 5.0)


def pose_on(path, s):
    """eta of a vehicle on the path at s, pointing along the tangent."""
    p = path.evaluate(s)
    return np.array([*p.position, 0.0, p.theta, p.psi])


# --- error model ---

def test_position_error_signs_in_sf():
    # Level path heading north: ahead -> x_e > 0, starboard (east) -> y_e > 0, below -> z_e > 0.
    np.testing.assert_allclose(position_error([3, 2, 1], [0, 0, 0], 0.0, 0.0), [3, 2, 1])
    # Heading east: north of the target is port (y_e < 0).
    np.testing.assert_allclose(position_error([1, 0, 0], [0, 0, 0], 0.0, math.pi / 2),
                               [0, -1, 0], atol=1e-15)
    # Climbing path (theta_F > 0): a point straight above the target is above the path
    # (z_e < 0) and slightly behind along the tangent.
    theta_F = 0.3
    x_e, y_e, z_e = position_error([0, 0, -1], [0, 0, 0], theta_F, 0.0)
    assert x_e == pytest.approx(math.sin(theta_F)) and z_e == pytest.approx(-math.cos(theta_F))


def test_attitude_errors_wrap_and_scale():
    theta_F = -math.atan(1 / math.pi)
    theta_e, psi_e = attitude_error(0.1, math.radians(359.0), theta_F, math.radians(1.0))
    assert theta_e == pytest.approx(0.1 - theta_F)
    assert psi_e == pytest.approx(math.cos(theta_F) * math.radians(-2.0), abs=1e-12)
    # psi_F unwrapped by the helix (2 pi + 0.1) against a vehicle heading 0.1 rad
    _, psi_e = attitude_error(0.0, 0.1, 0.0, 2 * math.pi + 0.1)
    assert abs(psi_e) < 1e-12


def test_error_rates_match_finite_differences(table1):
    # A vehicle on a straight constant-velocity course with body rates (eta linear in t
    # with eta' = J(eta) nu at t = 0) against a target moving at u_F on an arc and on
    # the helix: the central differences of the errors converge to error_rates.
    nu = np.array([1.2, 0.1, -0.05, 0.02, 0.03, -0.04])
    for s0 in (20.0, 133.5, 205.0):
        eta0 = pose_on(table1, s0) + np.array([1.0, -2.0, 0.5, 0.2, 0.1, 0.3])
        phi, theta, psi = eta0[3:]
        from auv_common.frames import rotation_matrix
        deta = np.concatenate([
            rotation_matrix(phi, theta, psi) @ nu[:3],
            [nu[3] + math.sin(phi) * math.tan(theta) * nu[4]
             + math.cos(phi) * math.tan(theta) * nu[5],
             math.cos(phi) * nu[4] - math.sin(phi) * nu[5],
             (math.sin(phi) * nu[4] + math.cos(phi) * nu[5]) / math.cos(theta)]])
        u_F = 0.9

        def errors_at(t):
            p = table1.evaluate(s0 + u_F * t)
            return np.array(tracking_errors(eta0 + t * deta, p.position, p.theta, p.psi))

        h = 1e-5
        numeric = (errors_at(h) - errors_at(-h)) / (2 * h)
        p = table1.evaluate(s0)
        analytic = error_rates(eta0, nu, p.position, p.theta, p.psi, u_F,
                               u_F * p.dtheta_ds, u_F * p.cos_theta_dpsi_ds)
        np.testing.assert_allclose(analytic, numeric, atol=1e-7)


# --- virtual target (7) ---

def test_vehicle_moving_with_the_target_keeps_zero_error(table1):
    target = VirtualTarget(table1, k1=0.1, k2=0.2)
    s_vehicle, u_r, worst, steps = 0.0, 1.0, 0.0, 0
    out = target.step(pose_on(table1, 0.0), [u_r, 0, 0, 0, 0, 0], 0.0)
    while not out.complete:
        s_vehicle = min(s_vehicle + DT * u_r, table1.length)
        out = target.step(pose_on(table1, s_vehicle), [u_r, 0, 0, 0, 0, 0], DT)
        worst = max(worst, max(abs(e) for e in out.errors), abs(out.d_x_hat))
        steps += 1
    assert worst < 1e-9
    assert out.s == table1.length
    assert steps == math.ceil(table1.length / (DT * u_r) - 1e-9)
    # On the helix q_F = 0 and r_F = u_F R / c^2; on a 10 m fillet |rates| = u_F / 10.


@pytest.mark.parametrize('offset', [5.0, -5.0])  # vehicle ahead of / behind the target
def test_along_track_error_decays_at_rate_k2(offset):
    path, k2, u_r = straight(), 0.2, 1.0
    target = VirtualTarget(path, k1=0.0, k2=k2, s0=50.0)
    x_vehicle = 50.0 + offset
    history = []
    for k in range(300):
        eta = [x_vehicle, 0.0, 10.0, 0.0, 0.0, 0.0]
        out = target.step(eta, [u_r, 0, 0, 0, 0, 0], DT if k else 0.0)
        history.append(out.errors[0])
        x_vehicle += DT * u_r
    history = np.array(history)
    assert history[0] == pytest.approx(offset)
    assert np.all(np.sign(history) == np.sign(offset))   # no overshoot without k1
    rate = -np.polyfit(DT * np.arange(len(history)), np.log(np.abs(history)), 1)[0]
    # explicit Euler: x_k = (1 - k2 dt)^k x_0, i.e. a rate -ln(1 - k2 dt)/dt near k2
    assert rate == pytest.approx(-math.log(1 - k2 * DT) / DT, rel=1e-9)
    assert rate == pytest.approx(k2, rel=0.015)


def test_paper_gains_converge_like_the_second_order_error_dynamics():
    # With k1 = 0.1, k2 = 0.2: x_e'' + k2 x_e' + k1 x_e = 0, roots -0.1 +- 0.3 i. Stepped
    # by explicit Euler, (x_e, d_x_hat - d_x) follows the linear map A below exactly.
    k1, k2 = 0.1, 0.2
    path = straight()
    target = VirtualTarget(path, k1=k1, k2=k2, s0=100.0)
    x_vehicle, history = 95.0, []
    for k in range(900):
        out = target.step([x_vehicle, 0, 10, 0, 0, 0], [1.0, 0, 0, 0, 0, 0], DT if k else 0.0)
        history.append(out.errors[0])
        x_vehicle += DT
    a = np.array([[1 - k2 * DT, -DT], [k1 * DT, 1.0]])
    state, expected = np.array([-5.0, 0.0]), []
    for _ in history:
        expected.append(state[0])
        state = a @ state
    np.testing.assert_allclose(history, expected, atol=1e-9)
    root = np.log(np.linalg.eigvals(a)[0].astype(complex)) / DT
    assert abs(root.real) == pytest.approx(0.1, rel=0.05)
    assert abs(root.imag) == pytest.approx(0.3, rel=0.05)
    assert abs(history[-1]) < 5.0 * math.exp(-0.09 * 90.0)
    assert min(history) < 0.0 < max(history)   # underdamped: it overshoots once


def test_d_x_hat_converges_to_an_injected_along_track_disturbance():
    # The vehicle moves along the path at u_r + d_x (e.g. a current along the path):
    # x_e' = u_r - u_F + d_x, and (7) must learn d_x.
    path, u_r, d_x = straight(), 1.0, 0.15
    target = VirtualTarget(path, k1=0.1, k2=0.2, s0=20.0)
    x_vehicle = 20.0
    for k in range(2000):
        out = target.step([x_vehicle, 0, 10, 0, 0, 0], [u_r, 0, 0, 0, 0, 0], DT if k else 0.0)
        x_vehicle += DT * (u_r + d_x)
    assert out.d_x_hat == pytest.approx(d_x, abs=1e-4)
    assert abs(out.errors[0]) < 1e-4
    assert out.u_F == pytest.approx(u_r + d_x, abs=1e-4)


def test_euler_order_advances_with_the_previous_derivatives():
    path = straight()
    target = VirtualTarget(path, k1=0.1, k2=0.2, s0=10.0)
    first = target.step([13, 0, 10, 0, 0, 0], [1, 0, 0, 0, 0, 0], 0.0)
    assert first.s == 10.0 and first.d_x_hat == 0.0
    assert first.u_F == pytest.approx(1.0 + 0.2 * 3.0)
    second = target.step([13.1, 0, 10, 0, 0, 0], [1, 0, 0, 0, 0, 0], 0.25)
    assert second.s == pytest.approx(10.0 + 0.25 * first.u_F, abs=1e-12)
    assert second.d_x_hat == pytest.approx(0.25 * 0.1 * 3.0, abs=1e-12)


def test_target_waits_at_the_start_without_winding_up(table1):
    # The paper's start: vehicle at rest at the origin, target at waypoint 1 ahead of
    # it in depth: x_e < 0 and u_r = 0, so (7) asks for u_F < 0; s stays 0.
    target = VirtualTarget(table1, k1=0.1, k2=0.2)
    for k in range(50):
        out = target.step([0, 0, 0, 0, 0, 0], [0, 0, 0, 0, 0, 0], DT if k else 0.0)
        assert out.s == 0.0 and out.u_F == 0.0 and out.d_x_hat == 0.0
        assert out.u_F_law < 0.0 and out.d_x_hat_rate == 0.0
    assert out.errors[0] == pytest.approx(-5 * math.sin(math.atan(1 / math.pi)))


def test_target_stops_and_reports_complete_at_the_end():
    path = build_path([0, 0, 0, 10, 0, 0], ['line'], 1.0)
    target = VirtualTarget(path, k1=0.1, k2=0.2)
    x, completed_at = 0.0, None
    for k in range(200):
        out = target.step([x, 0, 0, 0, 0, 0], [1, 0, 0, 0, 0, 0], DT if k else 0.0)
        if out.complete and completed_at is None:
            completed_at, d_frozen = k, out.d_x_hat
        x += DT
    assert completed_at is not None and 95 <= completed_at <= 105
    assert out.s == path.length and out.u_F == 0.0 and out.q_F == 0.0
    assert out.d_x_hat == d_frozen          # frozen after completion
    assert out.errors[0] > 5.0              # the vehicle went on, the target stayed


def test_nearest_start(table1):
    s_true = 220.0
    eta = pose_on(table1, s_true) + np.array([0.0, 0.0, 1.5, 0, 0, 0])
    target = VirtualTarget(table1, k1=0.1, k2=0.2, start='nearest')
    out = target.step(eta, [1, 0, 0, 0, 0, 0], 0.0)
    assert out.s == pytest.approx(s_true, abs=1e-5)
    assert abs(out.errors[0]) < 1e-5 and out.errors[2] == pytest.approx(1.5, abs=1e-6)


@pytest.mark.parametrize('kwargs,word', [({'start': 'middle'}, 'target.start'),
                                         ({'k2': 0.0}, 'target.k2'),
                                         ({'k1': -0.1}, 'target.k1'),
                                         ({'s0': -1.0}, 'target.s0'),
                                         ({'s0': 1e4}, 'target.s0')])
def test_bad_target_settings_are_refused(table1, kwargs, word):
    settings = {'k1': 0.1, 'k2': 0.2, **kwargs}
    with pytest.raises(ValueError) as info:
        VirtualTarget(table1, **settings)
    assert word in str(info.value)
