"""Stamps are checked and the verdict tells the truth (docs/faults.md):
an input stamped far ahead is refused, counted and never used (a node started by hand,
and a runner's graph, spoofed by tests/graph_saboteur.py); the plant refuses and counts
an out-of-range, malformed or future command; a run that was fed spoofed stamps, or whose
vehicle left the envelope is "degraded" (exit code 3), from what the nodes published,
also judged from its bag alone; a normal run, and one whose autopilot was stopped for 3 s
(lockstep waits), is "complete" with exit code 0."""

import io
import math
import os
import subprocess
import sys

import numpy as np
import pytest
import yaml
from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import TwistStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState

from auv_bringup import verdict
from auv_bringup.launcher import ros_environment
from auv_common import interfaces
from auv_common.cdr import header_stamp_ns
from auv_common.params import ConfigError, node_defaults
from auv_common.ros_io import (fill_odometry, fill_twist, ns_to_stamp, qos_for, read_odometry,
                               seconds_to_ns, stamp_to_ns)
from auv_common.stamps import AHEAD, BACKWARDS, NEW, REPEAT, classify_stamp
from auv_path.envelope import Envelope, EnvelopeWatch
from domains import domain_for
from test_faults_nodes import collect

NS = interfaces.NAMESPACE + '/'
HERE = os.path.dirname(os.path.abspath(__file__))
SABOTEUR = os.path.join(HERE, 'graph_saboteur.py')
S = 1_000_000_000


# --- The pure parts ---
def test_classify_stamp():
    bound = S  # 1 s
    assert classify_stamp(5 * S, None, None, bound) == NEW           # nothing known yet
    assert classify_stamp(10**5 * S, None, None, bound) == NEW
    assert classify_stamp(5 * S, 4 * S, 4 * S, bound) == NEW
    assert classify_stamp(5 * S, 4 * S, 4 * S, 0) == AHEAD           # bound 0: the plant
    assert classify_stamp(4 * S, 4 * S, 4 * S, bound) == REPEAT
    assert classify_stamp(3 * S, 4 * S, 4 * S, bound) == BACKWARDS
    assert classify_stamp(5 * S + 1, 4 * S, 4 * S, bound) == AHEAD    # just past the bound
    assert classify_stamp(5 * S, 4 * S, 4 * S, bound) == NEW          # on it: in
    assert classify_stamp(10**5 * S + 4 * S, 4 * S, 4 * S, bound) == AHEAD
    assert classify_stamp(9 * S, None, 8 * S + S // 2, bound) == NEW  # a clock reference


def test_envelope_breaches_and_watch():
    envelope = Envelope.from_parameters({'envelope.max_path_distance': 50.0,
                                         'envelope.min_depth': 0.0,
                                         'envelope.max_depth_sigma': 1.0})
    assert envelope.breaches(30.0, 39.0, 5.0) == {}           # hypot 49.2 m: inside
    assert set(envelope.breaches(30.0, 41.0, 5.0)) == {'path'}  # 50.8 m
    assert set(envelope.breaches(0.0, 0.0, -0.01)) == {'surface'}
    assert envelope.breaches(0.0, 0.0, 0.0) == {}
    watch = EnvelopeWatch(envelope)
    assert watch.update(0.1, 20.0, 5.0, 0.0) == []
    first = watch.update(0.2, 236.0, 0.0, -1.5)
    assert len(first) == 2 and 'off the path by 236.0 m' in first[0] and 't = 0.200 s' in first[0]
    assert watch.update(0.3, 240.0, 0.0, -1.0) == []           # reported once per kind
    values = watch.values()
    assert values['envelope_breaches'] == 2 and values['max_path_distance_m'] == '240.000'
    assert values['min_z_m'] == '-1.500'
    good = {'envelope.max_path_distance': 50.0, 'envelope.min_depth': 0.0,
            'envelope.max_depth_sigma': 1.0}
    for bad in ({'envelope.max_path_distance': 0.0}, {'envelope.min_depth': math.nan},
                {'envelope.max_depth_sigma': 0.0}, {'envelope.max_depth_sigma': math.inf}):
        with pytest.raises(ConfigError, match='envelope'):
            Envelope.from_parameters({**good, **bad})


def test_the_surface_bound_allows_the_declared_depth_sigma():
    """On a measured depth the surface bound is widened by DEPTH_SIGMAS (5) times the
    depth's declared sigma; without one (0) the check is exactly z < min_depth."""
    from types import SimpleNamespace

    from auv_common.ros_io import Z_VARIANCE, read_depth_sigma
    from auv_path.envelope import DEPTH_SIGMAS
    envelope = Envelope.from_parameters({'envelope.max_path_distance': 50.0,
                                         'envelope.min_depth': 0.0,
                                         'envelope.max_depth_sigma': 1.0})
    assert DEPTH_SIGMAS == 5.0
    assert envelope.breaches(0.0, 0.0, -0.24, depth_sigma=0.05) == {}   # 5 x 0.05 = 0.25
    text = envelope.breaches(0.0, 0.0, -0.26, depth_sigma=0.05)['surface']
    assert 'z = -0.26 m' in text and '5 x the declared depth sigma 0.05 m' in text
    assert set(envelope.breaches(0.0, 0.0, -0.01, depth_sigma=0.0)) == {'surface'}
    watch = EnvelopeWatch(envelope)
    assert watch.update(0.1, 0.0, 0.0, -0.3, 0.1) == [] and watch.values()['min_z_m'] == '-0.300'
    # An absurd declaration (variance 1e12 m²) is named once a spell and does not switch
    # the check off: the bound (1 m) is used, 5 m of tolerance.
    named = watch.update(0.2, 0.0, 0.0, -4.0, 1e6)
    assert len(named) == 1 and 'declared depth sigma 1e+06 m at t = 0.200 s is beyond ' \
        'envelope.max_depth_sigma 1 m' in named[0]
    assert watch.update(0.3, 0.0, 0.0, -4.0, 1e6) == []               # once a spell
    breach = watch.update(0.4, 0.0, 0.0, -5.5, 1e6)                  # 5.5 m > 5 x 1 m
    assert len(breach) == 1 and 'above the surface: z = -5.50 m' in breach[0]
    assert watch.update(0.5, 0.0, 0.0, -0.1, 0.05) == []
    assert len(watch.update(0.6, 0.0, 0.0, -0.1, 1e6)) == 1           # a new spell
    assert watch.values()['depth_sigmas_beyond_bound'] == 4

    def odometry(variance):
        covariance = [0.0] * 36
        covariance[Z_VARIANCE] = variance
        return SimpleNamespace(pose=SimpleNamespace(covariance=covariance))
    assert Z_VARIANCE == 2 * 6 + 2                       # row z, column z of 6 x 6
    assert read_depth_sigma(odometry(0.0025)) == pytest.approx(0.05)
    assert read_depth_sigma(odometry(0.0)) == 0.0
    assert read_depth_sigma(odometry(-1.0)) == 0.0       # drivers' "unknown"
    with pytest.raises(ValueError, match=r'covariance \(z, z\) is not finite'):
        read_depth_sigma(odometry(math.nan))


def clean_statuses():
    return {verdict.PLANT: {'steps': '150', 'missed_deadlines': '0', 'rejected_commands': '0',
                            'refused_stamps': '0'},
            verdict.PATH: {'faults': '0', 'refused_stamps': '0', 'envelope_breaches': '0'},
            verdict.GUIDANCE: {'faults': '0', 'refused_stamps': '0'},
            verdict.AUTOPILOT: {'faults': '0', 'refused_stamps': '0', 'safe_commands': '0'}}


def test_verdict_reasons():
    assert verdict.reasons(clean_statuses(), {'odometry': (0, 151)}) == []
    for node, key, value, text in (
            (verdict.PLANT, 'missed_deadlines', '7', '7 missed deadlines'),
            (verdict.PLANT, 'hangs', '1', '1 instants held up beyond the plant'),
            (verdict.PLANT, 'rejected_commands', '1', '1 commands rejected'),
            (verdict.PLANT, 'refused_stamps', '2', '2 commands refused by the plant'),
            (verdict.GUIDANCE, 'faults', '3', 'guidance: 3 inputs refused'),
            (verdict.AUTOPILOT, 'safe_commands', '4', 'autopilot: 4 safe-state commands'),
            (verdict.PATH, 'envelope_breaches', '9', '(9 instants outside')):
        statuses = clean_statuses()
        statuses[node][key] = value
        found = verdict.reasons(statuses)
        assert len(found) == 1 and text in found[0], found
    found = verdict.reasons(clean_statuses(), {'odometry': (3, 151), 'water_velocity': (0, 151)})
    assert found == ['recording lost messages: odometry: 3 of 151 instants missing from the bag']
    statuses = clean_statuses()
    del statuses[verdict.GUIDANCE]
    assert 'no status from auv_guidance/guidance' in verdict.reasons(statuses)[0]
    assert verdict.expected_instants(clean_statuses(), 100_000_000) == {
        k * 100_000_000 for k in range(151)}


# --- Nodes started by hand ---
def saboteur(domain_id, *args):
    env = ros_environment(domain_id)
    return subprocess.Popen([sys.executable, SABOTEUR, *args], env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)


def finish(proc, timeout=60.0):
    try:
        out, _ = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, _ = proc.communicate()
    assert proc.returncode == 0, f'the saboteur did not act: {out}'
    return out


def last_values(diagnostics, name):
    found = [s for msg in diagnostics for s in msg.status if s.name == name]
    return ({kv.key: kv.value for kv in found[-1].values}, found) if found else ({}, [])


def test_path_node_refuses_odometry_stamped_far_ahead(launcher, ros_node, domain_id):
    """Odometry and water velocity stamped t + 1e5 s into a path node started by hand:
    refused (6 messages counted, WARN, logged once per input), never computed (no
    target stamped after t), and the next genuine instant is computed as usual."""
    path = launcher.start('auv_path', 'path', parameters={'health_period': 0.3})
    node = ros_node
    pubs = {t.name: node.create_publisher(Odometry if t is interfaces.ODOMETRY else TwistStamped,
                                          NS + t.name, qos_for(t))
            for t in (interfaces.ODOMETRY, interfaces.WATER_VELOCITY)}
    targets = collect(node, interfaces.TARGET)
    errors = collect(node, interfaces.PATH_ERRORS)
    diagnostics = collect(node, interfaces.DIAGNOSTICS, absolute=True)
    assert node.spin_until(lambda: all(p.get_subscription_count() > 0 for p in pubs.values())
                           and last_values(diagnostics, 'auv_path/path')[1],
                           timeout=20.0), path.describe_exit()

    def send(k):
        eta = np.array([0.5 + 0.1 * k, -19.5, 5.5, 0.0, 0.3, 0.1])
        nu = np.array([1.0, 0.0, 0.05, 0.0, 0.0, 0.0])
        stamp = ns_to_stamp(seconds_to_ns(0.1 * k))
        pubs['water_velocity'].publish(fill_twist(TwistStamped(), stamp, nu))
        pubs['odometry'].publish(fill_odometry(Odometry(), stamp, eta, nu))

    spoof = saboteur(domain_id, 'spoof', '--after', '0.2', '--subscribers', '1')
    assert node.spin_until(lambda: all(p.get_subscription_count() >= 2 for p in pubs.values()),
                           timeout=30.0), 'the saboteur did not subscribe'
    for k in range(3):
        send(k)
        assert node.spin_until(lambda: len(targets) == len(errors) == k + 1,
                               timeout=10.0), f't_{k}'
    print(finish(spoof))
    assert node.spin_until(lambda: last_values(diagnostics, 'auv_path/path')[0].get(
        'refused_stamps') == '6', timeout=10.0), last_values(diagnostics, 'auv_path/path')[0]
    values, found = last_values(diagnostics, 'auv_path/path')
    assert values['faults'] == '6', values
    assert 'stamped 100000.200 s refused: stamp ahead, 100000.000 s after' in values['last_fault']
    assert any(s.level == DiagnosticStatus.WARN and 'stamp ahead' in s.message for s in found)
    # The diagnostics speak of the node's time, never of the spoofed one.
    assert all(stamp_to_ns(msg.header.stamp) < 10 * S for msg in diagnostics)
    send(3)
    assert node.spin_until(lambda: len(targets) == 4 and len(errors) == 4, timeout=10.0)
    assert [stamp_to_ns(t.header.stamp) for t in targets] == [seconds_to_ns(0.1 * k)
                                                              for k in range(4)]
    s = [dict(zip(m.name, m.position))['s'] for m in errors]
    assert s[3] - s[2] < 1.0, f'the target jumped: s = {s}'   # dt = 0.1 s, not 1e5 s
    log = open(path.log_path, encoding='utf-8').read()
    assert log.count('stamp ahead') == 2, log   # once per input (odometry, water velocity)
    assert path.poll() is None


def test_latest_mode_measures_stamps_against_the_clock(launcher, ros_node):
    """A path node as on a real vehicle (sync_mode latest, wall clock): odometry stamped
    5 s in the past (beyond max_stamp_jump behind the clock: refused, counted), then 0.5 s
    in the past (a latency within the bound: computed), then now, then now + 1e5 s
    (refused, counted), then now again (computed: no lock-out)."""
    import time
    path = launcher.start('auv_path', 'path', parameters={
        'sync_mode': 'latest', 'use_sim_time': False, 'health_period': 0.3})
    node = ros_node
    pubs = {t.name: node.create_publisher(Odometry if t is interfaces.ODOMETRY else TwistStamped,
                                          NS + t.name, qos_for(t))
            for t in (interfaces.ODOMETRY, interfaces.WATER_VELOCITY)}
    targets = collect(node, interfaces.TARGET)
    diagnostics = collect(node, interfaces.DIAGNOSTICS, absolute=True)
    assert node.spin_until(lambda: all(p.get_subscription_count() > 0 for p in pubs.values())
                           and last_values(diagnostics, 'auv_path/path')[1],
                           timeout=20.0), path.describe_exit()
    eta = np.array([0.5, -19.5, 5.5, 0.0, 0.3, 0.1])
    nu = np.array([1.0, 0.0, 0.05, 0.0, 0.0, 0.0])

    def send(stamp_ns, water=True):
        stamp = ns_to_stamp(stamp_ns)
        if water:
            pubs['water_velocity'].publish(fill_twist(TwistStamped(), stamp, nu))
        pubs['odometry'].publish(fill_odometry(Odometry(), stamp, eta, nu))

    def answered(stamp_ns):
        return any(stamp_to_ns(t.header.stamp) == stamp_ns for t in targets)

    # Stamps from this process's wall clock, which the node runs on too. The first one
    # again until answered: the node's best-effort subscriptions may match our writers
    # after we see theirs (matching is per side), and drop what comes before.
    behind = []
    assert node.until_answered(
        lambda: (behind.append(time.time_ns() - 5 * S), send(behind[-1])),
        lambda: last_values(diagnostics, 'auv_path/path')[0].get('refused_stamps', '0') != '0',
        period=2.0)
    assert not any(answered(p) for p in behind)
    assert 'stamp behind, 5.' in open(path.log_path, encoding='utf-8').read()
    refused = int(last_values(diagnostics, 'auv_path/path')[0]['refused_stamps'])
    past = []
    assert node.until_answered(lambda: (past.append(time.time_ns() - S // 2), send(past[-1])),
                               lambda: any(answered(p) for p in past), period=2.0)
    now = time.time_ns()
    send(now)
    assert node.spin_until(lambda: answered(now), timeout=30.0)
    spoofed = time.time_ns() + 10**5 * S
    send(spoofed, water=False)
    assert node.spin_until(lambda: int(last_values(diagnostics, 'auv_path/path')[0].get(
        'refused_stamps', '0')) > refused, timeout=30.0), \
        last_values(diagnostics, 'auv_path/path')[0]
    now = time.time_ns()
    send(now, water=False)
    assert node.spin_until(lambda: answered(now), timeout=30.0)
    assert all(stamp_to_ns(t.header.stamp) < spoofed - S for t in targets)
    assert path.poll() is None


def plant_by_hand(launcher, node, timeout=60.0):
    """A plant started by hand (step_timeout 30 s: it never advances on a held command)
    and `node`'s actuator_cmd publisher, once they have matched: (plant process, its
    odometry, /diagnostics, the publisher)."""
    plant = launcher.start('auv_dynamics', 'plant', parameters={'step_timeout': 30.0})
    odometry = collect(node, interfaces.ODOMETRY)
    diagnostics = collect(node, interfaces.DIAGNOSTICS, absolute=True)
    pub = node.create_publisher(JointState, NS + interfaces.ACTUATOR_CMD.name,
                                qos_for(interfaces.ACTUATOR_CMD))
    assert node.spin_until(lambda: odometry and pub.get_subscription_count() > 0,
                           timeout=timeout), plant.describe_exit()
    return plant, odometry, diagnostics, pub


def test_plant_refuses_and_counts_bad_commands(launcher, ros_node):
    """A rudder of 10 rad, a JointState with arrays of unequal length and a command
    stamped t + 1e5 s into a plant started by hand: none applied (the plant stays at t_0),
    each reported on /diagnostics (WARN) and counted in plant/status; the next good
    command is applied as the core applies it (the bad ones left no trace)."""
    from auv_dynamics.plant import ActuatorCommand
    from auv_dynamics.plant_node import check_parameters
    node = ros_node
    status = collect(node, interfaces.PLANT_STATUS)
    plant, odometry, diagnostics, pub = plant_by_hand(launcher, node)

    def command(stern, rudder, prop=100.0, stamp_ns=0, positions=None):
        msg = JointState()
        msg.header.stamp = ns_to_stamp(stamp_ns)
        msg.name = list(interfaces.ACTUATOR_JOINTS)
        msg.position = positions if positions is not None else [0.0, stern, rudder]
        msg.velocity = [prop, 0.0, 0.0]
        return msg

    def plant_values():
        return last_values(diagnostics, 'auv_dynamics/plant')[0]

    pub.publish(command(0.0, 10.0))
    assert node.spin_until(lambda: plant_values().get('rejected_commands') == '1', 5.0)
    text = [s.message for s in last_values(diagnostics, 'auv_dynamics/plant')[1]][-1]
    assert 'out of range: rudder 10 rad is beyond the limit +-0.237365 rad' in text, text
    pub.publish(command(0.0, 0.0, positions=[0.0, 0.0]))          # 2 positions, 3 names
    assert node.spin_until(lambda: plant_values().get('rejected_commands') == '2', 5.0)
    assert 'position and velocity for every joint' in \
        last_values(diagnostics, 'auv_dynamics/plant')[1][-1].message
    pub.publish(command(0.0, 0.1, stamp_ns=10**5 * S))             # a future instant
    assert node.spin_until(lambda: plant_values().get('refused_stamps') == '1', 5.0)
    last = last_values(diagnostics, 'auv_dynamics/plant')[1][-1]
    assert last.level == DiagnosticStatus.WARN and 'stamped 100000.000 s refused' in last.message
    def counts():
        fields = dict(zip(status[-1].name, status[-1].position)) if status else {}
        return fields.get('rejected_commands'), fields.get('refused_stamps')
    assert node.spin_until(lambda: counts() == (2.0, 1.0), 5.0), counts()
    assert all(stamp_to_ns(m.header.stamp) == 0 for m in odometry), 'advanced on a bad command'
    good = ActuatorCommand(100.0, math.radians(2.0), math.radians(-3.0))
    pub.publish(command(good.stern_plane, good.rudder, prop=good.propeller))
    assert node.spin_until(lambda: stamp_to_ns(odometry[-1].header.stamp) == seconds_to_ns(0.1),
                           timeout=5.0)
    core = check_parameters(node_defaults('plant')).plant
    core.step(good)
    eta, _ = read_odometry(odometry[-1])
    np.testing.assert_allclose(eta, core.output().eta, atol=1e-9, rtol=0)
    assert plant.poll() is None


# --- Runs of the runner ---
def short_run(tmp_path, name, duration=25.0, plant=None, path=None):
    from auv_bringup.scenario import load_scenario
    sections = {'runner': {'ros__parameters': {'name': name, 'duration': duration}}}
    if plant:
        sections['plant'] = {'ros__parameters': plant}
    if path:
        sections['path'] = {'ros__parameters': path}
    file = tmp_path / f'{name}.yaml'
    file.write_text(yaml.safe_dump(sections))
    return load_scenario(file)


# The plant holds t_0 until the saboteur listens too (path, guidance, autopilot, recorder
# and the saboteur): a graph runs ~30x real time, and would be over before it joined.
WITH_SABOTEUR = {'start_subscribers': 5}


def run(scenario, tmp_path, domain_id):
    from auv_bringup.run import run_scenario
    stream = io.StringIO()
    result = run_scenario(scenario, tmp_path / 'out', domain_id, stream=stream)
    line = stream.getvalue().strip().splitlines()[-1]
    print(line)
    return result, line


def judge_bag(bag_dir):
    proc = subprocess.run([sys.executable, '-m', 'auv_bringup.verdict', bag_dir],
                          capture_output=True, text=True, timeout=120)
    return proc.returncode, proc.stdout.strip() + proc.stderr.strip()


def test_a_normal_run_is_complete(tmp_path):
    result, line = run(short_run(tmp_path, 'normal', 15.0), tmp_path, domain_for('v-normal'))
    assert (result.status, result.exit_code, result.reasons) == ('duration', 0, []), line
    assert line == 'normal: duration: scenario time 15.0 s over'
    assert result.statuses[verdict.PLANT]['steps'] == '150'
    assert judge_bag(result.bag_dir) == (0, 'complete')
    # Every instant's answers are counted too, and were all recorded: the recorder
    # subscribed to odometry (and so let the plant start) once it had matched them.
    instants = verdict.expected_instants(result.statuses, 100_000_000)
    losses = verdict.recording_losses(result.bag_dir, instants)
    assert losses == {t.name: (0, 151) for t in verdict.INSTANT_TOPICS}, losses
    log = open(os.path.join(os.path.dirname(result.bag_dir), 'logs', 'recorder.log')).read()
    # (In the launch file's order of the graph's answers: recorder graph_answers.)
    assert ('publishers of /auv/target, /auv/path/errors, /auv/guidance/reference, '
            '/auv/actuator_cmd, /auv/wrench_cmd matched: recording /auv/odometry') in log, log
    # A copy without the first 4 instants of path/errors (a recorder that matched the
    # path node late) is degraded, by the bag alone. (By stamp, not by index: the plant's
    # start-up republishes instant 0, and the path node may answer it more than once.)
    thinned = tmp_path / 'thinned'
    copy_bag(result.bag_dir, thinned, drop=lambda topic, raw: topic == '/auv/path/errors'
             and header_stamp_ns(raw) < 4 * 100_000_000)
    code, text = judge_bag(thinned)
    assert (code, text) == (verdict.DEGRADED_EXIT, 'degraded: recording lost messages: '
                            'path/errors: 4 of 151 instants missing from the bag'), text


def copy_bag(source, target, drop):
    """A copy of bag `source` at `target` (our BagWriter) without the messages for which
    drop(topic, raw) is true (raw: the message's CDR bytes)."""
    from rosbags.rosbag2 import Reader
    from auv_bag.bag_writer import BagWriter
    with Reader(source) as reader, BagWriter(str(target)) as writer:
        out = {c.id: writer.add_topic(c.topic, c.msgtype, []) for c in reader.connections}
        for connection, log_ns, raw in reader.messages():
            if not drop(connection.topic, raw):
                writer.write(out[connection.id], raw, log_ns)


def test_an_intruder_spoofing_stamps_fails_the_run_and_moves_nothing(tmp_path):
    """Odometry and water velocity stamped t + 1e5 s injected into a runner's graph by a
    second publisher (which made the path jump to its end and the run say "complete" at
    15 s): the runner fails the run naming the second publisher (One run, one graph), and
    whatever of the spoofed messages arrived before the stop moved nothing: no instant
    computed past the run, the target never jumps. (The exact refusals, 6 of 6, are
    tested on a node started by hand above, where nothing stops the node.)"""
    domain = domain_for('v-spoof')
    spoof = saboteur(domain, 'spoof', '--after', '3.0', '--subscribers', '3',
                     '--timeout', '120', '--linger')
    try:
        result, line = run(short_run(tmp_path, 'spoofed', 300.0, plant=WITH_SABOTEUR),
                           tmp_path, domain)
    finally:
        spoof.kill()
        print(spoof.communicate()[0])
    print({name: result.statuses.get(name, {}).get('refused_stamps')
           for name in (verdict.PATH, verdict.GUIDANCE, verdict.AUTOPILOT)})
    assert result.status == 'second_publisher' and result.exit_code == 1, line
    assert '/auv/odometry' in line and '/saboteur' in line, line
    from auv_bag.bag_reader import read_run
    errors = read_run(result.bag_dir).get('path/errors')
    assert errors.t.max() <= 300.0 + 1e-9            # no instant computed at t + 1e5 s
    step = np.diff(errors['s']).max()
    assert step < 0.5, f'the target jumped by {step} m in one step'  # u_F dt: ~0.15 m


def test_an_autopilot_stopped_for_3_s_changes_nothing(tmp_path):
    """Lockstep: the plant waits for the command however long (simulated time stands
    still), so an autopilot SIGSTOPped for 3 s of wall time is no fault: the run is
    complete, no deadline missed, no instant held up, no safe state; so says its bag.
    (Stopped beyond the bound: tests/test_lockstep_load.py.)"""
    scenario = short_run(tmp_path, 'paused', 30.0, plant=WITH_SABOTEUR)
    result, line = run_paused(tmp_path, scenario, domain_for('v-sigstop'), 'autopilot', 3.0,
                              3.0)
    assert (result.status, result.exit_code) == ('duration', 0), line
    assert judge_bag(result.bag_dir) == (0, 'complete')


def run_paused(tmp_path, scenario, domain, node, after, seconds):
    """Run `scenario` with `node` SIGSTOPped for `seconds` wall s once odometry reached
    `after` s: lockstep waits, so no deadline was missed, no instant held up and no safe
    command sent. Returns (RunResult, its last line)."""
    pause = saboteur(domain, 'pause', '--after', str(after), '--seconds', str(seconds),
                     '--marker', str(tmp_path / 'out' / scenario.name), '--node', node)
    result, line = run(scenario, tmp_path, domain)
    print(finish(pause))
    plant = result.statuses[verdict.PLANT]
    assert (plant['missed_deadlines'], plant['hangs']) == ('0', '0'), plant
    assert result.statuses[verdict.AUTOPILOT]['safe_commands'] == '0'
    return result, line


def test_a_vehicle_out_of_its_envelope_makes_the_run_degraded(tmp_path):
    """A current of 5 m/s across a 60 m line: the vehicle is swept over 50 m off the path
    and breaks the surface; the path node reports both, the run is degraded."""
    scenario = short_run(tmp_path, 'swept', 25.0,
                         plant={'current': {'velocity': [0.0, 5.0, 0.0]}},
                         path={'path': {'waypoints': [0.0, 0.0, 5.0, 60.0, 0.0, 5.0],
                                        'segment_types': ['line']}})
    result, line = run(scenario, tmp_path, domain_for('v-envelope'))
    assert result.status == 'degraded' and result.exit_code == verdict.DEGRADED_EXIT, line
    assert 'off the path by' in line and 'above the surface' in line, line
    path = result.statuses[verdict.PATH]
    assert float(path['max_path_distance_m']) > 100.0 and float(path['min_z_m']) < 0.0, path
    code, text = judge_bag(result.bag_dir)
    assert code == verdict.DEGRADED_EXIT and 'envelope left' in text, text
