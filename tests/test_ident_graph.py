"""The maneuvers node on the graph: in lockstep with the plant (a hidden vehicle) it
answers every instant once, ends with the safe command and exit code 0, and leaves a
bag that `identify` reads; the parameter file it writes starts a node. A time limit
aborts with the safe command, one line and exit code 1."""

import math
import time

import yaml
from matplotlib.image import imread

from auv_bag.bag_reader import read_run
from auv_common import interfaces
from auv_ident.identify import main as identify
from figure_checks import assert_not_blank

# A short plan: one of each manoeuvre.
SHORT = {'dive.duration': 10.0, 'rpm_ladder.rpm': [800.0, 1500.0], 'rpm_ladder.hold': 12.0,
         'circles.rudder_fraction': [0.5, 1.0], 'circles.hold': 15.0,
         'zigzag.angles_deg': [10.0], 'zigzag.switches': 2, 'pitch_steps.stern_deg': [6.0],
         'depth_steps.depths': [12.0], 'depth_steps.hold': 10.0, 'settle': 3.0}
STILL = {'current.velocity': [0.0, 0.0, 0.0], 'uncertainty.multipliers': [1.0, 1.0, 1.0]}


def test_maneuvers_in_lockstep_give_a_bag_that_identify_reads(launcher, tmp_path):
    hidden = tmp_path / 'hidden.yaml'
    hidden.write_text(yaml.safe_dump({'/**/plant': {'ros__parameters': {'vehicle': {
        'prop_thrust_nominal': 7.72, 'N_uudr': -9.225, 'Y_uudr': 14.46}}}}))
    plant = launcher.start('auv_dynamics', 'plant', params_files=[hidden],
                           parameters={**STILL, 'step_timeout': 30.0})
    bag = tmp_path / 'bag'
    maneuvers = launcher.start('auv_ident', 'maneuvers',
                               parameters={**SHORT, 'output': str(bag)})
    code = maneuvers.popen.wait(600.0)
    text = open(maneuvers.log_path).read()
    assert code == 0, maneuvers.describe_exit()
    assert 'maneuvers: done' in text and 'Traceback' not in text
    # the short plan's circles (15 s) cannot turn their heading: the node says so, and
    # each segment's start names its rpm (the circles' from the trim pass)
    assert 'circle +13.6 deg at 1 m/s: did not settle: not steady after 15 s (its bound)' \
        in text, text[-3000:]
    assert ': circle +13.6 deg at 1 m/s (settle) at ' in text
    launcher.stop(plant)
    run = read_run(bag)
    odom = run.get(interfaces.ODOMETRY.name)
    cmd = run.get(interfaces.ACTUATOR_CMD.name)
    # one command per instant, stamped with it (the plant's instant after the last
    # command may be recorded too); the last is the safe command
    instants = sorted(set(odom.stamp_ns))
    assert list(cmd.stamp_ns) == [s for s in instants if s <= cmd.stamp_ns[-1]]
    assert len(instants) - len(cmd) <= 1
    assert cmd['propeller'][-1] == 0.0 and cmd['rudder'][-1] == 0.0 \
        and cmd['stern_plane'][-1] == 0.0
    assert run.has(interfaces.ACTUATOR_STATE.name) and run.has(interfaces.WATER_VELOCITY.name)
    assert odom.t[-1] > 100.0
    out = tmp_path / 'vehicle.yaml'
    assert identify([str(bag), '-o', str(out), '--plots', str(tmp_path / 'plots')]) == 0
    # identify's figures (11 in wide at 110 dpi; the predictions 8 in high), not blank
    for figure, height in (('forces.png', None), ('predictions_0.png', 8 * 110)):
        path = tmp_path / 'plots' / figure
        assert_not_blank(path, 11 * 110, height or imread(path).shape[0])
    fitted = yaml.safe_load(out.read_text())['/**']['ros__parameters']['vehicle']
    assert abs(fitted['prop_thrust_nominal'] / 7.72 - 1.0) < 0.05
    assert abs(fitted['N_uudr'] / -9.225 - 1.0) < 0.05
    # the file starts a node as it is
    autopilot = launcher.start('auv_controller', 'autopilot', params_files=[out])
    deadline = time.monotonic() + 60.0
    while time.monotonic() < deadline and 'autopilot law' not in open(autopilot.log_path).read():
        assert autopilot.poll() is None, autopilot.describe_exit()
        time.sleep(0.2)
    assert 'autopilot law' in open(autopilot.log_path).read()
    assert launcher.stop(autopilot) == 0


def test_the_time_limit_aborts_with_the_safe_command(launcher, tmp_path):
    plant = launcher.start('auv_dynamics', 'plant', parameters={**STILL, 'step_timeout': 30.0})
    bag = tmp_path / 'bag'
    maneuvers = launcher.start('auv_ident', 'maneuvers',
                               parameters={'time_limit': 3.0, 'output': str(bag)})
    code = maneuvers.popen.wait(300.0)
    lines = open(maneuvers.log_path).read().splitlines()
    launcher.stop(plant)
    assert code == 1
    assert lines[-1].startswith('maneuvers: aborted: time limit 3 s reached')
    cmd = read_run(bag).get(interfaces.ACTUATOR_CMD.name)
    assert cmd['propeller'][-1] == 0.0 and cmd['propeller'][0] > 0.0


def test_with_a_drivers_rate_on_the_wall_clock(launcher, ros_node, tmp_path):
    """sync_mode latest, wall clock, a stand-in driver (best-effort odometry at 20 Hz,
    water velocity at 5 Hz, not co-stamped, jitter): one command per odometry, stamped
    with it; the plan ends, exit 0; identify reads the bag (commands slewed, no
    actuator_state)."""
    import os
    import sys
    here = os.path.dirname(os.path.abspath(__file__))
    plan = {'sync_mode': 'latest', 'use_sim_time': False, 'depth': 5.0, 'settle': 1.0,
            'dive.duration': 3.0, 'rpm_ladder.rpm': [1300.0], 'rpm_ladder.hold': 3.0,
            'circles.rudder_fraction': [1.0], 'circles.hold': 3.0,
            'zigzag.angles_deg': [10.0], 'zigzag.switches': 1, 'zigzag.timeout': 3.0,
            'pitch_steps.stern_deg': [5.0], 'pitch_steps.hold': 1.0,
            'pitch_steps.recover': 1.0, 'pitch_steps.steady_max': 1.0,
            'depth_steps.depths': [6.0], 'depth_steps.hold': 1.0}
    bag = tmp_path / 'bag'
    maneuvers = launcher.start('auv_ident', 'maneuvers', parameters={**plan,
                                                                      'output': str(bag)})
    assert ros_node.spin_until(lambda: ros_node.count_subscribers(
        interfaces.NAMESPACE + '/odometry') >= 2, 60.0), maneuvers.describe_exit()
    driver = launcher.start_command('driver', [sys.executable, os.path.join(
        here, 'stand_in_driver.py'), '--duration', '45', '--eta', '0', '0', '5', '0', '0',
        '0', '--nu', '1', '0', '0', '0', '0', '0', '--rpm', '1100'])
    code = maneuvers.popen.wait(120.0)
    assert code == 0, maneuvers.describe_exit()
    launcher.stop(driver)
    run = read_run(bag)
    odom = run.get(interfaces.ODOMETRY.name)
    cmd = run.get(interfaces.ACTUATOR_CMD.name)
    assert len(set(cmd.stamp_ns)) == len(cmd) and set(cmd.stamp_ns) <= set(odom.stamp_ns)
    assert len(cmd) >= 0.9 * len([s for s in odom.stamp_ns if s <= cmd.stamp_ns[-1]])
    assert (cmd.t[-1] - cmd.t[0]) > 20.0 and cmd['propeller'][-1] == 0.0
    out = tmp_path / 'vehicle.yaml'
    assert identify([str(bag), '-o', str(out)]) == 0
    # A plan of 3 s holds fits little, but what it fits is read from the bag: every value
    # finite, the fins' control derivatives of REMUS's signs and the thrust positive.
    fitted = yaml.safe_load(out.read_text())['/**']['ros__parameters']['vehicle']
    assert all(math.isfinite(v) for v in fitted.values()), fitted
    assert fitted['Y_uudr'] > 0 and fitted['N_uudr'] < 0, fitted
    assert fitted['Z_uuds'] < 0 and fitted['M_uuds'] < 0, fitted
    assert fitted['prop_thrust_nominal'] > 0, fitted
