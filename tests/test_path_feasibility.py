"""The path against the vehicle (auv_path.feasibility): the steady-state limits from the
coupled model checked against the plant and against batch runs, the check naming the
segment and the numbers (an 80 deg dive, 3 m fillets), the paper's path passing, warn
and refuse, and what completion says about the vehicle (target.end_band)."""

import math
import os

import numpy as np
import pytest

from auv_batch.batch import BatchRun, main as batch_main
from auv_bringup.scenario import current_mismatch, load_scenario, main as scenario_main
from auv_common.params import ConfigError, config_dir, node_defaults, vehicle_from_parameters
from auv_dynamics.plant import ActuatorCommand, Plant, PlantConfig
from auv_path.feasibility import check_path, maneuver_limits
from auv_path.parameters import vehicle_limits
from auv_path.waypoint_path import build_path
from auv_path.path_node import check_parameters
from auv_path.virtual_target import end_distance, end_report

SCENARIOS = os.path.join(config_dir(), 'scenarios')
TABLE1 = [0, -20, 5, 0, -20, 45, 80, -20, 45, 80, 0, 45, 40, 0, 45, 40, 20, 45, 80, 20, 45]
TYPES1 = ['helix'] + ['line'] * 5
STILL = {'path.feasibility_current': 0.0, 'path.feasibility_current_margin': 0.0}


def feasibility_warnings(values):
    """The path node's start-up check of `values` (its check_parameters): its
    feasibility warnings."""
    return check_parameters(values).warnings


@pytest.fixture(scope='module')
def vehicle():
    return vehicle_from_parameters(node_defaults('path'), 'path')


@pytest.fixture(scope='module')
def limits(vehicle):
    return maneuver_limits(vehicle, 1.0)


def test_limits_at_the_papers_speed(limits, vehicle):
    assert limits.turn_radius == pytest.approx(6.04, abs=0.01)
    assert limits.pitch_radius == pytest.approx(6.59, abs=0.01)
    assert math.degrees(limits.climb) == pytest.approx(26.8, abs=0.1)
    assert limits.dive == pytest.approx(limits.climb, abs=1e-6)     # W = B: symmetric
    assert limits.fin_angle_max == vehicle.fin_angle_max
    # Fin moments grow as u^2 against a restoring moment that does not: slower, the
    # climb is shallower; faster, the fins hold any pitch (the model's 85 deg limit).
    assert maneuver_limits(vehicle, 0.5).climb < math.radians(5.0)
    assert maneuver_limits(vehicle, 1.5).climb == pytest.approx(math.radians(85.0))
    with pytest.raises(ConfigError, match='u_rd'):
        maneuver_limits(vehicle, 0.0)


def test_turn_radius_is_the_plants_with_the_rudder_at_its_limit(vehicle, limits):
    """The plant (coupled model, roll free, real propeller) with the rudder held at its
    limit settles on the trim's circle: same radius to 0.1 %."""
    n = 1.2 * math.sqrt(-vehicle.X_uu / (vehicle.K_T * vehicle.rho * vehicle.prop_diameter ** 4))
    plant = Plant(vehicle, PlantConfig.still_water(initial_nu=(1.0, 0, 0, 0, 0, 0),
                                                   initial_rpm=60.0 * n))
    rows = []
    while plant.t < 160.0:
        out = plant.step(ActuatorCommand(2 * math.pi * n, 0.0, vehicle.fin_angle_max))
        if out.t > 120.0:
            rows.append(out.nu_r)
    u, v, r = np.mean(rows, axis=0)[[0, 1, 5]]
    assert u == pytest.approx(1.0, abs=0.02)
    assert math.hypot(u, v) / abs(r) == pytest.approx(limits.turn_radius, rel=1e-3)


def climb_run(degrees, method=()):
    gamma, length = math.radians(degrees), 250.0
    scenario = load_scenario(list(method), overrides={
        'path': {'path.waypoints': [0.0, 0.0, 200.0, length * math.cos(gamma), 0.0,
                                    200.0 - length * math.sin(gamma)],
                 'path.segment_types': ['line']},
        'plant': {'initial.eta': [0.0, 0.0, 200.0, 0.0, 0.0, 0.0],
                  'current.velocity': [0.0, 0.0, 0.0]},
        'runner': {'duration': 400.0}})
    run = BatchRun(scenario, fast=True)
    return run, run.run()


@pytest.mark.parametrize('method', [(), (os.path.join(config_dir(), 'methods',
                                                       'method2.yaml'),)])
def test_climb_limit_against_batch_runs(limits, method):
    """Straight climbs in closed loop (both methods): at 22 deg (< 26.8) the vehicle holds
    the line; at 30 deg the stern plane stays at its limit and the vehicle falls below."""
    for degrees, feasible in ((22.0, True), (30.0, False)):
        run, result = climb_run(degrees, method)
        last = result.t > result.t[-1] - 60.0
        z_e = np.abs(result.errors[last, 2])
        at_limit = np.mean(np.abs(result.actuators[last, 1]) > math.radians(13.5))
        findings = check_path(run.path, limits)
        if feasible:
            assert findings == []
            assert z_e.mean() < 0.5 and at_limit < 0.5
        else:
            assert [f.what for f in findings] == ['climb']
            assert z_e.mean() > 3.0 and at_limit > 0.95


def values_for(scenario_file=None, **path):
    overrides = {'path': path} if path else None
    return load_scenario([scenario_file] if scenario_file else None,
                         overrides=overrides).node('path')


def test_papers_path_passes(limits):
    assert check_path(build_path(TABLE1, TYPES1, 10.0), limits) == []
    assert feasibility_warnings(values_for(**{'path.feasibility': 'refuse'})) == []
    assert feasibility_warnings(values_for(**{'path.transition': 'clothoid',
                                          'path.feasibility': 'refuse'})) == []


def test_80_deg_dive_is_named_with_its_numbers():
    values = values_for(os.path.join(SCENARIOS, 'dive80.yaml'))
    warnings = feasibility_warnings(values)       # warn (the default): the messages
    assert len(warnings) == 2
    line = next(w for w in warnings if w.startswith('line'))
    assert line.startswith('line from waypoint 2 (30, 0, 5) to waypoint 3 (40.5796, 0, 65)')
    # over ground in the mission's current from behind (path.feasibility_current, the
    # paper's 0.283 m/s, + the 0.05 m/s margin): atan2(sin 26.8, cos 26.8 + 0.333) deg
    assert 'dives at 80.0 deg' in line and 'at most 20.2 deg' in line
    assert ('u_rd = 1 m/s in a 0.333 m/s current (path.feasibility_current 0.283 m/s + '
            'margin 0.05 m/s)') in line and "the model's steady states (vehicle.*)" in line
    still = feasibility_warnings({**values, **STILL})
    assert 'at most 26.8 deg' in next(w for w in still if w.startswith('line'))
    with pytest.raises(ConfigError) as info:
        feasibility_warnings({**values, 'path.feasibility': 'refuse'})
    assert 'path.feasibility: refuse' in str(info.value) and 'waypoint 3' in str(info.value)
    # the scenario loader runs the same check
    with pytest.raises(ConfigError) as info:
        load_scenario([os.path.join(SCENARIOS, 'dive80.yaml')],
                      overrides={'path': {'path.feasibility': 'refuse'}})
    assert 'dive80.yaml' in str(info.value) and 'dives at 80.0 deg' in str(info.value)


def test_3m_fillets_are_named_with_their_numbers():
    values = values_for(os.path.join(SCENARIOS, 'tight_fillets.yaml'))
    warnings = feasibility_warnings(values)
    assert len(warnings) == 5     # the junction arc at waypoint 2 and the four corners
    corner = next(w for w in warnings if w.startswith('corner at waypoint 3 (80, -20, 45)'))
    # over ground in 0.333 m/s (0.283 + 0.05): 6.041 and 6.59 m x 1.333
    assert 'turn radius of 3.00 m' in corner and 'smallest the vehicle holds is 8.06 m' in corner
    junction = next(w for w in warnings if w.startswith('junction at waypoint 2'))
    assert 'vertical radius of 3.00 m' in junction and '8.79 m' in junction
    with pytest.raises(ConfigError):
        feasibility_warnings({**values, 'path.feasibility': 'refuse'})
    # 9 m fillets fit the vehicle in that current, 7 m only in still water
    assert feasibility_warnings({**values, 'path.fillet_radius': 9.0,
                                 'path.feasibility': 'refuse'}) == []
    assert len(feasibility_warnings({**values, 'path.fillet_radius': 7.0})) == 5
    assert feasibility_warnings({**values, 'path.fillet_radius': 7.0, **STILL,
                                 'path.feasibility': 'refuse'}) == []


def test_a_vehicle_that_holds_no_vertical_radius(limits):
    """pitch_radius = inf (no steady pitch rate, as the description of a strongly
    restored vehicle gives): every segment that bends vertically is named, the level
    and straight ones are not, and no 0 * inf RuntimeWarning is raised."""
    import warnings
    stiff = limits._replace(pitch_radius=math.inf)
    with warnings.catch_warnings():
        warnings.simplefilter('error')
        findings = check_path(build_path(TABLE1, TYPES1, 10.0), stiff)
    vertical = [f for f in findings if f.what == 'vertical radius']
    assert vertical and all(math.isfinite(f.needed) and f.possible == math.inf
                            for f in vertical)
    assert {f.label.split(' (')[0] for f in vertical} >= {'junction at waypoint 2'}
    # the level corners between level lines bend horizontally only
    assert not any(f.label.startswith('corner at waypoint 5') for f in vertical)
    # a level straight path passes
    assert check_path(build_path([0, 0, 5, 50, 0, 5], ['line'], 10.0), stiff) == []


def test_a_current_tightens_the_limits():
    """7 m fillets are within the still-water limits (6.04 m), but in the paper's 0.28 m/s
    current, from behind, the vehicle turns on 6.04 x 1.28 = 7.74 m over ground; in batch
    runs of the paper's scenario 7 m fillets give 7.7 m of cross-track error (10 m: 1.1 m)."""
    values = values_for(**{'path.fillet_radius': 7.0, **STILL})
    assert feasibility_warnings(values) == []
    warnings = feasibility_warnings({**values, 'path.feasibility_current': 0.28})
    corner = next(w for w in warnings if w.startswith('corner at waypoint 3'))
    assert 'turn radius of 7.00 m' in corner and '7.74 m' in corner
    assert 'in a 0.28 m/s current (path.feasibility_current 0.28 m/s + margin 0 m/s)' in corner
    assert feasibility_warnings({**values_for(), 'path.feasibility_current': 0.28}) == []
    # the defaults: the paper's 0.283 m/s + the 0.05 m/s margin
    corner = next(w for w in feasibility_warnings(values_for(**{'path.fillet_radius': 7.0}))
                  if w.startswith('corner at waypoint 3'))
    assert '8.06 m' in corner and 'path.feasibility_current 0.283 m/s + margin 0.05 m/s' in corner
    # climbs: the slope over ground of the steepest climb through the water, current
    # from behind: atan2(sin 26.8 deg, cos 26.8 deg + 0.28)
    gamma = math.radians(22.0)
    steep = build_path([0, 0, 200, 250 * math.cos(gamma), 0, 200 - 250 * math.sin(gamma)],
                       ['line'], 10.0)
    limits = maneuver_limits(vehicle_from_parameters(values, 'path'), 1.0)
    assert check_path(steep, limits) == []
    (finding,) = check_path(steep, limits, 0.28)
    assert finding.what == 'climb' and math.degrees(finding.possible) == pytest.approx(
        math.degrees(math.atan2(math.sin(limits.climb), math.cos(limits.climb) + 0.28)))


def test_the_loader_checks_the_plants_current_against_the_missions():
    """The plant's current (constant: |current.velocity|; Gauss-Markov: its speed bound)
    above path.feasibility_current: refused with the fit on (the fitted path would be too
    tight for it), a warning of the scenario command with the path only checked; and a
    current not below u_rd with its margin is named."""
    assert current_mismatch(load_scenario()) == ''        # 0.2828 <= 0.283
    fitted = os.path.join(config_dir(), 'methods', 'fitted_path.yaml')
    strong = os.path.join(SCENARIOS, 'strong_current_3d.yaml')
    with pytest.raises(ConfigError) as info:
        load_scenario([strong, fitted])
    assert ("path.fit_to_vehicle: path.feasibility_current: the plant's current is 0.427 "
            'm/s, more than the 0.283 m/s the path is checked and fitted against: set '
            'path.feasibility_current to at least 0.427') in str(info.value)
    assert load_scenario([strong, fitted], overrides={'path': {
        'path.feasibility_current': 0.43}}).node('path')['path.fit_to_vehicle'] is True
    assert 'the plant\'s current is 0.427 m/s' in current_mismatch(load_scenario([strong]))
    with pytest.raises(ConfigError, match="the plant's current is 0.5 m/s"):
        load_scenario([fitted], overrides={'plant': {'current.model': 'gauss_markov'}})
    with pytest.raises(ConfigError) as info:
        load_scenario(overrides={'path': {'path.feasibility_current': 0.96}})
    assert ('path.feasibility_current 0.96 m/s + margin 0.05 m/s = 1.01 m/s is not below '
            'u_rd = 1 m/s') in str(info.value)


def test_the_scenario_command_warns_of_a_stronger_plant_current(capsys):
    assert scenario_main([os.path.join(SCENARIOS, 'strong_current_3d.yaml')]) == 0
    assert ("warning: path.feasibility_current: the plant's current is 0.427 m/s"
            in capsys.readouterr().err)


def table_file(tmp_path, speeds, radii):
    """An identified vehicle file with a measured table (auv_ident's comment lines)."""
    path = tmp_path / 'vehicle.yaml'
    path.write_text('/**:\n  ros__parameters: {}\n'
                    f'# maneuvering.speeds: {speeds}\n# maneuvering.turn_radius: {radii}\n'
                    f'# maneuvering.vertical_radius: {[8.0] * len(speeds)}\n'
                    f'# maneuvering.climb_deg: {[20.0] * len(speeds)}\n'
                    f'# maneuvering.dive_deg: {[22.0] * len(speeds)}\n')
    return str(path)


def test_a_measured_table_gives_the_limits_at_the_speed_asked(tmp_path):
    """A vehicle measured to turn tighter when faster (9 m at 1 m/s, 5 m at 2 m/s): at
    u_rd = 1.5 m/s the limit is 7 m (interpolated), at 2 m/s the tighter 5 m, whatever the
    model says (its radius does not change with the speed); the messages say so."""
    name = table_file(tmp_path, [1.0, 2.0], [9.0, 5.0])
    values = values_for(**{'path.maneuvering_table': name, 'path.fillet_radius': 6.0,
                           **STILL})
    model = vehicle_limits({**values, 'path.maneuvering_table': ''})
    for u_rd, radius in ((1.0, 9.0), (1.5, 7.0), (2.0, 5.0)):
        got = vehicle_limits({**values, 'u_rd': u_rd})
        assert got.turn_radius == pytest.approx(radius) and got.pitch_radius == 8.0
        assert math.degrees(got.climb) == pytest.approx(20.0)
        assert math.degrees(got.dive) == pytest.approx(22.0)
        assert f'measured at {u_rd:g} m/s, the table of {name} (speeds 1, 2 m/s)' in (
            got.describe())
    assert model.turn_radius == pytest.approx(6.04, abs=0.01)
    # 6 m fillets: too tight for the measured 9 m at 1 m/s, flyable at 2 m/s (5 m)
    slow = [w for w in feasibility_warnings(values) if 'turn radius' in w]
    assert slow and all('9.00 m' in w and 'measured at 1 m/s' in w for w in slow)
    assert [w for w in feasibility_warnings({**values, 'u_rd': 2.0})
            if 'turn radius' in w] == []


def test_a_bad_measured_table_is_named(tmp_path):
    name = table_file(tmp_path, [1.0, 2.0], [9.0, float('nan')])
    cases = (({'path.maneuvering_table': str(tmp_path / 'none.yaml')}, 'cannot read'),
             ({'path.maneuvering_table': name, 'u_rd': 0.8},
              'speed 0.8 m/s is outside the measured speeds [1, 2] m/s'),
             ({'path.maneuvering_table': name, 'u_rd': 1.5},
              'maneuvering.turn_radius at u_rd = 1.5 m/s is nan'))
    for overrides, words in cases:
        with pytest.raises(ConfigError) as info:
            load_scenario(overrides={'path': {k: v for k, v in overrides.items()
                                              if k != 'u_rd'},
                                     '/**': {'u_rd': overrides.get('u_rd', 1.0)}})
        assert 'path.maneuvering_table' in str(info.value) and words in str(info.value)
    empty = tmp_path / 'plain.yaml'
    empty.write_text('/**:\n  ros__parameters: {}\n')
    with pytest.raises(ConfigError) as info:
        load_scenario(overrides={'path': {'path.maneuvering_table': str(empty)}})
    assert "has no '# maneuvering.*' table" in str(info.value)


def test_bad_feasibility_options_are_named():
    for overrides, words in (({'path.feasibility': 'ignore'}, ['path.feasibility', 'ignore']),
                             ({'path.feasibility_current': 1.0},
                              ['path.feasibility_current', 'u_rd']),
                             ({'path.feasibility_current': -0.1},
                              ['path.feasibility_current']),
                             ({'target.end_band': 0.0}, ['target.end_band', '> 0'])):
        with pytest.raises(ConfigError) as info:
            load_scenario(overrides={'path': overrides})
        for word in words:
            assert word in str(info.value)
    with pytest.raises(ConfigError) as info:
        load_scenario(overrides={'/**': {'u_rd': -1.0}})
    assert 'u_rd' in str(info.value)


def test_u_rd_is_one_fact_for_guidance_and_path():
    scenario = load_scenario(overrides={'/**': {'u_rd': 1.2}})
    assert scenario.node('guidance')['u_rd'] == scenario.node('path')['u_rd'] == 1.2
    assert 'u_rd' not in load_scenario().sections['guidance']


def test_end_report():
    assert end_distance((0.3, -0.4, 0.0, 0.1, 0.2)) == pytest.approx(0.5)
    assert end_report(0.5, 3.0)[:2] == (pytest.approx(0.5), True)
    distance, within, text = end_report(end_distance((3.0, 4.0, 12.0)), 3.0)
    assert (distance, within) == (pytest.approx(13.0), False)
    assert text == 'end not reached: 13.0 m from the end, outside the 3 m band (target.end_band)'


def test_completion_says_where_the_vehicle_is(capsys):
    """The 80 deg dive: the target reaches the end with the vehicle ~70 m from it, holds
    there target.end_timeout (30 s) and the path is complete anyway; the batch CLI says
    the end was not reached, and how far the vehicle was (~100 m)."""
    assert batch_main(['--fast', os.path.join(SCENARIOS, 'dive80.yaml')]) == 0
    out = capsys.readouterr()
    assert 'dive80: complete' in out.out
    line = next(s for s in out.out.splitlines() if 'end not reached: ' in s)
    distance = float(line.split('end not reached: ')[1].split(' m')[0])
    assert distance > 60.0 and 'outside the 3 m band' in line
    assert 'warning: path.feasibility: line from waypoint 2' in out.err


def _reversal_radius(vehicle, rpm, hold=300.0):
    """What the plant flies: the stern plane held at its limit for `hold` s (the rudder
    holding the heading), then reversed; sqrt(u^2 + w^2) / |q| at the level instant."""
    from dataclasses import replace

    from auv_batch.fast_plant import FastPlant
    from auv_common.propeller import rpm_to_rad_s
    d = vehicle.fin_angle_max
    config = replace(PlantConfig.still_water(), initial_eta=(0, 0, 500.0, 0, 0, 0),
                     initial_nu=(1.0, 0, 0, 0, 0, 0), initial_rpm=rpm)
    plant = FastPlant(vehicle, config)
    out, previous = plant.output(), None
    while True:
        stern = d if out.t < hold else -d
        rudder = max(-d, min(d, -math.copysign(1.0, vehicle.N_uudr) * (out.eta[5] + out.nu_r[5])))
        out = plant.step(ActuatorCommand(rpm_to_rad_s(rpm), stern, rudder))
        if out.t > hold and previous is not None and (out.eta[4] > 0.0) != (previous > 0.0):
            return math.hypot(out.nu_r[0], out.nu_r[2]) / abs(out.nu_r[4])
        previous = out.eta[4]
        assert out.t < hold + 120.0


@pytest.mark.parametrize('change, level_below', [({'fin': 0.5}, 0.85),
                                                 ({'z_g': 3.0}, 0.80)])
def test_a_vehicle_holding_little_pitch_gets_the_vertical_radius_of_its_reversal(
        vehicle, change, level_below):
    """Weak fins or a strong restoring moment (13.5 deg, 6.1 deg of climb): the level
    steady pitch rate is not reached between the dive and the climb. The radius the plant
    flies from its dive into its climb is the predicted one within 10 % (6 % and 0.3 %
    here; the plant heels and its heading loop moves the rudder); the level steady
    radius alone would be 15-20 % tighter."""
    scaled = vehicle.replace(
        **({'Z_uuds': vehicle.Z_uuds * change['fin'], 'M_uuds': vehicle.M_uuds * change['fin']}
           if 'fin' in change else {'z_g': vehicle.z_g * change['z_g']}))
    limits = maneuver_limits(scaled, 1.0)
    rpm = vehicle.prop_nominal_rpm / 1.544      # about 1 m/s
    flown = _reversal_radius(scaled, rpm)
    assert limits.pitch_radius == pytest.approx(flown, rel=0.10)     # the target
    from auv_path.feasibility import _steady_states
    level = _steady_states(scaled, 1.0)['pitch_level'][0]
    assert level < level_below * flown
