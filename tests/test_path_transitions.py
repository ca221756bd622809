"""Curvature-continuous path transitions (auv_path.clothoid, path.transition: clothoid):
G2 at every junction, the frame against finite differences and the quadrature against an
adaptive one, the constructions' geometry, the paper's default path unchanged, bad options
refused, and what the option does to the fins and the overshoot in batch runs."""

import math
import os

import numpy as np
import pytest
from scipy.integrate import quad

from auv_common.params import ConfigError, config_dir
from auv_path.clothoid import AngleBlend, Clothoid, Transition
from auv_path.geometry import tangent_vector
from auv_path.waypoint_path import build_path

TABLE1 = [0, -20, 5, 0, -20, 45, 80, -20, 45, 80, 0, 45, 40, 0, 45, 40, 20, 45, 80, 20, 45]
TYPES1 = ['helix'] + ['line'] * 5
TURN120 = [0.0, 0.0, 30.0, 60.0, 0.0, 30.0, 30.0, 51.9615, 20.0, 0.0, 0.0, 20.0]
LAWNMOWER = [0, 0, 10, 80, 0, 10, 80, 20, 10, 0, 20, 10, 0, 40, 10, 80, 40, 10, 80, 60, 15,
             0, 60, 15, 0, 80, 15, 80, 80, 15]
SPIRAL = 6.0      # m, config/path.yaml's path.clothoid.spiral_length
# G2 tolerance: position (m), angles (rad) and frame rates (rad/m) on both sides of every
# junction agree to this (they are equal up to rounding and the 1e-13 of the solvers).
G2_TOL = 1e-9
SCENARIOS = os.path.join(config_dir(), 'scenarios')


def clothoid(waypoints, types, radius=10.0, **options):
    return build_path(waypoints, types, radius, transition='clothoid',
                      spiral_length=options.pop('spiral_length', SPIRAL), **options)


def line_helix_line():
    w1, w2 = np.array([0.0, 0.0, 5.0]), np.array([40.0, 10.0, 5.0])
    w3 = w2 + [0.0, 0.0, 30.0]
    w4 = w3 + [60.0, -20.0, 0.0]
    return [*w1, *w2, *w3, *w4], ['line', 'helix', 'line'], dict(
        helix_radius=15.0, helix_pitch=30.0, helix_turns=1.0)


PATHS = {
    'paper': lambda **kw: clothoid(TABLE1, TYPES1, **kw),
    'turn120': lambda **kw: clothoid(TURN120, ['line'] * 3, **kw),
    'lawnmower': lambda **kw: clothoid(LAWNMOWER, ['line'] * 9, **kw),
    'line-helix-line': lambda **kw: clothoid(*line_helix_line()[:2], 8.0,
                                             **line_helix_line()[2], **kw),
    # a corner that turns in heading and depth at once, then one in depth only
    '3-D corners': lambda **kw: clothoid([0, 0, 0, 50, 0, 0, 50, 40, 30, 100, 40, 30],
                                         ['line'] * 3, 15.0, **kw),
}


def junction_jumps(path):
    """Largest difference of (x, y, z, theta, psi, dtheta/ds, cos(theta) dpsi/ds) across
    the junctions of segments and, inside transitions, of their pieces."""
    worst = np.zeros(7)
    pairs = list(zip(path.segments[:-1], path.segments[1:]))
    for seg in path.segments:
        pieces = getattr(seg, 'pieces', [])
        pairs += list(zip(pieces[:-1], pieces[1:]))
    for a, b in pairs:
        fa, fb = np.array(a.frame(a.length)), np.array(b.frame(0.0))
        worst = np.maximum(worst, np.abs(fa - fb))
    return worst


@pytest.mark.parametrize('name', sorted(PATHS))
def test_curvature_and_frame_rates_continuous_at_every_junction(name):
    path = PATHS[name]()
    assert any(seg.kind == 'transition' for seg in path.segments)
    jumps = junction_jumps(path)
    assert jumps.max() < G2_TOL, (name, jumps)


def test_the_arc_option_steps_where_the_clothoid_option_does_not():
    arcs = build_path(TABLE1, TYPES1, 10.0)
    jumps = junction_jumps(arcs)
    # r_F / u_F steps by 1/R at the ends of every fillet, q_F / u_F at the junction arc
    assert jumps[6] == pytest.approx(0.1, abs=1e-9)
    assert jumps[5] == pytest.approx(0.1, abs=1e-9)
    assert jumps[:5].max() < 1e-9                      # G1 all the same
    assert junction_jumps(PATHS['paper']())[5:].max() < G2_TOL


@pytest.mark.parametrize('name', sorted(PATHS))
def test_frame_consistent_with_finite_differences(name):
    path = PATHS[name]()
    h = 1e-5
    worst_rate = worst_tangent = worst_curvature = 0.0
    for s in np.linspace(0.5, path.length - 0.5, 700):
        a, p, b = path.evaluate(s - h), path.evaluate(s), path.evaluate(s + h)
        if not a.segment == p.segment == b.segment:
            continue
        worst_rate = max(worst_rate, abs((b.theta - a.theta) / (2 * h) - p.dtheta_ds),
                         abs(math.cos(p.theta) * (b.psi - a.psi) / (2 * h)
                             - p.cos_theta_dpsi_ds))
        tangent = tangent_vector(p.theta, p.psi)
        worst_tangent = max(worst_tangent,
                            np.abs((b.position - a.position) / (2 * h) - tangent).max())
        # |dt/ds| from the second difference of the position = the curvature of the rates
        h2 = 1e-3
        if path.evaluate(s - h2).segment == path.evaluate(s + h2).segment == p.segment:
            second = (path.position(s + h2) - 2 * p.position + path.position(s - h2)) / h2 ** 2
            worst_curvature = max(worst_curvature, abs(
                np.linalg.norm(second) - math.hypot(p.dtheta_ds, p.cos_theta_dpsi_ds)))
    assert worst_rate < 1e-7
    assert worst_tangent < 1e-8
    assert worst_curvature < 1e-4


def test_position_quadrature_against_an_adaptive_one():
    spiral = Clothoid([1.0, 2.0, 3.0], [1.0, 0.0, 0.0], [0.0, 0.6, 0.8], 0.02, 0.35, 9.0)
    for u in (0.7, 4.0, spiral.length):
        x, y = (quad(lambda v, f=f: f(spiral.phi(v)), 0.0, u, epsabs=1e-13, epsrel=0.0,
                     limit=200)[0] for f in (math.cos, math.sin))
        expected = spiral.start + x * spiral.t0 + y * spiral.n0
        assert np.abs(spiral.point(u) - expected).max() < 1e-12
    # a piece of constant curvature is a circular arc: its points in closed form
    arc = Clothoid([0.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0], 0.1, 0.1, 10.0 * math.pi)
    for u in np.linspace(0.0, arc.length, 7):
        expected = [10.0 * (1.0 - math.cos(u / 10.0)), 10.0 * math.sin(u / 10.0), 0.0]
        assert np.abs(arc.point(u) - expected).max() < 1e-12
    blend = AngleBlend([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0], 0.01, 0.04,
                       0.35, 0.2, -0.4, 8.0)
    for u in (1.0, 5.0, 8.0):
        expected = [quad(lambda v, i=i: blend.tangent(v)[i], 0.0, u, epsabs=1e-13,
                         epsrel=0.0, limit=200)[0] for i in range(3)]
        assert np.abs(blend.point(u) - expected).max() < 1e-12


def test_paper_default_path_unchanged():
    """path.transition: arc (the default) builds the paper's path exactly as before."""
    path = build_path(TABLE1, TYPES1, 10.0)
    assert path.length == pytest.approx(314.7581735472055, abs=1e-9)
    assert [seg.kind for seg in path.segments] == ['helix', 'arc', 'line', 'arc', 'arc',
                                                   'line', 'arc', 'arc', 'line']
    explicit = build_path(TABLE1, TYPES1, 10.0, transition='arc', spiral_length=3.0)
    for s in explicit.sample_arc_lengths(1.0):
        a, b = path.evaluate(s), explicit.evaluate(s)
        assert np.array_equal(a.position, b.position)
        assert (a.theta, a.psi, a.dtheta_ds, a.cos_theta_dpsi_ds) == \
            (b.theta, b.psi, b.dtheta_ds, b.cos_theta_dpsi_ds)


def test_corners_keep_the_radius_where_the_legs_have_room():
    # 120 deg corners on 60 m legs: spiral - arc of 10 m - spiral
    path = PATHS['turn120']()
    corners = [seg for seg in path.segments if seg.kind == 'transition']
    assert len(corners) == 2
    for corner in corners:
        assert [p.length for p in corner.pieces][::2] == pytest.approx([SPIRAL, SPIRAL])
        assert max(p.kappa1 for p in corner.pieces) == pytest.approx(0.1, abs=1e-12)
        assert corner.pieces[0].kappa0 == corner.pieces[-1].kappa1 == 0.0
    # the spirals push the tangent points out: the straight legs are shorter than with arcs
    arcs = build_path(TURN120, ['line'] * 3, 10.0)
    assert path.segments[0].length < arcs.segments[0].length - 2.0


def test_uturns_are_one_transition_without_a_dip():
    """The paper's corners 3-4 and 5-6 meet with no straight between them: one
    spiral - arc - spiral per U-turn, cut where the fillets met, curvature > 0 there."""
    path = PATHS['paper']()
    labels = [seg.label for seg in path.segments]
    assert labels[3:5] == ['corner at waypoint 3 (80, -20, 45)',
                           'corner at waypoint 4 (80, 0, 45)']
    for index, start in ((3, [70.0, -20.0, 45.0]), (6, [50.0, 0.0, 45.0])):
        first, second = path.segments[index], path.segments[index + 1]
        at_split = first.frame(first.length)
        assert abs(at_split[6]) > 0.099          # the arc's curvature, not 0
        assert first.pieces[0].kappa0 == 0.0 and second.pieces[-1].kappa1 == 0.0
        # the tangent at the split is that of the leg between the two waypoints
        heading = at_split[4] % (2 * math.pi)
        assert heading == pytest.approx(math.pi / 2, abs=1e-9)
        # it starts where the first fillet did (the legs have no slack): 10 m before
        np.testing.assert_allclose(first.pieces[0].start, start, atol=1e-9)


def test_helix_junction_lands_on_the_line_through_both_waypoints():
    path = PATHS['paper']()
    helix, junction, line = path.segments[:3]
    assert helix.kind == 'helix' and junction.kind == 'transition' and line.kind == 'line'
    # the helix is left L/2 = spiral_length before waypoint 2; the line is waypoint 2 -> 3
    assert helix.length == pytest.approx(path.segments[0].c * 2 * math.pi - SPIRAL, abs=1e-9)
    np.testing.assert_allclose(line.direction, [1.0, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(line.start[1:], [-20.0, 45.0], atol=1e-9)
    assert line.start[0] > 0.0
    # it starts with the helix's curvature and ends straight
    start, end = junction.frame(0.0), junction.frame(junction.length)
    assert start[6] == pytest.approx(helix.frame(helix.length)[6], abs=1e-12)
    assert end[5:] == pytest.approx((0.0, 0.0), abs=1e-12)
    # the mirror image (a line into a helix) is G2 and keeps the helix's end waypoint
    mirrored = PATHS['line-helix-line']()
    assert [seg.kind for seg in mirrored.segments] == ['line', 'transition', 'helix',
                                                       'transition', 'line']
    np.testing.assert_allclose(mirrored.position(mirrored.length), [100, -10, 35], atol=1e-9)


def test_three_d_corner_stays_in_its_plane():
    corner = np.array([50.0, 0.0, 0.0])
    t1, t2 = np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.8, 0.6])
    path = clothoid([0, 0, 0, *corner, 50, 40, 30], ['line', 'line'], 15.0)
    transition = path.segments[1]
    assert isinstance(transition, Transition)
    normal = np.cross(t1, t2)
    for u in np.linspace(0.0, transition.length, 11):
        assert abs(normal @ (transition.point(u) - corner)) < 1e-12
    np.testing.assert_allclose(transition.tangent(transition.length), t2, atol=1e-12)
    assert path.evaluate(path.length).theta == pytest.approx(-math.asin(0.6), abs=1e-12)
    # theta_F and psi_F both change on it: q_F and r_F are both fed
    mid = transition.frame(transition.length / 2)
    assert abs(mid[5]) > 0.01 and abs(mid[6]) > 0.01


@pytest.mark.parametrize('options, words', [
    ({'transition': 'spline'}, ['path.transition', "'spline'"]),
    ({'transition': 'clothoid', 'spiral_length': 0.0}, ['path.clothoid.spiral_length', '> 0']),
    ({'transition': 'clothoid', 'spiral_length': -2.0}, ['path.clothoid.spiral_length']),
    ({'transition': 'clothoid', 'spiral_length': math.nan}, ['path.clothoid.spiral_length']),
    ({'transition': 'clothoid', 'spiral_length': None}, ['path.clothoid.spiral_length']),
])
def test_bad_transition_options_are_named(options, words):
    with pytest.raises(ConfigError) as info:
        build_path(TABLE1, TYPES1, 10.0, **options)
    for word in words:
        assert word in str(info.value)


def test_junction_longer_than_the_helix_is_refused():
    with pytest.raises(ConfigError) as info:
        clothoid([0, 0, 0, 0, 0, 1, 40, 0, 1], ['helix', 'line'], 10.0, spiral_length=20.0,
                 helix_radius=1.0, helix_pitch=1.0, helix_turns=1.0)
    assert 'waypoint 2' in str(info.value) and 'too short' in str(info.value)


def test_scenario_loader_refuses_bad_options():
    from auv_bringup.scenario import load_scenario
    for overrides, word in (({'path.transition': 'bezier'}, 'path.transition'),
                            ({'path.transition': 'clothoid', 'path.clothoid.spiral_length':
                              -1.0}, 'path.clothoid.spiral_length')):
        with pytest.raises(ConfigError) as info:
            load_scenario(overrides={'path': overrides})
        assert word in str(info.value)


# --- What the option does in closed loop (batch runs, both methods) ---------------------

@pytest.fixture(scope='module')
def turn120_runs():
    """Batch runs of the 120 deg turns, method 1 and 2, with arcs and with clothoids."""
    from auv_batch.batch import BatchRun, batch_metrics
    from auv_bringup.scenario import load_scenario
    runs = {}
    for method, extra in (('method1', []), ('method2', ['../methods/method2.yaml'])):
        for option, layer in (('arc', []), ('clothoid', ['clothoid.yaml'])):
            files = [os.path.join(SCENARIOS, f) for f in ['turn120_climb.yaml'] + extra + layer]
            result = BatchRun(load_scenario(files), fast=True).run()
            assert result.status == 'complete'
            runs[method, option] = (result, batch_metrics(result))
    return runs


@pytest.mark.parametrize('method', ['method1', 'method2'])
def test_clothoid_transitions_calm_the_fins_in_the_120_deg_turns(turn120_runs, method):
    (arc_run, arc), (clo_run, clo) = turn120_runs[method, 'arc'], turn120_runs[method, 'clothoid']
    # r_F no longer steps: its largest change in one control period drops > 10x
    arc_step = np.abs(np.diff(arc_run.extra['target'][:, 2])).max()
    clo_step = np.abs(np.diff(clo_run.extra['target'][:, 2])).max()
    assert arc_step > 0.05 and clo_step < 0.1 * arc_step
    # the rudder and the stern plane move less (measured: -41 % / -31 % method 1,
    # -36 % / -20 % method 2)
    assert clo.rudder_tv_radps < 0.75 * arc.rudder_tv_radps
    assert clo.stern_plane_tv_radps < 0.9 * arc.stern_plane_tv_radps
    # and the tracking is no worse
    assert clo.rms_y_e_conv_m < arc.rms_y_e_conv_m + 0.02
    assert clo.max_overshoot_y_m < arc.max_overshoot_y_m + 0.05


def test_clothoid_transitions_halve_method1s_overshoot_in_the_120_deg_turns(turn120_runs):
    arc, clo = turn120_runs['method1', 'arc'][1], turn120_runs['method1', 'clothoid'][1]
    assert clo.max_overshoot_y_m < 0.6 * arc.max_overshoot_y_m      # 1.14 -> 0.53 m
    assert clo.rms_y_e_conv_m < 0.8 * arc.rms_y_e_conv_m            # 0.42 -> 0.31 m
