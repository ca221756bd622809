"""Path geometry (auv_path.geometry): the paper's path of Table 1, its junctions, the
frame rates against the geometry, and the errors for degenerate input."""

import math
import os

import numpy as np
import pytest

from auv_common.params import ConfigError, read_parameter_file
from auv_path.error_model import sf_rows
from auv_path.path_node import check_parameters
from auv_path.geometry import Arc, Helix, tangent_vector
from auv_path.waypoint_path import build_path, path_from_parameters

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TABLE1 = [0, -20, 5, 0, -20, 45, 80, -20, 45, 80, 0, 45, 40, 0, 45, 40, 20, 45, 80, 20, 45]
TYPES1 = ['helix'] + ['line'] * 5


@pytest.fixture(scope='module')
def default_path():
    values = read_parameter_file(os.path.join(REPO, 'config', 'path.yaml'))['path']
    return path_from_parameters(values)


def junction_jumps(path):
    """(largest tangent jump, largest position jump) over the junctions of a path."""
    tangent_jump = position_jump = 0.0
    for a, b in zip(path.segments[:-1], path.segments[1:]):
        tangent_jump = max(tangent_jump, np.linalg.norm(a.tangent(a.length) - b.tangent(0.0)))
        position_jump = max(position_jump, np.linalg.norm(a.point(a.length) - b.point(0.0)))
    return tangent_jump, position_jump


def interior_points(path, per_segment=7):
    for index, (start, seg) in enumerate(zip(path.starts, path.segments)):
        for k in range(1, per_segment + 1):
            yield index, start + seg.length * k / (per_segment + 1)


def test_default_config_is_table1(default_path):
    direct = build_path(TABLE1, TYPES1, 10.0, 20.0, 40.0, 1.0, 'clockwise', 0.0)
    assert direct.length == pytest.approx(default_path.length, abs=1e-12)
    start = default_path.evaluate(0.0)
    # P_P(0) = [0, -20, 5, -atan(1/pi), 0] (docs/method.md §6)
    np.testing.assert_allclose(start.position, [0.0, -20.0, 5.0], atol=1e-12)
    assert start.theta == pytest.approx(-math.atan(1.0 / math.pi), abs=1e-12)
    assert start.psi == pytest.approx(0.0, abs=1e-12)
    np.testing.assert_allclose(default_path.position(default_path.length), [80, 20, 45],
                               atol=1e-9)


def test_tangent_and_position_continuous_at_every_junction(default_path):
    tangent_jump, position_jump = junction_jumps(default_path)
    assert len(default_path.segments) == 9  # helix, junction arc, 3 lines, 4 fillets
    assert tangent_jump < 1e-9
    assert position_jump < 1e-9
    # psi_F is continuous too (not wrapped): the helix turns it from 0 to 2 pi.
    for s in default_path.junctions():
        assert default_path.evaluate(s - 1e-9).psi == pytest.approx(
            default_path.evaluate(s + 1e-9).psi, abs=1e-7)
    assert default_path.evaluate(131.0).psi == pytest.approx(
        131.0 / default_path.segments[0].c, abs=1e-12)


def test_helix_elevation_length_and_sense(default_path):
    helix = default_path.segments[0]
    assert isinstance(helix, Helix)
    radius, pitch = 20.0, 40.0
    assert helix.length == pytest.approx(2 * math.pi * math.hypot(radius, pitch / (2 * math.pi)),
                                         abs=1e-12)
    assert helix.theta == pytest.approx(-math.atan(1 / math.pi), abs=1e-12)
    # Clockwise seen from above around the axis (0, 0): west -> north -> east -> south.
    quarter = helix.length / 4
    for k, (x, y) in enumerate([(0, -20), (20, 0), (0, 20), (-20, 0), (0, -20)]):
        p = default_path.position(k * quarter)
        np.testing.assert_allclose(p, [x, y, 5 + 10 * k], atol=1e-9)
    # Curvature R / c^2 from the frame rates (theta' = 0 on a helix).
    point = default_path.evaluate(50.0)
    assert point.dtheta_ds == 0.0
    assert point.cos_theta_dpsi_ds == pytest.approx(
        radius / (radius ** 2 + (pitch / 2 / math.pi) ** 2))


def test_helix_counterclockwise_turns_left():
    waypoints = [0, 20, 5, 0, 20, 45]
    path = build_path(waypoints, ['helix'], 10.0, 20.0, 40.0, 1.0, 'counterclockwise', 0.0)
    assert path.evaluate(10.0).psi < 0.0
    np.testing.assert_allclose(path.position(path.length / 4), [20, 0, 15], atol=1e-9)


def test_arcs_have_curvature_one_over_radius(default_path):
    arcs = [seg for seg in default_path.segments if isinstance(seg, Arc)]
    assert len(arcs) == 5
    for arc in arcs:
        for u in np.linspace(0.0, arc.length, 5):
            frame = arc.frame(u)
            curvature = math.hypot(frame[5], frame[6])  # |dt/ds| = sqrt(theta'^2 + (c psi')^2)
            assert curvature == pytest.approx(1.0 / 10.0, abs=1e-12)
            # and from the geometry: second difference of the position
            h = 1e-3
            if h < u < arc.length - h:
                second = (arc.point(u + h) - 2 * arc.point(u) + arc.point(u - h)) / h ** 2
                assert np.linalg.norm(second) == pytest.approx(0.1, rel=1e-5)


def test_length_against_hand_computation(default_path):
    r = 10.0
    helix = 2 * math.pi * math.hypot(20.0, 40.0 / (2 * math.pi))
    # The paper's construction (no rounding at waypoint 2): lines 80+20+40+20+40 minus the
    # four 90 deg corners, each of which saves 2 r - pi r / 2.
    paper = helix + 200.0 - 4 * (2 * r - math.pi * r / 2)
    assert paper == pytest.approx(314.7, abs=0.05)
    # Ours: at waypoint 2 the helix (diving at gamma) pulls up on an arc of radius r in
    # the vertical plane and leaves it on the line tangent to that arc through waypoint
    # 3. In (north, down) coordinates of that plane, from waypoint 2:
    gamma = math.atan(1 / math.pi)
    centre = np.array([r * math.sin(gamma), -r * math.cos(gamma)])
    q = np.array([80.0, 0.0]) - centre
    dist = np.linalg.norm(q)
    climb = math.asin(r / dist) - math.atan2(q[1], q[0])   # elevation of the new line
    junction = r * (gamma + climb) + math.sqrt(dist ** 2 - r ** 2)
    # After it: corner 3 is still 90 deg (the line has no east component): setback r.
    ours = helix + junction - r + 4 * (math.pi * r / 2) + (20 - 2 * r) + (40 - 2 * r) \
        + (20 - 2 * r) + (40 - r)
    assert default_path.length == pytest.approx(ours, abs=1e-9)
    assert default_path.length - paper == pytest.approx(0.050, abs=0.001)
    assert default_path.segments[2].theta == pytest.approx(climb, abs=1e-12)


def test_position_is_the_integral_of_the_tangent(default_path):
    # Composite Simpson on each segment of the tangent t(theta_F, psi_F).
    position = default_path.position(0.0).copy()
    for start, seg in zip(default_path.starts, default_path.segments):
        n = 200
        u = np.linspace(0.0, seg.length, 2 * n + 1)
        t = np.array([tangent_vector(*seg.frame(v)[3:5]) for v in u])
        weights = np.ones(2 * n + 1)
        weights[1:-1:2], weights[2:-1:2] = 4, 2
        position = position + (seg.length / (6 * n)) * (weights @ t)
        np.testing.assert_allclose(position, default_path.position(start + seg.length),
                                   atol=1e-8)


def test_frame_rates_match_finite_differences(default_path):
    h = 1e-5
    worst = 0.0
    for _, s in interior_points(default_path):
        a, p, b = (default_path.evaluate(s - h), default_path.evaluate(s),
                   default_path.evaluate(s + h))
        dtheta = (b.theta - a.theta) / (2 * h)
        dpsi = (b.psi - a.psi) / (2 * h)
        worst = max(worst, abs(dtheta - p.dtheta_ds),
                    abs(math.cos(p.theta) * dpsi - p.cos_theta_dpsi_ds))
        # the tangent is the derivative of the position
        dp = (b.position - a.position) / (2 * h)
        np.testing.assert_allclose(dp, tangent_vector(p.theta, p.psi), atol=1e-8)
    assert worst < 1e-7


def test_rotation_r1_orthonormal_with_tangent_first(default_path):
    for _, s in interior_points(default_path, 3):
        p = default_path.evaluate(s)
        r1 = np.array(sf_rows(p.theta, p.psi))
        np.testing.assert_allclose(r1 @ r1.T, np.eye(3), atol=1e-12)
        assert np.linalg.det(r1) == pytest.approx(1.0, abs=1e-12)
        np.testing.assert_allclose(r1[0], default_path.tangent(s), atol=1e-12)


def test_three_d_corner_filleted_in_its_plane():
    corner = np.array([50.0, 0.0, 0.0])
    path = build_path([0, 0, 0, *corner, 50, 40, 30], ['line', 'line'], 15.0)
    arc = path.segments[1]
    assert isinstance(arc, Arc)
    t1, t2 = np.array([1.0, 0, 0]), np.array([0, 0.8, 0.6])
    normal = np.cross(t1, t2)
    for u in np.linspace(0, arc.length, 9):
        assert abs(normal @ (arc.point(u) - corner)) < 1e-12
        assert np.linalg.norm(arc.point(u) - arc.centre) == pytest.approx(15.0, abs=1e-12)
    np.testing.assert_allclose(arc.tangent(arc.length), t2, atol=1e-12)
    assert arc.angle == pytest.approx(math.pi / 2, abs=1e-12)
    assert junction_jumps(path)[0] < 1e-9
    # a heading and a depth change: theta_F goes 0 -> -asin(0.6) on the arc
    assert path.evaluate(path.length).theta == pytest.approx(-math.asin(0.6), abs=1e-12)


def test_line_helix_line_junctions_are_smooth():
    # A line into a helix (which starts with the line's azimuth) and a line out of it.
    start = np.array([0.0, 0.0, 5.0])
    w2 = np.array([40.0, 10.0, 5.0])
    w3 = w2 + [0.0, 0.0, 30.0]          # one full turn, pitch 30
    w4 = w3 + [60.0, -20.0, 0.0]
    path = build_path([*start, *w2, *w3, *w4], ['line', 'helix', 'line'], 8.0,
                      helix_radius=15.0, helix_pitch=30.0, helix_turns=1.0)
    tangent_jump, position_jump = junction_jumps(path)
    assert tangent_jump < 1e-9 and position_jump < 1e-9
    kinds = [seg.kind for seg in path.segments]
    assert kinds == ['line', 'arc', 'helix', 'arc', 'line']
    np.testing.assert_allclose(path.position(path.length), w4, atol=1e-9)
    # the helix keeps both of its waypoints
    helix_start = path.starts[2]
    np.testing.assert_allclose(path.position(helix_start), w2, atol=1e-9)
    np.testing.assert_allclose(path.position(helix_start + path.segments[2].length), w3,
                               atol=1e-9)


def test_nearest_arc_length_finds_the_foot_of_the_perpendicular(default_path):
    for s_true in (10.0, 133.0, 170.0, 210.0, 300.0):
        p = default_path.evaluate(s_true)
        side = np.cross(tangent_vector(p.theta, p.psi), [0.0, 0.0, 1.0])
        side /= np.linalg.norm(side)
        found = default_path.nearest_arc_length(p.position + 0.7 * side)
        assert found == pytest.approx(s_true, abs=1e-5)


@pytest.mark.parametrize('waypoints,types,radius,words', [
    ([0, 0, 0], [], 10.0, ['at least two waypoints']),
    ([0, 0, 0, 10, 0, 0, 10, 0, 0, 30, 0, 0], ['line'] * 3, 5.0,
     ['waypoints 2 and 3', 'same point']),
    ([0, 0, 0, 10, 0, 0, 0, 1, 0], ['line'] * 2, 10.0, ['waypoint 2', 'too sharp']),
    ([0, 0, 0, 30, 0, 0, 30, 12, 0, 60, 12, 0], ['line'] * 3, 10.0,
     ['waypoint 3', 'too sharp']),
    ([0, 0, 0, 10, 0, 0, 0, 0, 0], ['line'] * 2, 1.0, ['waypoint 2', 'reverses']),
    ([0, 0, 0, 10, 0, 0, 10, 10, 0], ['line'] * 2, 0.0, ['path.fillet_radius', '> 0']),
    ([0, 0, 0, 10, 0, 0, 10, 10, 0], ['line'] * 2, -2.0, ['path.fillet_radius', '> 0']),
    ([0, 0, 0, 10, 0, 0, float('nan'), 10, 0], ['line'] * 2, 2.0,
     ['waypoint 3', 'not finite']),
    ([0, 0, 0, 10, float('inf'), 0], ['line'], 2.0, ['waypoint 2', 'not finite']),
    ([0, 0, 0, 10, 0, 0, 10, 10], ['line'] * 2, 2.0, ['triples']),
    ([0, 0, 0, 10, 0, 0], ['line', 'line'], 2.0, ['path.segment_types', 'one per leg']),
    ([0, 0, 0, 10, 0, 0], ['spline'], 2.0, ['leg 1', 'spline']),
    ([0, 0, 0, 0, 0, 10], ['line'], 2.0, ['waypoint 1 to 2', 'vertical']),
    ([0, -20, 5, 0, -20, 40], ['helix'], 10.0, ['waypoint 2', 'ends at']),
])
def test_degenerate_input_is_refused_with_a_clear_message(waypoints, types, radius, words):
    with pytest.raises(ConfigError) as info:
        build_path(waypoints, types, radius)
    for word in words:
        assert word in str(info.value)


@pytest.mark.parametrize('option,value', [('helix_radius', 0.0), ('helix_radius', -1.0),
                                          ('helix_turns', 0.0), ('helix_pitch', math.nan),
                                          ('helix_sense', 'sideways')])
def test_bad_helix_parameters_are_refused(option, value):
    with pytest.raises(ConfigError) as info:
        build_path(TABLE1, TYPES1, 10.0, **{option: value})
    assert 'path.helix.' + option.split('_')[1] in str(info.value)


def test_check_parameters_accepts_the_defaults_and_names_bad_keys():
    from auv_common.params import DEFAULT_FILES, merge_parameter_files, parameters_for
    # The path node's parameters: its section and /** (u_rd, vehicle.* for the
    # feasibility check).
    values = parameters_for('path', merge_parameter_files(
        [os.path.join(REPO, 'config', name) for name in DEFAULT_FILES]))
    assert check_parameters(values).warnings == []      # the paper's path is feasible
    for key, bad, word in (('path.sample_spacing', 0.0, 'path.sample_spacing'),
                           ('target.start', 'somewhere', 'target.start'),
                           ('path.waypoints', [0.0, 0.0, 0.0], 'at least two waypoints')):
        with pytest.raises(ValueError) as info:
            check_parameters({**values, key: bad})
        assert word in str(info.value)
