"""The guidance laws' core (auv_guidance.ilos, error_rates, kinematic_loop), no ROS:
offsets of plain LOS, convergence of the improved and classic ILOS, the boundary-layer
switch, overshoot, analytic derivatives, the Euler order and input checks."""

import math

import numpy as np
import pytest

from auv_common.params import ConfigError
from auv_guidance.error_rates import position_error_rate
from auv_guidance.ilos import ClassicILOS, ImprovedILOS, PathFrame, TrackingErrors, reference_from
from auv_guidance.laws import make_guidance
from auv_guidance.kinematic_loop import default_parameters, simulate
from auv_path.error_model import position_error

ALPHA, BETA = 0.05, 0.2  # rad


@pytest.fixture(scope='module')
def params():
    return default_parameters()


def plain(params):
    return dict(params, **{'improved.k3': 0.0, 'improved.k4': 0.0})


def test_defaults_are_the_papers_gains(params):
    assert params['law'] == 'improved_ilos'
    assert (params['improved.k3'], params['improved.k4']) == (0.02, 0.05)
    assert params['improved.delta_theta'] == params['improved.delta_psi'] == 6.0
    assert params['improved.delta_z'] == params['improved.delta_y'] == 2.0
    assert params['u_rd'] == 1.0


def test_plain_los_leaves_the_current_offset(params):
    run = simulate(make_guidance('improved_ilos', plain(params)), ALPHA, BETA, duration=200.0)
    assert run.final('y') == pytest.approx(6.0 * math.tan(BETA), abs=1e-4)   # 1.2163 m
    assert run.final('z') == pytest.approx(-6.0 * math.tan(ALPHA), abs=1e-4)  # -0.3003 m
    # The classic law without integral action is the same plain LOS.
    classic = dict(params, **{'classic.sigma_y': 0.0, 'classic.sigma_z': 0.0})
    run = simulate(make_guidance('classic_ilos', classic), ALPHA, BETA, duration=200.0)
    assert run.final('y') == pytest.approx(6.0 * math.tan(BETA), abs=1e-4)
    assert run.final('z') == pytest.approx(-6.0 * math.tan(ALPHA), abs=1e-4)


@pytest.mark.parametrize('y0,z0', [(0.0, 0.0), (10.0, -10.0)])
def test_improved_ilos_removes_the_offset_and_estimates_the_angles(params, y0, z0):
    law = make_guidance('improved_ilos', params)
    run = simulate(law, ALPHA, BETA, y0=y0, z0=z0, duration=400.0)
    assert abs(run.final('y')) < 1e-3 and abs(run.final('z')) < 1e-3
    # In the exact kinematics the estimates converge to tan(alpha), tan(beta).
    assert law.beta_hat == pytest.approx(math.tan(BETA), abs=1e-4)
    assert law.alpha_hat == pytest.approx(math.tan(ALPHA), abs=1e-4)
    assert law.beta_hat == pytest.approx(BETA, rel=0.02)
    assert law.alpha_hat == pytest.approx(ALPHA, rel=0.02)


def test_boundary_layer_switches_adaptation(params):
    run = simulate(make_guidance('improved_ilos', params), ALPHA, BETA, y0=10.0, z0=-10.0,
                   duration=100.0)
    for axis, est, switch, layer in (('y', 'beta_hat', 'k_beta', 2.0),
                                     ('z', 'alpha_hat', 'k_alpha', 2.0)):
        error = run.y_e if axis == 'y' else run.z_e
        inside = np.abs(error) <= layer
        first = int(np.argmax(inside))
        assert first > 0  # it started outside
        # Outside: plain LOS, the estimate has not moved and the switch is 0.
        assert np.all(run.internals[est][:first + 1] == 0.0)  # +1: Euler order, moves next
        assert np.all(run.internals[switch][:first] == 0.0)
        assert np.all(run.internals[switch] == inside.astype(float))
        # Inside: it adapts.
        assert abs(run.internals[est][first + 20]) > 1e-3


def test_no_adaptation_when_plain_los_offset_exceeds_the_layer(params):
    # Delta_psi tan(beta) = 3 m > Delta_y = 2 m: the paper's condition is violated, the
    # error never enters the layer and the law stays plain LOS.
    beta = math.atan(0.5)
    law = make_guidance('improved_ilos', params)
    run = simulate(law, 0.0, beta, y0=10.0, duration=200.0)
    assert law.beta_hat == 0.0
    assert run.final('y') == pytest.approx(3.0, abs=1e-3)


def test_classic_ilos_removes_the_offset(params):
    law = make_guidance('classic_ilos', params)
    run = simulate(law, ALPHA, BETA, y0=10.0, z0=-10.0, duration=400.0)
    assert abs(run.final('y')) < 1e-3 and abs(run.final('z')) < 1e-3
    # Its integral holds the bias: sigma y_int / Delta -> tan(beta),
    # sigma z_int / Delta -> -tan(alpha).
    assert 0.25 * law.y_int / 6.0 == pytest.approx(math.tan(BETA), abs=1e-4)
    assert 0.25 * law.z_int / 6.0 == pytest.approx(-math.tan(ALPHA), abs=1e-4)


def test_improved_overshoots_less_than_classic_from_10m(params):
    shoot = {}
    for law in ('improved_ilos', 'classic_ilos'):
        for sign in (1.0, -1.0):
            run = simulate(make_guidance(law, params), ALPHA, BETA, y0=10 * sign,
                           z0=10 * sign, duration=250.0)
            shoot[law, sign] = (run.overshoot('y'), run.overshoot('z'))
    for axis in (0, 1):
        worst = {law: max(shoot[law, 1.0][axis], shoot[law, -1.0][axis])
                 for law in ('improved_ilos', 'classic_ilos')}
        assert worst['improved_ilos'] < 0.7 * worst['classic_ilos']
        # Approaching against the current's push (from -10 m), less overshoot in each axis.
        assert shoot['improved_ilos', -1.0][axis] < shoot['classic_ilos', -1.0][axis]


@pytest.mark.parametrize('law', ['improved_ilos', 'classic_ilos'])
def test_analytic_derivatives_match_finite_differences(params, law):
    dt = 0.01
    run = simulate(make_guidance(law, params), ALPHA, BETA, y0=3.0, z0=-2.5, duration=60.0,
                   dt=dt)
    usable = np.ones(len(run.t), bool)
    usable[:2] = usable[-1] = False  # the initial attitude step; the end
    for switch in ('k_alpha', 'k_beta'):  # the layers' switches make the rates jump
        if switch in run.internals:
            changes = np.nonzero(np.diff(run.internals[switch]))[0]
            assert len(changes) >= 1
            for c in changes:
                usable[max(c - 1, 0):c + 3] = False
    for name in ('psi_ed', 'theta_ed'):
        angle, rate = getattr(run, name), getattr(run, name + '_dot')
        central = np.r_[0.0, (angle[2:] - angle[:-2]) / (2 * dt), 0.0]
        assert np.max(np.abs(rate[usable])) > 0.01  # the check has something to check
        assert np.max(np.abs(central - rate)[usable]) < 2e-4


def test_position_error_rate_matches_finite_differences_on_a_helix():
    # Target on a descending right-hand helix (radius 20 m, pitch 40 m), vehicle on a
    # wandering trajectory nearby with sideslip and attack.
    radius, pitch, u_F = 20.0, 40.0, 1.1
    theta_F = -math.atan(pitch / (2 * math.pi * radius))
    k = math.cos(theta_F) / radius  # dpsi_F/ds

    def target(t):
        s = u_F * t
        psi = k * s
        centre = np.array([0.0, radius, 0.0])
        p = centre + radius * np.array([math.sin(psi), -math.cos(psi), 0.0])
        p[2] = -s * math.sin(theta_F)
        return p, theta_F, psi

    def vehicle(t):
        eta = np.array([3 * math.sin(0.1 * t) + t, 2.0 + 0.3 * t, 1.0 - 0.1 * t,
                        0.1 * math.sin(t), 0.2 + 0.05 * t, 0.5 * t])
        eta_dot = np.array([0.3 * math.cos(0.1 * t) + 1, 0.3, -0.1, 0.1 * math.cos(t), 0.05, 0.5])
        return eta, eta_dot

    from auv_common.frames import rotation_matrix
    for t in (0.0, 3.0, 7.5):
        eta, eta_dot = vehicle(t)
        nu = np.zeros(6)
        nu[:3] = rotation_matrix(*eta[3:]).T @ eta_dot[:3]  # absolute body velocity
        p, th, ps = target(t)
        q_F, r_F = 0.0, u_F * math.cos(th) * k
        rate = position_error_rate(eta, nu, p, th, ps, u_F, q_F, r_F)
        h = 1e-5
        ahead = position_error(vehicle(t + h)[0][:3], *target(t + h))
        behind = position_error(vehicle(t - h)[0][:3], *target(t - h))
        np.testing.assert_allclose(rate, np.subtract(ahead, behind) / (2 * h), atol=1e-6)


def test_reference_absolute_angle_rates_match_finite_differences():
    def at(t):
        frame = PathFrame(theta_F=0.3 * math.sin(t), psi_F=2.0 * t, q_F=0.3 * math.cos(t),
                          r_F=2.0 * math.cos(0.3 * math.sin(t)))
        errors = TrackingErrors(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0)
        return reference_from(1.0, 0.1 * t, 0.1, 0.2 * math.cos(t), -0.2 * math.sin(t),
                              errors, frame)
    h = 1e-6
    for t in (0.2, 1.0, 2.5):
        ref = at(t)
        theta_fd = (at(t + h).theta_d - at(t - h).theta_d) / (2 * h)
        psi_fd = (at(t + h).psi_d - at(t - h).psi_d) / (2 * h)
        assert ref.theta_d_dot == pytest.approx(theta_fd, abs=1e-6)
        assert ref.psi_d_dot == pytest.approx(psi_fd, abs=1e-6)


@pytest.mark.parametrize('law', ['improved_ilos', 'classic_ilos'])
def test_derivatives_bounded_across_a_segment_switch(params, law):
    # Line -> arc of radius 10 m at u_F = 1 m/s: r_F steps 0 -> 0.1 rad/s (and q_F 0 -> 0.1
    # for a vertical arc) with the vehicle 1.5 m off to the side and 1 m below.
    guidance = make_guidance(law, params)
    eta = np.array([-0.5, 1.5, 1.0, 0.0, 0.05, 0.1])
    nu = np.array([1.0, 0.15, -0.03, 0.0, 0.0, 0.0])
    target = np.zeros(3)
    before = after = None
    for k, (q_F, r_F) in enumerate([(0.0, 0.0)] * 5 + [(0.1, 0.1)] * 5):
        x_e, y_e, z_e = position_error(eta[:3], target, 0.0, 0.0)
        rates = position_error_rate(eta, nu, target, 0.0, 0.0, 1.0, q_F, r_F)
        errors = TrackingErrors(x_e, y_e, z_e, eta[4], eta[5], rates[1], rates[2], nu[0])
        ref = guidance.step(errors, PathFrame(0.0, 0.0, q_F, r_F), 0.0 if k == 0 else 0.1).reference
        if k == 4:
            before = ref
        if k == 5:
            after = ref
    # The angles do not jump; the rates jump by at most |jump| * distance / Delta.
    assert after.theta_ed == pytest.approx(before.theta_ed, abs=0.01)
    assert after.psi_ed == pytest.approx(before.psi_ed, abs=0.01)
    distance = math.sqrt(0.5 ** 2 + 1.5 ** 2 + 1.0 ** 2)
    for name in ('theta_ed_dot', 'psi_ed_dot'):
        jump = abs(getattr(after, name) - getattr(before, name))
        assert math.isfinite(jump) and 0.0 < jump <= 0.1 * distance / 6.0 + 0.01
    assert abs(after.psi_d_dot - before.psi_d_dot) < 0.2  # the r_F step itself plus the above


def test_euler_order_advances_with_the_previous_derivatives(params):
    law = make_guidance('improved_ilos', params)
    errors = TrackingErrors(0.0, 1.0, -0.5, 0.02, -0.1, -0.05, 0.03, 1.0)
    frame = PathFrame(0.1, 0.2, 0.0, 0.0)
    first = law.step(errors, frame, 0.0)
    beta_dot, alpha_dot = first.internal_rates[1], first.internal_rates[0]
    assert first.internals[:2] == (0.0, 0.0) and beta_dot > 0.0 and alpha_dot > 0.0
    second = law.step(TrackingErrors(0.0, 5.0, 5.0, 0.0, 0.0, 0.0, 0.0, 1.0), frame, 0.1)
    # Advanced by the derivative computed at the first instant, not at the second.
    assert second.internals[0] == pytest.approx(0.1 * alpha_dot, abs=1e-15)
    assert second.internals[1] == pytest.approx(0.1 * beta_dot, abs=1e-15)
    assert second.internal_rates[:2] == (0.0, 0.0)  # |y_e|, |z_e| > 2: outside the layers
    classic = make_guidance('classic_ilos', params)
    first = classic.step(errors, frame, 0.0)
    second = classic.step(errors, frame, 0.5)
    assert second.internals[0] == pytest.approx(0.5 * first.internal_rates[0], abs=1e-15)


def test_reference_fields_and_classic_expression(params):
    frame = PathFrame(theta_F=0.3, psi_F=3.1, q_F=0.0, r_F=0.0)
    errors = TrackingErrors(0.0, -2.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0)
    ref = make_guidance('classic_ilos', params).step(errors, frame, 0.0).reference
    psi_d = 3.1 + math.atan(2.0 / 6.0)  # beyond pi: wrapped
    assert ref.psi_d == pytest.approx(psi_d - 2 * math.pi)
    assert ref.psi_ed == pytest.approx(math.cos(0.3) * math.atan(2.0 / 6.0))
    assert ref.theta_ed == pytest.approx(math.atan(1.0 / 6.0))
    assert ref.theta_d == pytest.approx(0.3 + math.atan(1.0 / 6.0))
    assert len(ref.values()) == len(ref.rates()) == 11


def test_bad_input_and_config_are_named(params):
    with pytest.raises(ConfigError, match='law must be one of'):
        make_guidance('pure_pursuit', params)
    with pytest.raises(ConfigError, match='improved.delta_psi must be > 0'):
        make_guidance('improved_ilos', dict(params, **{'improved.delta_psi': 0.0}))
    with pytest.raises(ConfigError, match='classic.sigma_y must be >= 0'):
        make_guidance('classic_ilos', dict(params, **{'classic.sigma_y': -1.0}))
    with pytest.raises(ConfigError, match='missing improved.k4'):
        make_guidance('improved_ilos', {k: v for k, v in params.items() if k != 'improved.k4'})
    law = make_guidance('improved_ilos', params)
    good = TrackingErrors(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0)
    with pytest.raises(ValueError, match='y_e is not finite'):
        law.step(TrackingErrors(0.0, math.nan, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0), PathFrame(0, 0, 0, 0),
                 0.1)
    with pytest.raises(ValueError, match='dt must be'):
        law.step(good, PathFrame(0, 0, 0, 0), -0.1)
    with pytest.raises(ValueError, match='steeper'):
        law.step(good, PathFrame(1.55, 0, 0, 0), 0.1)
    assert isinstance(law, ImprovedILOS)
    assert isinstance(make_guidance('classic_ilos', params), ClassicILOS)
