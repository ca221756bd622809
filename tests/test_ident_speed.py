"""auv_ident at the mission's speed, without ROS: the plan finds the rpm of each of the
mission's speeds on its rpm ladder, flies the circles and the full stern-plane climb and
dive there until steady, and measures turn radius, vertical radius, climb and dive on the
track; on the nominal plant and on a plant of our own unlike it (twice the length, 1.5
times the speed range, weaker fins, a rudder whose bite grows with the speed so that it
turns tighter when faster), each measured figure is held to the true one: the true plant
flown in the same batch driver at the rpm of that speed with the fin at its limit. A
manoeuvre that cannot settle within its bound is named."""

import functools
import math

import pytest

from auv_batch.fast_plant import FastPlant
from auv_common.params import node_defaults, vehicle_from_parameters
from auv_ident import measure
from auv_ident.fit import fit
from auv_ident.identify import measured_report, parameter_yaml
from auv_ident.schedule import (DepthLoop, HeadingLoop, Maneuvers, Segment, Steadiness,
                                plan_from_parameters, trim_rpm)
from auv_ident.simulate import fly, fly_schedule, maneuver_parameters

NOMINAL = vehicle_from_parameters(node_defaults('plant'))

# Exponents of the length in each coefficient's units (Prestero's model, rho fixed):
# forces per velocity^2 L^2, moments per velocity^2 and forces per velocity-rate L^3,
# ..., inertias L^5.
_POWERS = {
    1: ('length', 'diameter', 'x_g', 'y_g', 'z_g', 'x_b', 'y_b', 'z_b', 'x_fin',
        'prop_diameter'),
    2: ('X_uu', 'Y_vv', 'Z_ww', 'Y_uv', 'Z_uw', 'Y_uudr', 'Z_uuds'),
    3: ('weight', 'buoyancy', 'X_udot', 'Y_vdot', 'Z_wdot', 'X_wq', 'X_vr', 'Y_ura',
        'Y_wp', 'Z_uqa', 'Z_vp', 'Y_ur', 'Z_uq', 'M_ww', 'N_vv', 'M_uw', 'N_uv', 'M_uwa',
        'N_uva', 'M_uuds', 'N_uudr'),
    4: ('Y_rdot', 'Z_qdot', 'M_wdot', 'N_vdot', 'X_qq', 'X_rr', 'Y_rr', 'Z_qq', 'Y_pq',
        'Z_rp', 'M_uq', 'N_ur', 'M_uqa', 'N_ura', 'M_vp', 'N_wp'),
    5: ('I_xx', 'I_yy', 'I_zz', 'K_pdot', 'M_qdot', 'N_rdot', 'M_rp', 'N_pq', 'M_qq',
        'N_rr', 'K_pp'),
}


def scaled(vehicle, length, speed, fins):
    """`vehicle` `length` times as long (every coefficient by its length exponent), its
    propeller giving `speed` times the speed at the same rpm, fin lift times `fins`."""
    changes = {name: getattr(vehicle, name) * length ** power
               for power, names in _POWERS.items() for name in names}
    for name in ('Y_uudr', 'Z_uuds', 'M_uuds', 'N_uudr'):
        changes[name] *= fins
    changes['prop_thrust_nominal'] = vehicle.prop_thrust_nominal * length ** 2 * speed ** 2
    changes['prop_torque_nominal'] = vehicle.prop_torque_nominal * length ** 3 * speed ** 2
    return vehicle.replace(**changes)


BIG = scaled(NOMINAL, 2.0, 1.5, 0.6)


class SpeedDependentRudder:
    """The plant core of `vehicle` whose rudder bites less at low speed: the rudder it
    acts on is the command times min(1, u_r / 1.8 m/s) (what the u^2-scaled model does
    not have: the vehicle turns tighter when faster)."""

    def __init__(self, vehicle, config):
        self.plant = FastPlant(vehicle, config)
        self.last = self.plant.output()

    def output(self):
        return self.last

    def step(self, command):
        bite = min(1.0, abs(float(self.last.nu_r[0])) / 1.8)
        self.last = self.plant.step(command._replace(rudder=command.rudder * bite))
        return self.last


# The plan of each vehicle: the nominal one as shipped (u_rd = loiter speed = 1 m/s);
# the big one at the mission speeds 1.0 and 1.8 m/s, in a deeper band, its straight
# runs' loops with more rate damping (with REMUS's k_r = k_q = 1 its heading and depth
# hold oscillate and the returns to depth at 1.8 m/s do not settle: the plan says so).
PLANS = {'nominal': (NOMINAL, FastPlant, {}),
         'big': (BIG, SpeedDependentRudder,
                 {'u_rd': 1.8, 'mission.loiter.speed': 1.0, 'depth': 30.0,
                  'depth_max': 120.0, 'depth_steps.depths': [36.0, 30.0],
                  'heading_hold.k_r': 4.0, 'depth_hold.k_q': 4.0})}


@functools.lru_cache(maxsize=None)
def flown(name):
    """(Samples, Maneuvers, measured table) of vehicle `name`'s plan (once a session)."""
    vehicle, plant, overrides = PLANS[name]
    samples, m = fly(vehicle, vehicle, maneuver_parameters(overrides), make_plant=plant)
    return samples, m, measure.table([(samples, m.flown)], m.steady.time)


def _plan(vehicle, overrides, segments):
    """A Maneuvers of `segments` with the loops and settings of the plan `overrides`."""
    _, loops, settings = plan_from_parameters(maneuver_parameters(overrides), vehicle)
    return Maneuvers(segments, loops, **settings)


@functools.lru_cache(maxsize=None)
def true_rpm(name, speed):
    """The rpm at which the true plant runs straight and level at `speed` (steady, depth
    and heading held): three proportional corrections from the nominal guess."""
    vehicle, plant, overrides = PLANS[name]
    depth = maneuver_parameters(overrides)['depth']
    rpm, dive_rpm = vehicle.prop_nominal_rpm * speed / 1.5, 1000.0
    for _ in range(3):
        m = _plan(vehicle, overrides, [Segment('dive', 'dive', dive_rpm, 600.0, depth=depth),
                                       Segment('run', 'ladder', rpm, 600.0, depth=depth)])
        fly_schedule(vehicle, m, make_plant=plant)
        rpm *= speed / m.flown[-1].trim
    return rpm


def true_figures(name, speed):
    """The truth at `speed`: the true plant at true_rpm, a full-rudder circle to each
    side and the full stern-plane dive and climb, measured as the plan's are."""
    vehicle, plant, overrides = PLANS[name]
    rpm, depth = true_rpm(name, speed), maneuver_parameters(overrides)['depth']
    fin, dive_rpm = vehicle.fin_angle_max, maneuver_parameters(overrides)['dive.rpm']
    segments = [Segment('dive', 'dive', dive_rpm, 600.0, depth=depth),
                Segment('to speed', 'dive', rpm, 600.0, depth=depth)]
    for side in (1.0, -1.0):
        segments.append(Segment('circle', 'circle', rpm, 900.0, rudder=side * fin,
                                depth=depth, settle=10.0, speed=speed, turn=2 * math.pi,
                                measure='turn'))
    segments.append(Segment('back', 'dive', rpm, 300.0, depth=depth, speed=speed))
    sign = -math.copysign(1.0, vehicle.M_uuds)
    for what, nose_up in (('dive', -1.0), ('climb', 1.0)):
        segments += [Segment(what, 'steady_stern', rpm, 120.0, stern=-nose_up * sign * fin,
                             depth=depth, settle=10.0, speed=speed, measure=what),
                     Segment('back', 'dive', rpm, 300.0, depth=depth, speed=speed)]
    m = _plan(vehicle, overrides, segments)
    samples, _ = fly_schedule(vehicle, m, make_plant=plant)
    assert m.unsettled == [], m.unsettled
    return measure.table([(samples, m.flown)], m.steady.time)


@pytest.mark.parametrize('name', sorted(PLANS))
def test_the_figures_measured_at_the_mission_speeds_are_the_true_ones(name):
    samples, m, got = flown(name)
    vehicle, _, overrides = PLANS[name]
    values = maneuver_parameters(overrides)
    speeds = sorted({values['u_rd'], values['mission.loiter.speed']})
    assert got['speeds'] == speeds
    assert m.unsettled == [] and got['unsettled'] == []
    for k, speed in enumerate(speeds):
        # the circles flew at the rpm of their speed, found on the ladder: within 3 % of
        # the rpm at which the true plant runs straight at it
        for f in (f for f in m.flown if f.measure == 'turn' and f.speed == speed):
            assert f.rpm == pytest.approx(true_rpm(name, speed), rel=0.03), f.name
        want = true_figures(name, speed)
        assert got['turn_radius'][k] == pytest.approx(want['turn_radius'][0], rel=0.10)
        assert got['vertical_radius'][k] == pytest.approx(want['vertical_radius'][0],
                                                          rel=0.15)
        for key in ('climb_deg', 'dive_deg'):
            assert got[key][k] == pytest.approx(want[key][0], abs=2.0), key


def test_the_big_vehicle_turns_tighter_when_faster_and_the_table_says_so():
    """What the fit cannot tell (every term of its model scales with u^2): the measured
    radius at 1.8 m/s is smaller than at 1.0 m/s, and measured_limits gives each."""
    _, _, got = flown('big')
    slow, fast = got['turn_radius']
    assert fast < 0.9 * slow       # 15 % tighter at 1.8 m/s
    assert measure.measured_limits(got, 1.8).turn_radius == pytest.approx(fast)
    assert measure.measured_limits(got, 1.0).turn_radius == pytest.approx(slow)
    # the rpm of each speed is in the table (about in proportion to the speed)
    assert got['rpm'][1] / got['rpm'][0] == pytest.approx(1.8, rel=0.05)


def test_the_vehicle_file_with_the_table_loads_as_a_scenario_and_gives_the_table(tmp_path):
    from auv_bringup.scenario import load_scenario
    samples, _, got = flown('nominal')
    result = fit([samples], NOMINAL)
    path = tmp_path / 'vehicle.yaml'
    path.write_text(parameter_yaml(result, ['batch'], got))
    scenario = load_scenario(str(path))
    assert vehicle_from_parameters(scenario.node('autopilot')) == result.vehicle
    assert measure.read_table(path.read_text()) == got
    report = '\n'.join(measured_report(result, got))
    assert 'did not settle' not in report and f"{got['rpm'][0]:.0f}" in report


def test_the_rpm_of_a_speed_comes_from_the_ladder():
    trim = [(500.0, 0.5), (1000.0, 1.1), (1500.0, 1.5)]
    assert trim_rpm(trim, 1.1, 1525.0) == pytest.approx(1000.0)
    assert trim_rpm(trim, 1.3, 1525.0) == pytest.approx(1250.0)
    assert trim_rpm(trim, 0.25, 1525.0) == pytest.approx(250.0)      # proportional below
    assert trim_rpm(trim, 2.0, 1525.0) == 1525.0                     # at most rpm_max
    with pytest.raises(ValueError, match='no steady speed'):
        trim_rpm([(500.0, math.nan)], 1.0, 1525.0)


def test_measured_limits_interpolate_the_table_and_refuse_outside_it():
    table = {'speeds': [1.0, 2.0], 'turn_radius': [20.0, 16.0],
             'vertical_radius': [10.0, 12.0], 'climb_deg': [20.0, 30.0],
             'dive_deg': [22.0, 32.0], 'unsettled': []}
    got = measure.measured_limits(table, 1.25)
    assert got.turn_radius == pytest.approx(19.0) and got.vertical_radius == pytest.approx(10.5)
    assert got.climb == pytest.approx(math.radians(22.5))
    assert got.dive == pytest.approx(math.radians(24.5))
    with pytest.raises(ValueError, match='outside the measured speeds'):
        measure.measured_limits(table, 2.5)
    with pytest.raises(ValueError, match='no speed'):
        measure.measured_limits({'speeds': []}, 1.0)
    # written into the vehicle file as comment lines and read back
    assert measure.read_table('\n'.join(measure.table_lines(table))) == table


def test_a_manoeuvre_that_cannot_settle_is_named_and_left_out():
    """Circles bounded at 8 s (the full-rudder circle needs about 40 s to turn 360 deg):
    they end unsettled, the log and the report name them, the turn radius is left out."""
    samples, m = fly(NOMINAL, NOMINAL, maneuver_parameters({'circles.hold': 8.0}),
                     make_plant=FastPlant)
    names = [f.name for f in m.unsettled]
    assert names == [f.name for f in m.flown if f.kind == 'circle']
    assert all(f.note == 'not steady after 8 s (its bound)' for f in m.unsettled)
    got = measure.table([(samples, m.flown)], m.steady.time)
    assert math.isnan(got['turn_radius'][0]) and not math.isnan(got['climb_deg'][0])
    lines = measured_report(fit([samples], NOMINAL), got)
    told = [line for line in lines if line.startswith('did not settle')]
    assert len(told) == len(names) and 'circle +13.6 deg at 1 m/s' in told[-2]
    assert '# maneuvering.unsettled: [' in parameter_yaml(fit([samples], NOMINAL), ['batch'],
                                                           got)


def test_a_zigzag_leg_longer_than_its_limit_is_named():
    """The later legs are bounded by leg_factor times the first: a factor of 0.5 stops
    the first zig-zag at its second leg."""
    loops = (DepthLoop(0.15, 0.35, 1.0, 1.0, 1.0), HeadingLoop(1.0, 1.0, 1.0))
    steady = Steadiness(5.0, 0.5, 0.01, 0.01, 0.002, 0.5, 3.0, 0.03)
    seg = Segment('zigzag 10/10', 'zigzag', 1000.0, 60.0, rudder=0.17, depth=10.0,
                  angle=math.radians(10.0), switches=4)
    m = Maneuvers([seg], loops, -1.0, 40.0, 1000.0, 0.24, 1525.0, steady)
    eta, nu_r, t = [0.0, 0.0, 10.0, 0.0, 0.0, 0.0], [1.0, 0, 0, 0, 0, 0], 0.0
    while not m.done and t < 100.0:      # the heading turns 1 deg/s whichever the rudder
        eta[5] = math.radians(t)
        m.command(t, eta, nu_r)
        t += 0.1
    assert m.done and len(m.unsettled) == 1
    assert m.unsettled[0].note.startswith('leg 2 not reversed within')


def test_the_big_vehicle_with_remus_loop_gains_is_told_what_did_not_settle():
    """The big vehicle's plan with REMUS's straight-run loop gains (k_r = k_q = 1): its
    heading and depth hold oscillate; the plan ends every manoeuvre at its bound and
    names those that did not settle, the returns to depth at 1.8 m/s among them."""
    overrides = {k: v for k, v in PLANS['big'][2].items()
                 if not k.startswith(('heading_hold.', 'depth_hold.'))}
    samples, m = fly(BIG, BIG, maneuver_parameters(overrides), make_plant=SpeedDependentRudder)
    assert m.done and samples.t[-1] < m.duration
    notes = {f.name: f.note for f in m.unsettled}
    assert notes['dive'] == 'not steady after 300 s (its bound)'
    assert notes['back to depth at 1.8 m/s'] == 'not steady after 300 s (its bound)'
    assert 'zigzag 10/10' in notes and notes['zigzag 10/10'].startswith('leg ')
    assert measure.table([(samples, m.flown)], m.steady.time)['unsettled'] == \
        [f'{f.name}: {f.note}' for f in m.unsettled]
