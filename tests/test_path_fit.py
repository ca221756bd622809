"""The path fitted to the vehicle (path.fit_to_vehicle, auv_path.fitting): the paper's
path unchanged, tight fillets and a steep dive made flyable and then followed in batch,
a path whose legs have no room said so, a bad margin refused, and the command lines
printing what changed and what the check finds."""

import math
import os

import numpy as np
import pytest

from auv_batch.batch import BatchRun, batch_metrics
from auv_bringup.scenario import load_scenario, main as scenario_main
from auv_common.params import ConfigError, config_dir, vehicle_from_parameters
from auv_path.feasibility import check_path, maneuver_limits, over_ground
from auv_path.fitting import fit_limits, fit_path
from auv_path.parameters import mission_current, path_and_target

SCENARIOS = os.path.join(config_dir(), 'scenarios')
FITTED = os.path.join(config_dir(), 'methods', 'fitted_path.yaml')


def scenario(*files, **path_overrides):
    return load_scenario([os.path.join(SCENARIOS, f) for f in files] + [FITTED],
                         overrides={'path': path_overrides} if path_overrides else None)


def limits_of(values):
    return maneuver_limits(vehicle_from_parameters(values, 'path'), values['u_rd'])


def run(sc):
    result = BatchRun(sc, fast=True).run(True)
    return result, batch_metrics(result)


# Still water: the plant's current 0 and the path checked and fitted with none.
STILL = {'path.feasibility_current': 0.0, 'path.feasibility_current_margin': 0.0}
NO_CURRENT = {'current.velocity': [0.0, 0.0, 0.0]}


def still(*files):
    return load_scenario([os.path.join(SCENARIOS, f) for f in files] + [FITTED],
                         overrides={'path': STILL, 'plant': NO_CURRENT})


@pytest.mark.parametrize('layers', [(), ('clothoid.yaml',)])
def test_the_papers_path_is_unchanged_for_the_remus_in_still_water(layers):
    """Within the margin already (10 m fillets against 1.5 x 6.59 m, 17.7 deg against
    26.8 / 1.5 deg): no change, the same numbers at every arc length."""
    fitted = still(*layers).node('path')
    plain = load_scenario([os.path.join(SCENARIOS, f) for f in layers] or None).node('path')
    (path, changes), _ = path_and_target(fitted)
    (reference, reference_changes), _ = path_and_target(plain)
    assert changes == () and reference_changes == ()
    assert path.length == reference.length
    for s in np.linspace(0.0, path.length, 97):
        a, b = path.evaluate(s), reference.evaluate(s)
        assert np.array_equal(a.position, b.position) and a.theta == b.theta


def test_the_papers_path_fitted_in_the_papers_current_keeps_the_margin_over_ground():
    """The paper's current (path.feasibility_current 0.283 m/s + 0.05 m/s): the vehicle
    turns on 6.04 x 1.333 m over ground and dives at 20.2 deg, so the fit grows the
    fillets to at least 1.5 times that radius over ground and lays the helix down; the
    changes say which current. The paper's scenario (not fitted) keeps its path: the same
    as in still water."""
    values = scenario().node('path')
    current = mission_current(values)
    assert current.speed == pytest.approx(0.283 + 0.05)
    limits = limits_of(values)
    fitted, _ = path_and_target(values)
    _, _, fitted_values = fit_path(values, limits, current.speed)
    ground = over_ground(limits, current.speed)
    assert fitted_values['path.fillet_radius'] >= 1.5 * ground.turn_radius - 1e-9
    assert fitted_values['path.fillet_radius'] > 1.5 * limits.turn_radius * 1.3
    assert check_path(fitted.path, fit_limits(limits, current.speed, 1.5)) == []
    assert fitted.changes[-1] == ('fitted over ground in a 0.333 m/s current '
                                  '(path.feasibility_current 0.283 m/s + margin 0.05 m/s)')
    (plain, plain_changes), _ = path_and_target(load_scenario().node('path'))
    (calm, _), _ = path_and_target({**load_scenario().node('path'), **STILL})
    assert plain_changes == () and plain.length == calm.length
    for s in np.linspace(0.0, plain.length, 41):
        assert np.array_equal(plain.evaluate(s).position, calm.evaluate(s).position)


def test_tight_fillets_become_flyable_segment_by_segment():
    values = still('tight_fillets.yaml').node('path')
    limits = limits_of(values)
    path, changes, fitted = fit_path(values, limits)
    allowed = fit_limits(limits, 0.0, 1.5)
    assert fitted['path.fillet_radius'] == pytest.approx(1.5 * limits.pitch_radius, rel=1e-9)
    assert check_path(path, allowed) == []
    built, _ = path_and_target(values)   # the node's construction: the path and its changes
    assert check_path(built.path, limits) == [] and built.changes[:-1] == tuple(changes)
    assert built.changes[-1] == ('fitted in still water (path.feasibility_current 0 m/s + '
                                 'margin 0 m/s)')
    assert changes[0] == f'path.fillet_radius 3 -> {1.5 * limits.pitch_radius:.3f} m'
    named = [c.split(':')[0] for c in changes[1:]]
    assert named == ['junction at waypoint 2 (0, -20, 45)'] + [
        f'corner at waypoint {k} {p}' for k, p in
        ((3, '(80, -20, 45)'), (4, '(80, 0, 45)'), (5, '(40, 0, 45)'), (6, '(40, 20, 45)'))]
    assert all('3.00 m -> 9.89 m' in c for c in changes[1:])


def test_tight_fillets_fitted_are_followed_as_the_papers_path():
    """Batch, method 1: with 3 m fillets RMS y_e after convergence is 2.6 m; fitted
    (9.89 m) as the paper's 10 m path (0.34 m), and the vehicle ends at the end."""
    _, before = run(load_scenario([os.path.join(SCENARIOS, 'tight_fillets.yaml')]))
    assert before.rms_y_e_conv_m > 2.0
    # fitted in the paper's current (13.2 m fillets, the helix 26.5 m, legs longer): the
    # longer path needs more than the scenario's 350 s
    current = load_scenario([os.path.join(SCENARIOS, 'tight_fillets.yaml'), FITTED],
                            overrides={'runner': {'duration': 500.0}})
    result, after = run(current)
    assert after.rms_y_e_conv_m < 0.3 and after.rms_z_e_conv_m < 0.2
    assert result.complete and np.linalg.norm(result.errors[-1][:3]) < 3.0


def test_a_steep_dive_is_laid_down_and_followed():
    """dive80: the 80 deg leg dives at 26.8 / 1.5 deg once waypoint 3 moves along the
    leg; its depth stays; the vehicle reaches the end (72.6 m from it unfitted)."""
    sc = still('dive80.yaml')
    values = sc.node('path')
    limits = limits_of(values)
    path, changes, fitted = fit_path(values, limits)
    w = np.asarray(fitted['path.waypoints']).reshape(-1, 3)
    slope = math.atan2(w[2, 2] - w[1, 2], math.hypot(*(w[2, :2] - w[1, :2])))
    assert slope == pytest.approx(limits.dive / 1.5, rel=1e-9)
    # in the paper's current: the dive over ground (20.2 deg) / 1.5
    current = mission_current(scenario('dive80.yaml').node('path')).speed
    _, _, in_current = fit_path(values, limits, current)
    c = np.asarray(in_current['path.waypoints']).reshape(-1, 3)
    assert math.atan2(c[2, 2] - c[1, 2], math.hypot(*(c[2, :2] - c[1, :2]))) == \
        pytest.approx(over_ground(limits, current).dive / 1.5, rel=1e-9)
    assert w[2, 2] == 65.0 and w[2, 1] == 0.0 and np.array_equal(w[:2], [[0, 0, 5], [30, 0, 5]])
    assert changes[0].startswith('line from waypoint 2 to waypoint 3 dives at 80.0 deg: '
                                 'waypoint 3 moved ')
    assert check_path(path, limits) == []
    result, m = run(sc)
    assert result.complete and np.linalg.norm(result.errors[-1][:3]) < 1.0
    assert m.rms_y_e_conv_m < 0.5 and m.rms_z_e_conv_m < 0.5


def test_legs_too_short_for_the_fillets_are_lengthened_and_say_so():
    """A vehicle with half the rudder's lift turns on a wider circle than 1.5 x 10 m, and
    the paper's 20 m U-turn legs have no room for such fillets: the legs grow along
    themselves (the later waypoints with them, the corners keep their angles), the fillet
    is the one the margin asks for, the check finds nothing, and each change is said."""
    values = dict(scenario().node('path'), **{'vehicle.N_uudr': -3.075,
                                               'vehicle.Y_uudr': 4.82})
    limits = limits_of(values)
    radius = 1.5 * limits.turn_radius
    assert radius > 10.0
    path, changes, fitted = fit_path(values, limits)
    assert fitted['path.fillet_radius'] == pytest.approx(radius, rel=1e-9)
    assert check_path(path, fit_limits(limits, 0.0, 1.5)) == []
    before = np.asarray(values['path.waypoints']).reshape(-1, 3)
    after = np.asarray(fitted['path.waypoints']).reshape(-1, 3)

    def legs(w):
        return np.diff(w, axis=0)

    # the same directions, every 90 deg corner's legs at least its two setbacks long
    for a, b in zip(legs(before), legs(after)):
        assert np.allclose(a / np.linalg.norm(a), b / np.linalg.norm(b))
    lengths = np.linalg.norm(legs(after), axis=1)
    assert np.all(lengths[2:5] >= 2.0 * radius - 1e-9) and lengths[2] > 20.0
    assert np.array_equal(after[:3], before[:3])        # helix and first line kept
    moved = [c for c in changes if c.startswith('line from waypoint')]
    assert [c.split(' is ')[0] for c in moved] == [
        f'line from waypoint {k} to waypoint {k + 1}' for k in (3, 5)]   # 20 m legs
    assert 'waypoint 4 moved' in moved[0] and '(the 3 waypoints after it with it)' in moved[0]


def test_a_vehicle_the_laws_were_not_tuned_on_flies_the_fitted_paper_path(tmp_path):
    """The fitted path's target, on the project's plant: fins with 0.4x the lift and 3x the yaw
    damping (full rudder: 16.6 m, not 6.04 m; climb 10.9 deg, below the helix's 17.7
    deg), described to every node. The paper's path as given is refused by the check;
    fitted (fitted_path.yaml: helix, fillets and the U-turn legs grown), method 1 in
    batch completes and follows it: 1.8 m from the path on average after 150 s with the
    default margin (8.5 m unfitted), 0.08 m with margin 2, ending within the end band;
    with the projected ILOS 0.28 m at the default margin (8.4 m unfitted)."""
    import dataclasses
    import yaml
    from auv_common.params import node_defaults
    v = vehicle_from_parameters(node_defaults('plant'))
    stiff = v.replace(Y_uudr=0.4 * v.Y_uudr, Z_uuds=0.4 * v.Z_uuds, M_uuds=0.4 * v.M_uuds,
                      N_uudr=0.4 * v.N_uudr, N_ur=3.0 * v.N_ur, N_rr=3.0 * v.N_rr)
    described = tmp_path / 'stiff.yaml'
    described.write_text(yaml.safe_dump({'/**': {'ros__parameters': {
        'vehicle': dataclasses.asdict(stiff)}}}))
    paper = os.path.join(SCENARIOS, 'paper_method1.yaml')
    limits = maneuver_limits(stiff, 1.0)
    assert limits.turn_radius > 15.0 and math.degrees(limits.climb) < 17.7
    with pytest.raises(ConfigError, match='path.feasibility: refuse'):
        load_scenario([paper, str(described)],
                      overrides={'path': {'path.feasibility': 'refuse'}})

    def follow(*layers, **path):
        sc = load_scenario([paper, str(described), *layers],
                           overrides={'runner': {'duration': 1000.0},
                                      **({'path': path} if path else {})})
        result = BatchRun(sc, fast=True).run(True)
        after = result.t >= 150.0
        distance = np.hypot(result.errors[after, 1], result.errors[after, 2])
        rpm = result.commands[after, 0] * 60.0 / (2.0 * math.pi)
        built = path_and_target(sc.node('path'))[0].path
        end = built.evaluate(built.length).position
        return result, float(distance.mean()), float(
            np.linalg.norm(result.eta[-1, :3] - end)), rpm

    plain, plain_mean, _, _ = follow()
    fitted, fitted_mean, _, rpm = follow(FITTED)
    wide, wide_mean, wide_end, wide_rpm = follow(FITTED, **{'path.fit_margin': 2.0})
    assert fitted.complete and wide.complete
    # the improved ILOS adapts only within 2 m of the path (its delta_y): 1.8 m beside it
    assert fitted_mean < 2.5 and plain_mean > 3.0 * fitted_mean
    assert wide_mean < 0.3 and wide_end < 3.0          # target.end_band
    # the projected ILOS (adaptation everywhere) follows it with the default margin
    projected = os.path.join(config_dir(), 'methods', 'projected_ilos.yaml')
    _, projected_plain, _, _ = follow(projected)
    pfit, projected_mean, projected_end, projected_rpm = follow(projected, FITTED)
    assert pfit.complete and projected_mean < 0.5 and projected_end < 3.0
    assert projected_plain > 10.0 * projected_mean
    for r in (rpm, wide_rpm, projected_rpm):           # no propeller limit cycle
        assert r.std() < 60.0 and np.max(np.abs(np.diff(r))) < 100.0


def test_the_fit_takes_the_measured_table_at_u_rd(tmp_path):
    """path.maneuvering_table: a vehicle measured to turn on 12 m at 1 m/s (8 m at
    2 m/s): the fillets grow to 1.5 x 12 m x (1 + V) over ground at u_rd = 1 m/s, to
    1.5 x 8 m x (1 + V / 2) at 2 m/s (the vertical radius, 5 m, is smaller)."""
    table = tmp_path / 'vehicle.yaml'
    table.write_text('/**:\n  ros__parameters: {}\n# maneuvering.speeds: [1.0, 2.0]\n'
                     '# maneuvering.turn_radius: [12.0, 8.0]\n'
                     '# maneuvering.vertical_radius: [5.0, 5.0]\n'
                     '# maneuvering.climb_deg: [25.0, 25.0]\n'
                     '# maneuvering.dive_deg: [25.0, 25.0]\n')
    for u_rd, radius in ((1.0, 12.0), (2.0, 8.0)):
        sc = load_scenario([FITTED], overrides={'/**': {'u_rd': u_rd}, 'path': {
            'path.maneuvering_table': str(table)}})
        values = sc.node('path')
        current = mission_current(values).speed
        fitted, _ = path_and_target(values)
        assert f'path.fillet_radius 10 -> {1.5 * radius * (u_rd + current) / u_rd:.3f} m' \
            in fitted.changes


def test_a_bad_margin_is_refused_by_the_loader():
    with pytest.raises(ConfigError, match=r'path.fit_margin: must be a finite number >= 1'):
        scenario(**{'path.fit_margin': 0.9})


def test_scenario_command_prints_changes_and_findings(capsys):
    assert scenario_main([os.path.join(SCENARIOS, 'tight_fillets.yaml')]) == 0
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 5 and all(e.startswith('warning: path.feasibility: ') for e in err)
    assert 'corner at waypoint 3 (80, -20, 45) (s = 208.9 m) needs a turn radius of 3.00 m' \
        in err[1]
    assert scenario_main([os.path.join(SCENARIOS, 'dive80.yaml'), FITTED]) == 0
    err = capsys.readouterr().err.splitlines()
    assert err and all(e.startswith('note: path.fit_to_vehicle: ') for e in err)
