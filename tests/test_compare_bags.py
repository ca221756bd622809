"""The bag reader and the comparison on synthetic bags written with rosbags' own Writer
(MCAP storage, cdr), independent of the project's recorder."""

import json
import math
import os
import shutil
import subprocess
import sys
from dataclasses import asdict

import numpy as np
import pytest
import yaml
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from auv_bag.bag_reader import BagError, read_run
from auv_eval.compare import _json_safe, compare, format_value
from auv_eval.figures import FIGURES
from auv_eval.compute import compute_metrics
from auv_common import frames, interfaces
from figure_checks import assert_run_figures

TS = get_typestore(Stores.ROS2_JAZZY)
DT = 0.1
N = 600          # 60 s of samples
SWITCH = 300     # the target enters segment 1 at t = 30 s


def _header(ns, frame=''):
    Time = TS.types['builtin_interfaces/msg/Time']
    Header = TS.types['std_msgs/msg/Header']
    return Header(stamp=Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000),
                  frame_id=frame)


def _vector3(x, y, z):
    return TS.types['geometry_msgs/msg/Vector3'](x=float(x), y=float(y), z=float(z))


def _joint_state(ns, names, position, velocity):
    return TS.types['sensor_msgs/msg/JointState'](
        header=_header(ns), name=list(names),
        position=np.asarray(position, dtype=np.float64),
        velocity=np.asarray(velocity, dtype=np.float64),
        effort=np.zeros(0, dtype=np.float64))


def _odometry(ns, xyz, euler, lin, ang, frame, child):
    T = TS.types
    q = frames.euler_to_quaternion(*euler)
    pose = T['geometry_msgs/msg/PoseWithCovariance'](
        pose=T['geometry_msgs/msg/Pose'](
            position=T['geometry_msgs/msg/Point'](x=float(xyz[0]), y=float(xyz[1]),
                                                  z=float(xyz[2])),
            orientation=T['geometry_msgs/msg/Quaternion'](x=q[0], y=q[1], z=q[2], w=q[3])),
        covariance=np.zeros(36, dtype=np.float64))
    twist = T['geometry_msgs/msg/TwistWithCovariance'](
        twist=T['geometry_msgs/msg/Twist'](linear=_vector3(*lin), angular=_vector3(*ang)),
        covariance=np.zeros(36, dtype=np.float64))
    return T['nav_msgs/msg/Odometry'](header=_header(ns, frame), child_frame_id=child,
                                      pose=pose, twist=twist)


def synthetic_run(gain=1.0, name='run_a'):
    """Arrays of a made-up run: errors decaying from (3, 4, 2) m, a switch at 30 s after
    which y_e jumps by 1.5*gain m and decays again; segment 0 an arc, 1 a line."""
    t = np.arange(N) * DT
    x_e = 3.0 * np.exp(-t / 3.0)
    y_e = 4.0 * gain * np.exp(-t / 4.0)
    z_e = 2.0 * gain * np.exp(-t / 5.0)
    after = t >= SWITCH * DT
    y_e = y_e + after * 1.5 * gain * np.exp(-(t - SWITCH * DT) / 3.0) * np.sin(
        np.clip(t - SWITCH * DT, 0, None) * 0.5 + 0.3)
    segment = after.astype(float)
    u_F = 1.0 + 0.1 * np.exp(-t)
    psi = 0.1 * np.sin(0.2 * t)
    theta = 0.05 * np.cos(0.1 * t)
    u = 1.0 - 0.2 * np.exp(-t / 2.0)
    v = 0.1 * np.ones(N)
    w = 0.05 * np.ones(N)
    stern = 0.1 * np.sin(0.3 * t) + gain * 0.01 * (-1) ** np.arange(N)
    rudder = 0.2 * np.cos(0.2 * t)
    prop = 150.0 + 10 * np.sin(0.05 * t)
    X_tau = 10.0 * np.exp(-t / 10.0) - 2.0
    q_F = np.where(after, 0.0, 0.05)
    return dict(t=t, x_e=x_e, y_e=y_e, z_e=z_e, segment=segment, u_F=u_F, psi=psi,
                theta=theta, u=u, v=v, w=w, stern=stern, rudder=rudder, prop=prop,
                X_tau=X_tau, q_F=q_F, name=name, u_rd=np.ones(N),
                alpha=-np.arctan(w / u), beta=np.arctan(v / u),
                alpha_hat=-np.arctan(w / u) + 0.01 * gain, beta_hat=np.arctan(v / u))


def write_bag(bag_dir, run, storage=StoragePlugin.MCAP, repeat_first=True):
    """Write the synthetic run as a rosbag2 of the graph's topics; returns the folder."""
    ns_prefix = interfaces.NAMESPACE + '/'
    T = TS.types
    with Writer(bag_dir, version=9, storage_plugin=storage) as writer:
        conns = {}

        def conn(topic):
            if topic.name not in conns:
                conns[topic.name] = writer.add_connection(
                    ns_prefix + topic.name, topic.type, typestore=TS)
            return conns[topic.name]

        def put(topic, ns, msg):
            writer.write(conn(topic), ns, TS.serialize_cdr(msg, topic.type))

        scenario = {'/**/runner': {'ros__parameters': {'name': run['name']}},
                    'guidance': {'ros__parameters': {'u_rd': 1.0}},
                    '/**': {'ros__parameters': {'control_period': DT}}}
        put(interfaces.SCENARIO, 1, T['std_msgs/msg/String'](data=yaml.safe_dump(scenario)))
        poses = [T['geometry_msgs/msg/PoseStamped'](
            header=_header(0, frames.WORLD_FRAME),
            pose=T['geometry_msgs/msg/Pose'](
                position=T['geometry_msgs/msg/Point'](x=float(i), y=float(-20 + i), z=5.0),
                orientation=T['geometry_msgs/msg/Quaternion'](x=0.0, y=0.0, z=0.0, w=1.0)))
            for i in range(50)]
        put(interfaces.PATH, 2, T['nav_msgs/msg/Path'](header=_header(0, frames.WORLD_FRAME),
                                                       poses=poses))
        order = [0, 0] if repeat_first else [0]
        order += list(range(1, N))
        for k in order:
            ns = int(round(run['t'][k] * 1e9))
            log = ns + 10 + len(conns)
            status = [k, 2.0 if k > 100 else 0.0, 20.0, 0.0, 0.0]
            put(interfaces.PLANT_STATUS, log, _joint_state(
                ns, interfaces.PLANT_STATUS_FIELDS, status, [0] * len(status)))
            put(interfaces.TRUE_STATE, log, _joint_state(
                ns, ('alpha', 'beta'), [run['alpha'][k], run['beta'][k]], [0, 0]))
            put(interfaces.ACTUATOR_STATE, log, _joint_state(
                ns, interfaces.ACTUATOR_JOINTS, [0.0, run['stern'][k], run['rudder'][k]],
                [run['prop'][k], 0.0, 0.0]))
            put(interfaces.WATER_VELOCITY, log, T['geometry_msgs/msg/TwistStamped'](
                header=_header(ns, frames.BODY_FRAME),
                twist=T['geometry_msgs/msg/Twist'](linear=_vector3(run['u'][k] - 0.2, 0.0, 0.0),
                                                   angular=_vector3(0.0, 0.01, 0.02))))
            put(interfaces.ODOMETRY, log + 1, _odometry(
                ns, (k * 0.1, 0.0, 5.0), (0.0, run['theta'][k], run['psi'][k]),
                (run['u'][k], run['v'][k], run['w'][k]), (0.0, 0.01, 0.02),
                frames.WORLD_FRAME, frames.BODY_FRAME))
            values = [run['x_e'][k], run['y_e'][k], run['z_e'][k], 0.01, 0.02, 0.1 * k, 0.0,
                      run['u_F'][k], run['segment'][k], 100.0]
            put(interfaces.PATH_ERRORS, log + 2, _joint_state(
                ns, interfaces.PATH_ERROR_FIELDS, values, [0.0] * len(values)))
            put(interfaces.TARGET, log + 2, _odometry(
                ns, (1.0, 2.0, 3.0), (0.0, 0.1, 0.2), (run['u_F'][k], 0, 0),
                (0.0, run['q_F'][k], 0.0), frames.WORLD_FRAME, frames.PATH_FRAME))
            ref = [0.0] * len(interfaces.REFERENCE_FIELDS)
            ref[0] = run['u_rd'][k]
            put(interfaces.REFERENCE, log + 3, _joint_state(
                ns, interfaces.REFERENCE_FIELDS, ref, [0.0] * len(ref)))
            put(interfaces.GUIDANCE_INTERNALS, log + 3, _joint_state(
                ns, ('alpha_hat', 'beta_hat'), [run['alpha_hat'][k], run['beta_hat'][k]],
                [0.0, 0.0]))
            put(interfaces.AUTOPILOT_INTERNALS, log + 4, _joint_state(
                ns, ('u_re', 'r_d', 'r_e', 'q_d', 'q_e'), [0.0, 0.02, 0.0, 0.01, 0.0],
                [0.0] * 5))
            put(interfaces.WRENCH_CMD, log + 4, T['geometry_msgs/msg/WrenchStamped'](
                header=_header(ns, frames.BODY_FRAME),
                wrench=T['geometry_msgs/msg/Wrench'](force=_vector3(run['X_tau'][k], 0, 0),
                                                     torque=_vector3(0, 1.0, 2.0))))
            put(interfaces.ACTUATOR_CMD, log + 4, _joint_state(
                ns, interfaces.ACTUATOR_JOINTS, [0.0, run['stern'][k], run['rudder'][k]],
                [run['prop'][k], 0.0, 0.0]))
            put(interfaces.TRUE_CURRENT, log, T['geometry_msgs/msg/Vector3Stamped'](
                header=_header(ns, frames.WORLD_FRAME), vector=_vector3(0.2, 0.2, 0.0)))
    return bag_dir


@pytest.fixture(scope='module')
def bags(tmp_path_factory):
    root = tmp_path_factory.mktemp('bags')
    a, b = synthetic_run(1.0, 'method1'), synthetic_run(2.0, 'method2')
    return {'a': (write_bag(root / 'method1' / 'bag', a), a),
            'b': (write_bag(root / 'method2' / 'bag', b), b), 'root': root}


def test_reader_round_trips_values(bags):
    bag_dir, truth = bags['a']
    assert any(p.suffix == '.mcap' for p in bag_dir.iterdir())
    run = read_run(bag_dir)
    assert run.name == 'method1'
    assert run.problems == []
    errors = run.get('path/errors')
    assert len(errors) == N                       # the repeated t_0 sample counted once
    np.testing.assert_allclose(errors.t, truth['t'], atol=1e-9)
    for f in ('x_e', 'y_e', 'z_e', 'segment', 'u_F'):
        np.testing.assert_array_equal(errors[f], truth[f])
    odom = run.get('odometry')
    np.testing.assert_allclose(odom['psi'], truth['psi'], atol=1e-12)
    np.testing.assert_allclose(odom['theta'], truth['theta'], atol=1e-12)
    np.testing.assert_array_equal(odom['v'], truth['v'])
    act = run.get('actuator_state')
    np.testing.assert_array_equal(act['propeller'], truth['prop'])
    np.testing.assert_array_equal(act['stern_plane'], truth['stern'])
    np.testing.assert_array_equal(run.get('wrench_cmd')['X_tau'], truth['X_tau'])
    np.testing.assert_array_equal(run.get('target')['q_F'], truth['q_F'])
    np.testing.assert_allclose(run.get('water_velocity')['u_r'], truth['u'] - 0.2)
    assert run.get('truth/current')['v_x'][0] == 0.2
    assert run.get('guidance/internals')['alpha_hat'][5] == truth['alpha_hat'][5]
    assert run.get('plant/status')['missed_deadlines'][-1] == 2.0
    assert run.path_points.shape == (50, 3) and run.path_points[3, 1] == -17.0
    assert run.parameter('guidance', 'u_rd') == 1.0
    assert run.parameter('guidance', 'control_period') == DT   # from /**


def test_reader_reads_sqlite3_bags_too(tmp_path):
    truth = synthetic_run()
    bag = write_bag(tmp_path / 'sq', truth, storage=StoragePlugin.SQLITE3)
    run = read_run(bag)
    assert run.problems == []
    np.testing.assert_array_equal(run.get('path/errors')['z_e'], truth['z_e'])


def test_metrics_from_the_bag_match_the_arrays(bags):
    bag_dir, truth = bags['a']
    m = compute_metrics(read_run(bag_dir))
    assert m.rms_y_e_m == pytest.approx(math.sqrt(np.mean(truth['y_e'] ** 2)), rel=1e-12)
    assert m.max_z_e_m == pytest.approx(2.0)
    assert m.switches_count == 1 and m.switches[0]['t_s'] == pytest.approx(30.0)
    assert m.missed_deadlines == 2.0
    assert [d['segment'] for d in m.line_segments] == [1]   # segment 0 has q_F = 0.05
    assert m.alpha_hat_error_rms_rad == pytest.approx(0.01, rel=1e-9)
    conv = truth['t'] >= m.t_converge_s
    assert 5.0 < m.t_converge_s < 30.0
    # u_r = u - 0.2 with u -> 1, u_rd = 1: about -0.2 after convergence.
    assert m.speed_error_mean_mps == pytest.approx(np.mean(truth['u'][conv] - 1.2), rel=1e-9)
    assert -0.201 < m.speed_error_mean_mps < -0.2
    sog = np.sqrt(truth['u'] ** 2 + truth['v'] ** 2 + truth['w'] ** 2)
    assert m.target_speed_error_rms_mps == pytest.approx(
        math.sqrt(np.mean((truth['u_F'] - sog)[conv] ** 2)), rel=1e-9)


def test_compare_end_to_end(bags, tmp_path):
    out = tmp_path / 'cmp'
    report, metrics = compare([bags['a'][0], bags['b'][0]], out)
    text = open(report, encoding='utf-8').read()
    assert [m.name for m in metrics] == ['method1', 'method2']
    assert 'method1' in text and 'method2' in text
    # The numbers in the report are the computed ones.
    a, b = metrics
    assert format_value(a.rms_y_e_m) in text and format_value(b.rms_y_e_m) in text
    assert format_value(a.max_overshoot_y_m) in text
    assert a.rms_y_e_m < b.rms_y_e_m
    row = next(line for line in text.splitlines() if line.startswith('| RMS y_e, whole run'))
    assert row.endswith('| method1 |') and f'**{format_value(a.rms_y_e_m)}**' in row
    # The files are the figures drawn from these bags, and the report shows them.
    assert_run_figures(out / 'figures', [bags['a'][0], bags['b'][0]])
    for name, _kind in FIGURES:
        assert f'figures/{name}' in text
    data = json.loads((out / 'metrics.json').read_text())
    assert [r['name'] for r in data['runs']] == ['method1', 'method2']
    assert data['runs'][1]['rms_y_e_m'] == pytest.approx(b.rms_y_e_m)


def test_truncated_bag_reads_what_it_can(bags, tmp_path):
    src, truth = bags['a']
    bag = tmp_path / 'cut'
    shutil.copytree(src, bag)
    mcap = next(p for p in bag.iterdir() if p.suffix == '.mcap')
    data = mcap.read_bytes()
    mcap.write_bytes(data[:len(data) // 2])
    run = read_run(bag)
    assert run.problems and any('unreadable' in p for p in run.problems)
    assert 0 < run.messages_read < run.messages_expected
    errors = run.get('path/errors')
    assert 0 < len(errors) < N
    k = len(errors) - 1
    np.testing.assert_array_equal(errors['y_e'], truth['y_e'][:k + 1])
    # Cut inside the header: nothing is readable, a clear error.
    mcap.write_bytes(data[:12])
    with pytest.raises(BagError, match='no message could be read'):
        read_run(bag)


def test_bad_folders_fail_clearly(bags, tmp_path):
    with pytest.raises(BagError, match='no such folder'):
        read_run(tmp_path / 'nothing')
    empty = tmp_path / 'empty'
    empty.mkdir()
    with pytest.raises(BagError, match='no metadata.yaml'):
        read_run(empty)
    no_mcap = tmp_path / 'nomcap'
    shutil.copytree(bags['a'][0], no_mcap)
    for p in no_mcap.glob('*.mcap'):
        p.unlink()
    with pytest.raises(BagError, match='storage files missing'):
        read_run(no_mcap)
    (empty / 'metadata.yaml').write_text('just: [a, list]\n')
    with pytest.raises(BagError, match='rosbag2_bagfile_information'):
        read_run(empty)
    (empty / 'metadata.yaml').unlink()
    env = dict(os.environ)
    result = subprocess.run([sys.executable, '-m', 'auv_eval.compare', str(empty),
                             '--out', str(tmp_path / 'o')], capture_output=True, text=True,
                            env=env, timeout=60)
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and 'no metadata.yaml' in lines[0] and 'Traceback' not in result.stderr


def test_undecodable_messages_are_skipped_and_the_reading_goes_on(tmp_path):
    """Messages whose bytes are not their type, in the middle of a topic: each is
    skipped, every later message is read, and the problem names the topic, the count
    and the first reason."""
    bag = tmp_path / 'bad'
    with Writer(bag, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        topic = interfaces.PATH_ERRORS
        conn = writer.add_connection(interfaces.NAMESPACE + '/' + topic.name, topic.type,
                                     typestore=TS)
        for k in range(10):
            msg = _joint_state(k * 100_000_000, interfaces.PATH_ERROR_FIELDS,
                               [float(k)] * 10, [0.0] * 10)
            writer.write(conn, k * 100_000_000 + 1, TS.serialize_cdr(msg, topic.type))
            if k in (4, 6):
                writer.write(conn, k * 100_000_000 + 2, b'\x00\x01\x00\x00\xff')
    run = read_run(bag)
    assert run.messages_read == 12
    assert run.get('path/errors')['y_e'].tolist() == [float(k) for k in range(10)]
    assert list(run.skipped) == ['/auv/path/errors'] and run.skipped['/auv/path/errors'][0] == 2
    assert 'message 6:' in run.skipped['/auv/path/errors'][1]
    assert [p for p in run.problems if 'skipped' in p] == [
        f"/auv/path/errors: skipped 2 unreadable messages (first: "
        f"{run.skipped['/auv/path/errors'][1]})"]


def _rewrite_with_our_writer(src, dst, insert):
    """Copy the bag `src` message by message into `dst` with auv_bag.bag_writer (the
    project's writer), writing `insert(topic, log_ns)`'s (topic, data, log_ns) items after
    each message."""
    from rosbags.rosbag2 import Reader

    from auv_bag.bag_schema import QosProfile
    from auv_bag.bag_writer import BagWriter
    with Reader(src) as reader, BagWriter(str(dst)) as bag:
        for conn in reader.connections:
            bag.add_topic(conn.topic, conn.msgtype, [QosProfile()])
        for conn, log_ns, raw in reader.messages():
            bag.write_topic(conn.topic, bytes(raw), log_ns)
            for topic, data, at in insert(conn.topic, log_ns):
                bag.write_topic(topic, data, at)
    return dst


def test_compare_skips_a_joint_state_with_mismatched_arrays(bags, tmp_path):
    """A bag written by our writer with, in the middle, an actuator command whose arrays
    do not match its names (3 names, 2 positions: the plant rejects it): compare skips it,
    reads every message after it, reports the skip, and the metrics are those of the bag
    without it."""
    from sensor_msgs.msg import JointState

    from auv_bag.bag_writer import serialize
    from auv_common.ros_io import ns_to_stamp
    cmd_topic = interfaces.NAMESPACE + '/' + interfaces.ACTUATOR_CMD.name
    middle_ns = int(round(N // 2 * DT * 1e9))
    bad = JointState(name=list(interfaces.ACTUATOR_JOINTS), position=[0.0, 0.3],
                     velocity=[1500.0, 0.0, 0.0])
    bad.header.stamp = ns_to_stamp(middle_ns + 50_000_000)   # between two instants

    def insert(topic, log_ns):
        if topic == cmd_topic and middle_ns <= log_ns < middle_ns + 50_000_000:
            return [(cmd_topic, serialize(bad), log_ns)]
        return []

    clean = _rewrite_with_our_writer(bags['a'][0], tmp_path / 'clean', lambda t, n: [])
    dirty = _rewrite_with_our_writer(bags['a'][0], tmp_path / 'dirty', insert)
    ref, run = read_run(clean), read_run(dirty)
    assert run.messages_read == run.messages_expected == ref.messages_read + 1
    assert run.skipped == {cmd_topic: (1, run.skipped[cmd_topic][1])}
    assert '3 names but 2 positions' in run.skipped[cmd_topic][1]
    np.testing.assert_array_equal(run.get('actuator_cmd').stamp_ns,
                                  ref.get('actuator_cmd').stamp_ns)
    assert len(run.get('actuator_cmd')) == N
    report, (m,) = compare([dirty], tmp_path / 'cmp')
    _report, (m_ref,) = compare([clean], tmp_path / 'cmp_ref')
    got, want = (_json_safe(asdict(x)) for x in (m, m_ref))
    assert got.pop('bag_problems') == [p for p in run.problems] and \
        want.pop('bag_problems') == []
    assert got == want and got['stern_plane_cmd_tv_radps'] is not None
    text = open(report, encoding='utf-8').read()
    assert f'{cmd_topic}: skipped 1 unreadable message (first: message ' in text
    data = json.loads((tmp_path / 'cmp' / 'metrics.json').read_text())
    assert data['runs'][0]['skipped'][cmd_topic]['count'] == 1


def test_odometry_stamped_far_ahead_is_not_an_instant_of_the_run(bags, tmp_path):
    """Three odometry messages stamped t + 1e5 s in the middle of a bag (a second
    publisher's spoofed stamps; compare took the run for 100015 s long):
    the reader leaves them out by the nodes' rule (max_stamp_jump), says so, and every
    metric is that of the bag without them."""
    odo_topic = interfaces.NAMESPACE + '/' + interfaces.ODOMETRY.name
    middle_ns = int(round(N // 2 * DT * 1e9))
    ahead_ns = middle_ns + 100_000 * 1_000_000_000
    spoofed = TS.serialize_cdr(_odometry(ahead_ns, (1e4, 0.0, 5.0), (0.0, 0.0, 0.0),
                                         (1.0, 0.0, 0.0), (0.0, 0.0, 0.0),
                                         frames.WORLD_FRAME, frames.BODY_FRAME),
                               interfaces.ODOMETRY.type)

    def insert(topic, log_ns):
        if topic == odo_topic and middle_ns <= log_ns < middle_ns + 50_000_000:
            return [(odo_topic, spoofed, log_ns)] * 3
        return []

    clean = _rewrite_with_our_writer(bags['a'][0], tmp_path / 'clean', lambda t, n: [])
    dirty = _rewrite_with_our_writer(bags['a'][0], tmp_path / 'dirty', insert)
    ref, run = read_run(clean), read_run(dirty)
    assert run.messages_read == ref.messages_read + 3
    np.testing.assert_array_equal(run.get('odometry').stamp_ns, ref.get('odometry').stamp_ns)
    assert run.problems == [f'{odo_topic}: left out 3 messages stamped more than 1 s '
                            '(max_stamp_jump) ahead of the run (spoofed or broken stamps)']
    _report, (m,) = compare([dirty], tmp_path / 'cmp')
    _report, (m_ref,) = compare([clean], tmp_path / 'cmp_ref')
    got, want = (_json_safe(asdict(x)) for x in (m, m_ref))
    assert got.pop('bag_problems') == run.problems and want.pop('bag_problems') == []
    assert got == want and got['duration_s'] < 100.0
