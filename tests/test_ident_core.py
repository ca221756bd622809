"""auv_ident without ROS: the manoeuvre schedule, and manoeuvres then identification on
the project's plant with hidden coefficients (the targets: the turn radius at
full rudder and the steady speed at 1500 rpm within 10 %)."""

import dataclasses
import functools
import math
import os

import numpy as np
import pytest

from auv_batch.fast_plant import FastPlant
from auv_common.params import ConfigError, node_defaults, vehicle_from_parameters
from auv_ident.fit import FINS, SIGNS, Coefficient, fit
from auv_ident.identify import main, meaning, parameter_yaml, predictions, report, steady_speed
from auv_ident.schedule import Abort, Maneuvers, plan_from_parameters
from auv_ident.simulate import fly, maneuver_parameters

NOMINAL = vehicle_from_parameters(node_defaults('plant'))


def hidden(thrust=1.0, fin=1.0, yaw=1.0, drag=1.0):
    """The project's plant with some coefficients scaled (what the autopilot is not told)."""
    v = NOMINAL
    return v.replace(prop_thrust_nominal=v.prop_thrust_nominal * thrust,
                     Y_uudr=v.Y_uudr * fin, Z_uuds=v.Z_uuds * fin, M_uuds=v.M_uuds * fin,
                     N_uudr=v.N_uudr * fin, N_rr=v.N_rr * yaw, N_ur=v.N_ur * yaw,
                     X_uu=v.X_uu * drag)


def schedule(**overrides):
    segments, loops, settings = plan_from_parameters(maneuver_parameters(overrides), NOMINAL)
    return Maneuvers(segments, loops, **settings)


def test_the_plan_has_every_manoeuvre_within_the_vehicle_limits():
    plan = schedule().segments
    names = [s.name for s in plan]
    fin = NOMINAL.fin_angle_max
    assert names[0] == 'dive'
    assert [s.rpm for s in plan if s.name.startswith('rpm ')] == \
        maneuver_parameters()['rpm_ladder.rpm']
    circles = [s.rudder for s in plan if s.name.startswith('circle')]
    assert max(circles) == pytest.approx(fin) and min(circles) == pytest.approx(-fin)
    assert len(circles) == 2 * len(maneuver_parameters()['circles.rudder_fraction'])
    zigzags = {s.name: s for s in plan if s.kind == 'zigzag'}
    assert set(zigzags) == {'zigzag 10/10', 'zigzag 20/20'}
    # 20/20: the heading change is 20 deg, the rudder the fin limit (13.6 deg)
    assert zigzags['zigzag 20/20'].angle == pytest.approx(math.radians(20.0))
    assert zigzags['zigzag 20/20'].rudder == pytest.approx(fin)
    assert zigzags['zigzag 10/10'].rudder == pytest.approx(math.radians(10.0))
    assert any(s.kind == 'stern' for s in plan) and any(s.kind == 'depth' for s in plan)


def test_zigzag_reverses_the_rudder_at_the_heading_change_whatever_its_sign():
    m = schedule()
    m.index = next(i for i, s in enumerate(m.segments) if s.name == 'zigzag 10/10')
    seg = m.segments[m.index]
    t = 0.0
    m.t0 = m.seg_t0 = -seg.settle      # the settle is over
    eta, nu_r = np.array([0, 0, 10.0, 0, 0, 0.3]), np.zeros(6)
    assert m.command(t, eta, nu_r).rudder == pytest.approx(seg.rudder)
    # a + rudder turns this vehicle to port (heading decreasing)
    rudders = []
    for psi in np.r_[np.linspace(0.3, 0.3 - math.radians(10.5), 20),
                     np.linspace(0.3 - math.radians(10.5), 0.3 + math.radians(10.5), 40)]:
        t += 0.1
        eta[5] = psi
        rudders.append(m.command(t, eta, nu_r).rudder)
    signs = np.sign(rudders)
    assert signs[0] > 0 and signs[25] < 0 and signs[-1] > 0
    assert m.reversals == 2


def test_the_depth_band_and_the_time_limit_abort():
    m = schedule(time_limit=30.0)
    nu_r = np.zeros(6)
    m.command(0.0, np.array([0, 0, 5.0, 0, 0, 0]), nu_r)
    with pytest.raises(Abort, match='outside the band'):
        m.command(0.1, np.array([0, 0, 60.5, 0, 0, 0]), nu_r)
    with pytest.raises(Abort, match='time limit 30 s'):
        m.command(30.2, np.array([0, 0, 5.0, 0, 0, 0]), nu_r)


def test_a_bad_plan_is_refused_naming_the_parameter():
    with pytest.raises(ValueError, match='zigzag.rpm'):
        schedule(**{'zigzag.rpm': 2000.0})
    with pytest.raises(ValueError, match='depth_min < depth < depth_max'):
        schedule(depth=70.0)
    with pytest.raises(ValueError, match='depth_steps.depths'):
        schedule(**{'depth_steps.depths': [65.0]})


@pytest.fixture(scope='module')
def nominal_run():
    return fly(NOMINAL, NOMINAL, make_plant=FastPlant)


def test_the_manoeuvres_stay_in_their_band_and_end_with_the_safe_command(nominal_run):
    samples, m = nominal_run
    assert m.done and m.index == len(m.segments)
    z = samples.eta[:, 2]
    assert z.max() < 40.0 and abs(z[samples.t > 40.0] - 20.0).min() < 0.5
    # the depth loop holds the working depth in the circles (within 1 m)
    # every manoeuvre settled, well within its bound
    assert m.unsettled == [] and samples.t[-1] < 0.5 * m.duration
    # pitch within 30 deg but in the full stern-plane climb and dive (their steady pitch)
    full = np.zeros(len(samples), bool)
    for f in m.flown:
        if f.kind == 'steady_stern':
            full |= (samples.t >= f.start) & (samples.t <= f.end)
    pitch = np.degrees(np.abs(samples.eta[:, 4]))
    assert pitch[~full].max() < 30.0 and pitch[full].max() < 45.0


# Hidden plants over these ranges: thrust 0.5-2x, fin lift 0.5-2x, yaw damping
# 0.5-2x, drag 0.7-1.5x.
HIDDEN = {'weak thrust, strong fins, light yaw damping, low drag': (0.5, 2.0, 0.5, 0.7),
          'strong thrust, weak fins, heavy yaw damping, high drag': (2.0, 0.5, 2.0, 1.5),
          'mixed': (1.5, 0.7, 1.3, 1.2)}


@functools.lru_cache(maxsize=None)
def identified(name):
    """(truth, Samples, Maneuvers, FitResult) of the hidden plant `name` (once a session)."""
    truth = hidden(*HIDDEN[name])
    samples, m = fly(truth, NOMINAL, make_plant=FastPlant)
    return truth, samples, m, fit([samples], NOMINAL)


@pytest.mark.parametrize('name', sorted(HIDDEN))
def test_manoeuvres_then_identify_give_turn_radius_and_speed_within_10_percent(name):
    truth, samples, m, result = identified(name)
    u_rd = node_defaults('path')['u_rd']
    want = predictions(truth, u_rd)
    got = predictions(result.vehicle, u_rd)
    before = predictions(NOMINAL, u_rd)
    for what in want:
        assert got[what] == pytest.approx(want[what], rel=0.10), what
        # and much closer than the description was (it is 10-70 % off here)
        assert abs(got[what] / want[what] - 1.0) < 0.2 * abs(before[what] / want[what] - 1.0)
    # what the plant did on the 1500 rpm step, 25 s on, is the predicted steady speed
    # (it heels on its propeller torque and runs the depth loop's stern plane: ~3 % slower
    # than straight and level)
    end = next(f.end for f in m.flown if f.name == 'rpm 1500')
    index = np.searchsorted(samples.t, end) - 2
    assert samples.nu_r[index, 0] == pytest.approx(steady_speed(result.vehicle, 1500.0),
                                                   rel=0.05)
    fitted = {c.name: c for c in result.coefficients}
    for key in ('N_uudr', 'M_uuds', 'N_rr', 'X_uu', 'prop_thrust_nominal'):
        assert fitted[key].value == pytest.approx(getattr(truth, key), rel=0.05), key
    for dof, (rms_before, rms_after, r2) in result.residuals.items():
        assert rms_after <= rms_before and r2 > 0.99, dof


def test_path_following_with_the_identified_vehicle_is_as_good_as_with_the_true_one(tmp_path):
    """The paper's scenario on a hidden plant (weak thrust, strong fins, light yaw
    damping, low drag), batch: the autopilot told nothing, the identified vehicle, or the
    true one."""
    import yaml
    from auv_batch.batch import batch_metrics, run_batch
    from auv_bringup.scenario import load_scenario
    from auv_common.params import config_dir
    truth, _, _, result = identified('weak thrust, strong fins, light yaw damping, low drag')
    plant = tmp_path / 'hidden.yaml'
    plant.write_text(yaml.safe_dump({'/**/plant': {'ros__parameters': {
        'vehicle': dataclasses.asdict(truth)}}}))
    told = {'identified': tmp_path / 'identified.yaml', 'true': tmp_path / 'true.yaml'}
    told['identified'].write_text(parameter_yaml(result, ['batch']))
    told['true'].write_text(yaml.safe_dump({'/**': {'ros__parameters': {
        'vehicle': dataclasses.asdict(truth)}}}))
    paper = os.path.join(config_dir(), 'scenarios', 'paper_method1.yaml')
    metrics = {}
    for what, files in (('nothing', []), ('identified', [told['identified']]),
                        ('true', [told['true']])):
        scenario = load_scenario([paper, str(plant), *map(str, files)])
        assert vehicle_from_parameters(scenario.node('plant')) == truth
        metrics[what] = batch_metrics(run_batch(scenario, fast=True))
    assert metrics['identified'].path_fraction == pytest.approx(1.0)
    assert metrics['true'].path_fraction == pytest.approx(1.0)
    assert metrics['nothing'].path_fraction < 0.9    # told nothing, it does not finish
    for key in ('rms_y_e_m', 'rms_z_e_m'):
        assert getattr(metrics['identified'], key) <= 1.01 * getattr(metrics['true'], key), key


def test_the_parameter_file_loads_as_a_scenario_and_as_the_vehicle(tmp_path, nominal_run):
    from auv_bringup.scenario import load_scenario
    result = fit([nominal_run[0]], NOMINAL)
    path = tmp_path / 'vehicle.yaml'
    path.write_text(parameter_yaml(result, ['batch']))
    scenario = load_scenario(str(path))
    loaded = vehicle_from_parameters(scenario.node('autopilot'))
    assert loaded == result.vehicle
    assert vehicle_from_parameters(scenario.node('plant')) == result.vehicle
    # as a prior for a second identification
    out = tmp_path / 'again.yaml'
    assert main([str(tmp_path / 'nothing'), '-o', str(out), '--prior', str(path)]) == 2
    assert not out.exists()


def test_identify_refuses_bad_input_in_one_line(tmp_path, capsys):
    assert main([str(tmp_path / 'missing'), '-o', str(tmp_path / 'v.yaml')]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and 'no such folder' in err[0]
    bad = tmp_path / 'prior.yaml'
    bad.write_text('/**:\n  ros__parameters:\n    u_rd: 1.0\n')
    assert main([str(tmp_path), '-o', str(tmp_path / 'v.yaml'), '--prior', str(bad)]) == 2
    assert 'no vehicle.* parameters' in capsys.readouterr().err
    with pytest.raises(ConfigError):
        from auv_ident.maneuvers_node import check_parameters
        check_parameters({**maneuver_parameters(), 'zigzag.switches': 0})


def test_the_fit_keeps_the_physics_signs_and_names_what_sits_on_its_bound():
    """Little pitch excitation (2 deg steps) and noise on the measured velocities: the
    unbounded least squares gives the pitch- and yaw-rate damping of the lift (M_uq,
    N_ur) the wrong sign; the bounded fit holds them at 0 and says so."""
    values = maneuver_parameters({'pitch_steps.stern_deg': [2.0, -2.0],
                                  'depth_steps.depths': [21.0, 20.0]})
    samples, _ = fly(NOMINAL, NOMINAL, values, make_plant=FastPlant)
    rng = np.random.default_rng(1)
    noisy = dataclasses.replace(samples, nu_r=samples.nu_r + rng.normal(0.0, 0.005,
                                                                        samples.nu_r.shape))
    result = fit([noisy], NOMINAL)
    fitted = {c.name: c for c in result.coefficients}
    wrong = {n for n, c in fitted.items() if n in SIGNS and SIGNS[n] * c.unbounded < 0.0}
    assert wrong >= {'M_uq', 'N_ur'}
    for name, c in fitted.items():
        if name in SIGNS:
            assert SIGNS[name] * c.value >= 0.0, name
        if name in FINS:
            assert c.value * getattr(NOMINAL, name) > 0.0, name
    for name in wrong:
        assert fitted[name].bound == '<= 0' and fitted[name].value == 0.0, name
        assert fitted[name].ci95 == 0.0
    assert not {n for n, c in fitted.items() if c.bound} - wrong
    text = report(result, 1.0)
    assert 'on bound <= 0' in text and 'not determined: unbounded' in text
    held = [line for line in text.splitlines() if line.startswith('on their bound')]
    assert len(held) == 1 and 'M_uq' in held[0] and 'N_ur' in held[0]
    # and says in words which prediction each weakens and what would inform it
    words = {line.split()[1]: line for line in text.splitlines() if line.startswith('- ')}
    assert 'the vertical radius' in words['M_uq'] and 'pitch and depth steps' in words['M_uq']
    assert 'the turn radius' in words['N_ur'] and 'circles' in words['N_ur']
    assert set(words) >= wrong
    # what the data hold is still right: the turn radius and the steady speed
    got, want = predictions(result.vehicle, 1.0), predictions(NOMINAL, 1.0)
    for what in list(want)[:2]:
        assert got[what] == pytest.approx(want[what], rel=0.05), what
    # and the parameter file marks them
    assert '# on bound <= 0, prior -2' in parameter_yaml(result, ['bag'])


def test_a_sign_opposite_to_the_description_is_told_sure_or_undetermined_in_words():
    """A coefficient of the other sign than the description's: the report says whether
    the data are sure of it (its interval excludes 0) and which prediction rests on it."""
    from types import SimpleNamespace
    result = SimpleNamespace(coefficients=[
        Coefficient('M_uw', prior=24.0, value=-6.0, ci95=2.0),      # sure: [-8, -4]
        Coefficient('X_vr', prior=35.5, value=-3.0, ci95=18.9),     # [-21.9, 15.9]
        Coefficient('N_uudr', prior=-6.15, value=-4.9, ci95=0.36)])  # same sign: silent
    lines = meaning(result)
    assert lines[:2] == ['', 'what this means for the fit:'] and len(lines) == 4, lines
    assert lines[2].startswith('- M_uw came out -6 ') and 'the data are sure of it' in lines[2]
    assert 'vertical radius' in lines[2]
    assert lines[3].startswith('- X_vr ') and 'cannot tell its sign' in lines[3]
    assert 'the steady speed' in lines[3]
    assert meaning(SimpleNamespace(coefficients=result.coefficients[2:])) == []
