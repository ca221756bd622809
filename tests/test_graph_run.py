"""The paper's scenario through the whole graph (four node processes, the recorder, real
DDS, lockstep on sim time), read back from the bags with the independent `rosbags`
library: contents, the paper's claims for method 1, the batch runner's equivalence,
determinism, replay, and the control rate doubled."""

import glob
import math
import os
import sys

import numpy as np
import pytest
import yaml
from rosbags.rosbag2 import Reader

from auv_bag.bag_reader import read_run
from auv_batch.batch import run_batch
from auv_eval.compare import compare
from auv_eval.compute import compute_metrics
from auv_bringup.run import run_scenario
from auv_bringup.scenario import load_scenario
from auv_common import interfaces
from auv_common.params import config_dir
from domains import domain_for as domain
from figure_checks import assert_run_figures

SCENARIOS = os.path.join(config_dir(), 'scenarios')


@pytest.fixture(scope='module')
def paper(tmp_path_factory):
    """Both methods of the paper's scenario, run as `make run` runs them."""
    out = tmp_path_factory.mktemp('paper')
    results = {}
    for name in ('paper_method1.yaml', 'paper_method2.yaml'):
        scenario = load_scenario(os.path.join(SCENARIOS, name))
        result = run_scenario(scenario, out, domain('graph-' + name), progress=False)
        assert result.ok, f'{name}: {result.status}: {result.message}'
        # the runner's last line says where the vehicle is when the target completes
        assert result.vehicle_at_end is True and 'within the 3 m band' in result.message
        results[scenario.name] = result
    return results


@pytest.fixture(scope='module')
def metrics(paper):
    return {name: compute_metrics(read_run(r.bag_dir)) for name, r in paper.items()}


def test_bag_holds_every_topic_of_the_graph(paper):
    run = paper['method1']
    with Reader(run.bag_dir) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
    with open(os.path.join(run.bag_dir, 'metadata.yaml'), encoding='utf-8') as f:
        info = yaml.safe_load(f)['rosbag2_bagfile_information']
    assert info['storage_identifier'] == 'mcap' and info['compression_format'] in ('', None)
    ns = interfaces.NAMESPACE + '/'
    steps = run.steps
    per_step = [interfaces.ODOMETRY, interfaces.WATER_VELOCITY, interfaces.ACTUATOR_CMD,
                interfaces.ACTUATOR_STATE, interfaces.WRENCH_CMD, interfaces.TARGET,
                interfaces.PATH_ERRORS, interfaces.REFERENCE, interfaces.GUIDANCE_INTERNALS,
                interfaces.AUTOPILOT_INTERNALS, interfaces.TRUE_STATE, interfaces.TRUE_CURRENT]
    for topic in per_step:
        # One message per control instant (t_0 possibly re-sent during discovery).
        assert steps <= counts[ns + topic.name] <= steps + 40, topic.name
    assert steps <= counts['/clock'] <= steps + 40
    assert counts[ns + interfaces.PATH.name] == 1
    assert counts[ns + interfaces.SCENARIO.name] == 1
    assert counts[ns + interfaces.PATH_COMPLETE.name] >= 1
    # Bookkeeping at the diagnostics period (1 s): one per second, less what a depth-1
    # latched reader skips when the recorder lags (a loaded machine skipped 6 of 310, more
    # is possible: only the newest status counts): at least half.
    assert counts[ns + interfaces.PLANT_STATUS.name] >= steps // 20
    assert counts['/diagnostics'] >= steps // 20


def test_bag_describes_its_own_run(paper):
    data = read_run(paper['method2'].bag_dir)
    scenario = yaml.safe_load(data.scenario_text)
    assert scenario['/**/runner']['ros__parameters']['name'] == 'method2'
    assert scenario['/**/guidance']['ros__parameters']['law'] == 'classic_ilos'
    assert scenario['/**/autopilot']['ros__parameters']['law'] == 'pid'
    assert data.path_points.shape[0] > 100


def test_method1_shows_the_papers_claims(metrics):
    m1, m2 = metrics['method1'], metrics['method2']
    assert m1.path_fraction == pytest.approx(1.0)
    # Position errors converge on every straight segment (last half of each line).
    assert len(m1.line_segments) >= 3
    for seg in m1.line_segments:
        assert seg['y_max_m'] < 0.5 and seg['z_max_m'] < 0.5, seg
    assert m1.rms_y_e_conv_m < 0.6 and m1.rms_z_e_conv_m < 0.3
    # u_r -> u_rd = 1 m/s; the target's speed -> the speed over ground.
    assert abs(m1.speed_error_mean_mps) < 0.005 and m1.speed_error_rms_mps < 0.01
    assert abs(m1.target_speed_error_mean_mps) < 0.05
    # The estimates follow the true attack and sideslip angles.
    assert m1.alpha_hat_error_rms_rad < math.radians(5.0)
    assert m1.beta_hat_error_rms_rad < math.radians(6.0)
    # Smaller overshoot after segment switches than method 2, in both planes.
    assert m1.max_overshoot_y_m < m2.max_overshoot_y_m
    assert m1.max_overshoot_z_m < m2.max_overshoot_z_m
    assert m1.steady_y_mean_m < m2.steady_y_mean_m


def test_batch_runner_reproduces_the_graph(paper):
    """Same core code, same order, same message conversions: the same trajectory."""
    run = paper['method1']
    data = read_run(run.bag_dir)
    graph = data.get('odometry')
    batch = run_batch(load_scenario(os.path.join(run.run_dir, 'scenario.yaml')))
    assert batch.complete
    batch_ns = np.round(batch.t * 1e9).astype(np.int64)
    # The graph's path node completed at the batch's last instant, and the plant stopped
    # there (plant.stop_at_path_end): the graph's run ends where the batch's does (one
    # instant more only if path/complete reached the plant after the command it answers).
    errors = data.get('path/errors')
    done = errors.stamp_ns[errors['s'] >= errors['path_length'] - 1e-9]
    assert len(done) and done[0] == batch_ns[-1], (done[:1], batch_ns[-1])
    period_ns = int(round(batch.t[1] * 1e9))
    assert batch_ns[-1] <= graph.stamp_ns[-1] <= batch_ns[-1] + period_ns
    upto = graph.stamp_ns[graph.stamp_ns <= batch_ns[-1]]
    common, gi, bi = np.intersect1d(upto, batch_ns, return_indices=True)
    assert len(common) == len(upto) == len(batch_ns)
    gxyz = np.column_stack([graph['x'][gi], graph['y'][gi], graph['z'][gi]])
    error = np.abs(gxyz - batch.eta[bi, :3]).max()
    assert error < 1e-6, f'graph and batch positions differ by {error} m'


def test_compare_writes_report_and_figures(paper, tmp_path):
    report, runs = compare([paper['method1'].bag_dir, paper['method2'].bag_dir], tmp_path)
    text = open(report, encoding='utf-8').read()
    assert 'method1' in text and 'method2' in text
    assert_run_figures(tmp_path / 'figures', [paper['method1'].bag_dir,
                                              paper['method2'].bag_dir])


def short_scenario(tmp_path, name, duration=25.0):
    path = tmp_path / f'{name}.yaml'
    path.write_text(yaml.safe_dump({'runner': {'ros__parameters': {'name': name,
                                                                     'duration': duration}}}))
    return load_scenario(path)


def test_two_runs_give_the_same_messages(tmp_path):
    bags = []
    for i in range(2):
        result = run_scenario(short_scenario(tmp_path, 'det'), tmp_path / f'run{i}',
                              domain('determinism'), progress=False)
        assert result.ok, result.message
        bags.append(read_run(result.bag_dir))
        # A normal run logs no ERROR, its stop included (the processes have ended).
        logs = sorted(glob.glob(os.path.join(result.run_dir, 'logs', '*.log')))
        assert {os.path.basename(p)[:-4] for p in logs} >= {
            'plant', 'path', 'guidance', 'autopilot', 'recorder'}
        errors = [f'{os.path.basename(p)}: {line}' for p in logs
                  for line in open(p, encoding='utf-8', errors='replace') if '[ERROR]' in line]
        assert errors == [], errors
    for topic, fields in (('odometry', ('x', 'y', 'z', 'phi', 'theta', 'psi', 'u', 'q', 'r')),
                          ('actuator_cmd', ('propeller', 'stern_plane', 'rudder')),
                          ('guidance/internals', ('alpha_hat', 'beta_hat'))):
        a, b = bags[0].get(topic), bags[1].get(topic)
        assert len(a) == len(b) >= 250
        assert np.array_equal(a.stamp_ns, b.stamp_ns)
        for f in fields:
            # Stated tolerance: bit for bit (the graph is deterministic in lockstep).
            np.testing.assert_array_equal(a[f], b[f], err_msg=f'{topic}.{f}')


def test_replay_drives_guidance_and_autopilot_to_the_recorded_commands(tmp_path, launcher,
                                                                         ros_node):
    """A recorded vehicle run, played back onto a graph of guidance and autopilot alone
    (no plant, no path node), makes them compute the commands that were recorded."""
    from geometry_msgs.msg import WrenchStamped
    from auv_common.ros_io import qos_for, stamp_to_ns
    result = run_scenario(short_scenario(tmp_path, 'rec', 15.0), tmp_path, domain('replay-rec'),
                          progress=False)
    assert result.ok, result.message
    recorded = read_run(result.bag_dir).get('wrench_cmd')
    params = [os.path.join(result.run_dir, 'scenario.yaml')]
    launcher.start('auv_guidance', 'guidance', params_files=params)
    # The replay's /clock runs ahead of the references a busy guidance sends (at rate 3,
    # 2 s of simulated time is 0.7 s of wall): the reference timeout is taken out of this
    # comparison of commands (tests/test_faults_nodes.py tests it).
    autopilot = launcher.start('auv_controller', 'autopilot', params_files=params,
                               parameters={'safe.reference_timeout': 1000.0})
    replayed = {}
    topic = interfaces.NAMESPACE + '/' + interfaces.WRENCH_CMD.name
    probe = ros_node.create_subscription(
        WrenchStamped, topic,
        lambda m: replayed.setdefault(stamp_to_ns(m.header.stamp), m.wrench),
        qos_for(interfaces.WRENCH_CMD))
    # This test's subscription matched to the autopilot's publisher, and the replay plays
    # only once guidance and autopilot have matched everything it plays (its wait_for):
    # then every instant reaches both nodes and every command reaches the test.
    assert ros_node.spin_until(lambda: probe.get_publisher_count() > 0, 60.0), \
        autopilot.describe_exit()
    ns = interfaces.NAMESPACE + '/'
    wait_for = ['/clock:=2', f'{ns}{interfaces.ODOMETRY.name}:=2',
                f'{ns}{interfaces.WATER_VELOCITY.name}:=2', f'{ns}{interfaces.TARGET.name}:=1']
    replay = launcher.start_command('replay', [
        sys.executable, '-m', 'auv_bag.replay', result.bag_dir, '--rate', '3',
        '--topics', '/clock', '/auv/odometry', '/auv/water_velocity', '/auv/target',
        '--start-delay', '60', '--wait-for', *wait_for])
    assert ros_node.spin_until(lambda: replay.poll() is not None, 180.0)
    assert replay.poll() == 0, open(replay.log_path).read()[-2000:]
    ros_node.spin_until(lambda: len(replayed) >= len(recorded), 10.0)
    # Equal values late in the run also show that guidance and autopilot integrated from
    # the first instant (their adaptive states carry the whole history).
    stamps = [int(ns) for ns in recorded.stamp_ns]
    got_stamps = [ns for ns in stamps if ns in replayed]
    assert got_stamps == stamps, \
        f'{len(stamps) - len(got_stamps)} of {len(stamps)} instants not received: ' \
        f'{sorted(set(stamps) - set(got_stamps))[:10]}'
    for i, ns in enumerate(stamps):
        if ns not in replayed:
            continue
        w = replayed[ns]
        got = (w.force.x, w.torque.y, w.torque.z)
        want = (recorded['X_tau'][i], recorded['M_tau'][i], recorded['N_tau'][i])
        assert np.allclose(got, want, rtol=0, atol=1e-9), (ns, got, want)


def test_results_hold_with_the_control_rate_doubled():
    """The default control period (0.1 s) against 0.05 s, batch runs of the paper."""
    base = run_batch(load_scenario(os.path.join(SCENARIOS, 'paper_method1.yaml')))
    fast = run_batch(load_scenario(os.path.join(SCENARIOS, 'paper_method1.yaml'),
                                   overrides={'/**': {'control_period': 0.05},
                                              'plant': {'integration_step': 0.01}}))
    assert base.complete and fast.complete
    for r in (base, fast):
        after = r.t > 150.0
        r.rms_y = float(np.sqrt(np.mean(r.errors[after, 1] ** 2)))
        r.rms_z = float(np.sqrt(np.mean(r.errors[after, 2] ** 2)))
        assert r.rms_y < 0.6 and r.rms_z < 0.3
    assert abs(fast.rms_y - base.rms_y) < 0.25 * base.rms_y + 0.05
    assert abs(fast.rms_z - base.rms_z) < 0.25 * base.rms_z + 0.05
    assert abs(fast.t[-1] - base.t[-1]) < 5.0
