"""Lockstep does not depend on the load (docs/lockstep.md): a node descheduled
for 2.5 s of wall time mid-run changes nothing (the run is complete, no deadline missed,
no instant held up, and it ends where the batch runner ends, on the same trajectory); a
node stopped for longer than the bound (runner.stall_timeout, the plant's step_timeout)
is named, by the runner and by a plant started by hand; who_holds names the culprit."""

import os
import re
import signal

import numpy as np
import yaml
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus

from auv_bringup import verdict
from auv_common import interfaces, liveness
from auv_common.liveness import NodeView
from auv_common.ros_io import qos_for
from domains import domain_for
from test_stamps_verdict import WITH_SABOTEUR, finish, run, run_paused, saboteur

# The plant's held-up report: 'no command for t = T s for W s (step_timeout): ...'
INSTANT = re.compile(r'no command for t = ([0-9.]+) s ')
WAITED = re.compile(r' s for ([0-9.]+) s \(step_timeout\)')

S = 1_000_000_000
LINE = {'path': {'waypoints': [0.0, 0.0, 5.0, 40.0, 0.0, 5.0], 'segment_types': ['line']}}


# --- The pure part ---
def test_who_holds_names_the_first_node_behind_and_the_stopped_ones():
    t = 12 * S // 10
    views = {'path': NodeView(t, 0.3), 'guidance': NodeView(t - S // 10, 21.0),
             'autopilot': NodeView(t - S // 10, 0.5)}
    text = liveness.who_holds(t, views, 3.0)
    assert text == ('guidance has not answered t = 1.200 s (its last instant 1.100 s; no '
                    'status from it for 21.0 s)'), text
    # Alive but waiting (its status fresh): still the first one behind, said so.
    views['guidance'] = NodeView(t - S // 10, 0.2)
    assert 'guidance has not answered' in liveness.who_holds(t, views, 3.0)
    assert 'it reports, waiting for its inputs' in liveness.who_holds(t, views, 3.0)
    # A stopped process or a node gone is named before anyone merely behind it.
    views['autopilot'] = NodeView(t - S // 10, 0.5, process='stopped (SIGSTOP)')
    assert liveness.who_holds(t, views, 3.0) == 'autopilot is stopped (SIGSTOP)'
    views['path'] = NodeView(t, 0.3, gone='is not in the ROS graph')
    assert liveness.who_holds(t, views, 3.0, {'recorder': 'a zombie'}) == (
        'recorder is a zombie; path is not in the ROS graph; autopilot is stopped (SIGSTOP)')
    every = {n: NodeView(t, 0.1) for n in liveness.CHAIN}
    assert 'every node has answered' in liveness.who_holds(t, every, 3.0)
    assert liveness.last_instant_ns({'last_instant_s': '1.200'}) == t
    assert liveness.last_instant_ns({'last_instant_s': 'none'}) is None


# --- The runner's graph ---
def short_line_run(tmp_path, name, runner=None):
    from auv_bringup.scenario import load_scenario
    sections = {'runner': {'ros__parameters': {'name': name, 'duration': 200.0,
                                                **(runner or {})}},
                'plant': {'ros__parameters': dict(WITH_SABOTEUR)},
                'path': {'ros__parameters': LINE}}
    file = tmp_path / f'{name}.yaml'
    file.write_text(yaml.safe_dump(sections))
    return load_scenario(file)


def test_a_guidance_descheduled_for_2_5_s_changes_nothing(tmp_path):
    result, line = run_paused(tmp_path, short_line_run(tmp_path, 'paused'),
                              domain_for('lockstep-sigstop'), 'guidance', 5.0, 2.5)
    assert (result.status, result.exit_code) == ('complete', 0), line
    assert_batch_trajectory(result)
    assert judge_bag_code(result.bag_dir) == 0


def assert_batch_trajectory(result):
    """The batch runner's run of the run's own scenario: the same end instant and the
    same positions at every instant (to 1e-6 m)."""
    from auv_bag.bag_reader import read_run
    from auv_batch.batch import run_batch
    from auv_bringup.scenario import load_scenario
    batch = run_batch(load_scenario(os.path.join(result.run_dir, 'scenario.yaml')))
    assert batch.complete
    end_ns = int(round(batch.t[-1] * 1e9))
    assert int(round(result.sim_time * 1e9)) == end_ns, (result.sim_time, batch.t[-1])
    graph = read_run(result.bag_dir).get('odometry')
    assert graph.stamp_ns[-1] == end_ns
    common, gi, bi = np.intersect1d(graph.stamp_ns, np.round(batch.t * 1e9).astype(np.int64),
                                    return_indices=True)
    assert len(common) == len(batch.t)
    xyz = np.column_stack([graph['x'][gi], graph['y'][gi], graph['z'][gi]])
    assert np.abs(xyz - batch.eta[bi, :3]).max() < 1e-6


def judge_bag_code(bag_dir):
    from test_stamps_verdict import judge_bag
    code, text = judge_bag(bag_dir)
    assert code in (0, verdict.DEGRADED_EXIT), text
    return code


def test_a_node_stopped_beyond_the_bound_fails_the_run_naming_it(tmp_path):
    domain = domain_for('lockstep-stall')
    bound = 4.0
    scenario = short_line_run(tmp_path, 'stopped', runner={'stall_timeout': bound})
    run_dir = str(tmp_path / 'out' / 'stopped')
    pause = saboteur(domain, 'pause', '--after', '3.0', '--seconds', str(3 * bound),
                     '--marker', run_dir, '--node', 'autopilot')
    result, line = run(scenario, tmp_path, domain)
    print(finish(pause, timeout=120.0))
    assert (result.status, result.exit_code) == ('stalled', 1), line
    assert f'no step for {bound} s' in result.message, result.message
    assert 'autopilot is stopped (process state T' in result.message, result.message


# --- A plant started by hand ---
def test_a_plant_by_hand_names_a_lost_guidance_and_waits(launcher, ros_node, tmp_path):
    """Path, guidance, autopilot and the plant by hand (step_timeout 6 s: longer than an
    instant takes on a loaded machine, and than the path's status period); the guidance
    killed mid-run: the autopilot does not go safe (simulated time stands still, nothing
    is missing), the plant does not advance, and after step_timeout it reports the instant
    held up, ERROR, naming the guidance."""
    from test_reference_timeout import NODES, NS
    params = tmp_path / 'graph.yaml'
    params.write_text(yaml.safe_dump({
        '/**/path': {'ros__parameters': {'path.waypoints': LINE['path']['waypoints'],
                                         'path.segment_types': ['line']}},
        '/**/plant': {'ros__parameters': {'initial.eta': [0.0, 0.0, 5.0, 0.0, 0.0, 0.0],
                                          'start_subscribers': 4, 'step_timeout': 6.0}},
        '/**/autopilot': {'ros__parameters': {'safe.reference_timeout': 0.5}}}))
    statuses, stamps = {}, []
    from nav_msgs.msg import Odometry
    from auv_common.ros_io import stamp_to_ns
    ros_node.create_subscription(Odometry, NS + interfaces.ODOMETRY.name,
                                 lambda m: stamps.append(stamp_to_ns(m.header.stamp)),
                                 qos_for(interfaces.ODOMETRY))
    ros_node.create_subscription(
        DiagnosticArray, interfaces.DIAGNOSTICS.name,
        lambda m: [statuses.setdefault(s.name, []).append(s) for s in m.status],
        qos_for(interfaces.DIAGNOSTICS))
    procs = {exe: launcher.start(pkg, exe, params_files=[params]) for pkg, exe in NODES}
    assert ros_node.spin_until(lambda: all(liveness.STATUS_NAMES[n] in statuses
                                           for n in liveness.CHAIN), 60.0)
    procs['plant'] = launcher.start('auv_dynamics', 'plant', params_files=[params])
    assert ros_node.spin_until(lambda: stamps and max(stamps) > 2 * S, 120.0), \
        procs['plant'].describe_exit()
    os.killpg(procs['guidance'].popen.pid, signal.SIGKILL)
    plant_name = 'auv_dynamics/plant'

    def held_up():
        return [s for s in statuses.get(plant_name, []) if s.level == DiagnosticStatus.ERROR]
    assert ros_node.spin_until(held_up, 60.0), [s.message for s in statuses[plant_name][-3:]]
    report = held_up()[0]
    assert 'no command for t = ' in report.message and 'guidance' in report.message, \
        report.message
    assert 'path has not answered' not in report.message
    # Held at that instant: no step, no safe state. The plant's reports keep coming while
    # it waits: once one says it has waited 3 s longer, no odometry beyond it has come.
    held = round(float(INSTANT.search(report.message).group(1)) * 1e9)
    since = float(WAITED.search(report.message).group(1))
    assert ros_node.spin_until(lambda: float(WAITED.search(
        held_up()[-1].message).group(1)) >= since + 3.0, 60.0), held_up()[-1].message
    assert INSTANT.search(held_up()[-1].message).group(1) == INSTANT.search(
        report.message).group(1), held_up()[-1].message
    assert max(stamps) == held, (max(stamps), held)
    autopilot = statuses[liveness.STATUS_NAMES['autopilot']]
    assert not any(s.level == DiagnosticStatus.ERROR for s in autopilot), autopilot[-1].message
    values = {kv.key: kv.value for kv in held_up()[-1].values}
    assert values['hangs'] == '1' and values['missed_deadlines'] == '0', values
    for name in ('plant', 'path', 'autopilot'):
        assert procs[name].poll() is None, name


def test_a_flood_of_parameter_requests_does_not_starve_the_graph(tmp_path):
    """2000 SetParameters requests at once on the autopilot while the graph steps (its
    parameter services on): at most CHANGES_PER_SECOND a second are checked and applied,
    the rest refused at once as busy; the run is complete, nothing held up, and (the
    value set is the one in force) on the batch runner's trajectory."""
    from auv_common.graph_node import CHANGES_PER_SECOND
    domain = domain_for('lockstep-flood')
    scenario = short_line_run(tmp_path, 'flooded', runner={'parameter_services': True})
    flood = saboteur(domain, 'flood', '--after', '3.0', '--count', '2000', '--node',
                     'autopilot', '--param', 'basmc.k6', '--value', '1.0', '--timeout', '120')
    result, line = run(scenario, tmp_path, domain)
    out = finish(flood, timeout=180.0)
    print(out)
    plant = result.statuses[verdict.PLANT]
    assert (result.status, result.exit_code) == ('complete', 0), line
    assert (plant['missed_deadlines'], plant['hangs']) == ('0', '0'), plant
    sent, answered, applied, busy, other = map(int, re.search(
        r'flood: (\d+) sent, (\d+) answered: (\d+) applied, (\d+) busy, (\d+) refused', out)
        .groups())
    # Whatever the middleware delivered (its request queue keeps 1000) was answered, and
    # every answer is an applied change or a busy refusal; the changes applied are bounded.
    assert sent == 2000 and answered >= CHANGES_PER_SECOND and other == 0, out
    assert applied + busy == answered and busy > 0, out
    log = open(os.path.join(result.run_dir, 'logs', 'autopilot.log')).read()
    changes = log.count('parameters changed (basmc.k6')
    assert changes == applied, (changes, applied)
    assert f'refusing parameter changes beyond {CHANGES_PER_SECOND} a second' in log
    assert_batch_trajectory(result)
