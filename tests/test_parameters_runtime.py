"""Parameters of hand-started nodes (no runner): every shipped scenario and method file
given with --params-file configures each node exactly as the runner would; a dynamic
change through the SetParameters service is checked with the start-up rules and applied
from the next instant; a read-only one is refused with the reason; an integer for a
double is taken as the number; a wrong type at start is one line, exit code 2."""

import glob
import os
import subprocess
import sys

import pytest
import yaml
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import ParameterEvent
from rclpy.parameter import Parameter, parameter_value_to_python
from rclpy.parameter_client import AsyncParameterClient
from sensor_msgs.msg import JointState

from auv_bringup.scenario import load_scenario
from auv_common import interfaces
from auv_common.params import config_dir, node_defaults, vehicle_from_parameters
from auv_common.ros_io import (fill_odometry, ns_to_stamp, qos_for,
                               read_named_vector, read_odometry, seconds_to_ns, stamp_to_ns)
from auv_controller.autopilot import make_autopilot
from auv_controller.autopilot_node import PARAMETERS as AUTOPILOT_PARAMETERS
from auv_dynamics.plant_node import PARAMETERS as PLANT_PARAMETERS
from auv_guidance.guidance_node import PARAMETERS as GUIDANCE_PARAMETERS
from auv_path.path_node import PARAMETERS as PATH_PARAMETERS
from test_controller_node import PERIOD, autopilot_inputs, instant, send_instant
from test_guidance_node import guidance_inputs_publishers, send_guidance_instant
from test_runner_faults import end_runner

NODES = {'plant': ('auv_dynamics', PLANT_PARAMETERS),
         'path': ('auv_path', PATH_PARAMETERS),
         'guidance': ('auv_guidance', GUIDANCE_PARAMETERS),
         'autopilot': ('auv_controller', AUTOPILOT_PARAMETERS)}
SHIPPED = sorted(glob.glob(os.path.join(config_dir(), 'scenarios', '*.yaml'))
                 + glob.glob(os.path.join(config_dir(), 'methods', '*.yaml')))


class Parameters:
    """The parameter services of node `fqn`, through one client whose answers are known
    to arrive: a service is available once its request reader matched ours, but the
    answer needs the other direction matched too, so a first get is asked again until
    one is answered (a get changes nothing)."""

    def __init__(self, ros_node, fqn, timeout=30.0):
        self.ros_node, self.fqn = ros_node, fqn
        self.client = AsyncParameterClient(ros_node, fqn)
        assert ros_node.spin_until(self.client.services_are_ready, timeout), \
            f'{fqn}: no parameter services'
        for _ in range(int(timeout / 2.0)):
            future = self.client.get_parameters(['use_sim_time'])
            if ros_node.spin_until(future.done, 2.0):
                return
        raise AssertionError(f'{fqn}: the parameter services do not answer')

    def get(self, names, timeout=30.0):
        """{name: value} read through GetParameters."""
        future = self.client.get_parameters(list(names))
        assert self.ros_node.spin_until(future.done, timeout), f'{self.fqn}: no answer'
        values = [parameter_value_to_python(v) for v in future.result().values]
        return {n: (list(v) if not isinstance(v, (str, bool, int, float)) else v)
                for n, v in zip(names, values)}

    def set(self, name, value, timeout=30.0):
        """The SetParametersResult of setting one parameter through SetParameters."""
        future = self.client.set_parameters([Parameter(name, value=value)])
        assert self.ros_node.spin_until(future.done, timeout), f'{self.fqn}: no answer'
        return future.result().results[0]


def extends(path):
    return 'extends' in (yaml.safe_load(open(path, encoding='utf-8')) or {})


def installed_scenario(path):
    """The resolved file of shipped scenario `path` that the build installs
    (share/auv_bringup/scenarios/<name>.yaml)."""
    from ament_index_python.packages import get_package_share_directory
    return os.path.join(get_package_share_directory('auv_bringup'), 'scenarios',
                        os.path.basename(path))


def params_file_for_a_node(path, tmp_path):
    """What a user gives a hand-started node for shipped file `path`: the file itself, or
    for one that extends others (rcl does not know `extends`) its resolved file: for a
    scenario the installed one (share/auv_bringup/scenarios), for a method file the one
    the documented command writes, `python -m auv_bringup.scenario --resolve FILE -o
    resolved.yaml`."""
    if not extends(path):
        return path
    if os.path.basename(os.path.dirname(path)) == 'scenarios':
        return installed_scenario(path)
    resolved = tmp_path / f'resolved_{os.path.basename(path)}'
    subprocess.run([sys.executable, '-m', 'auv_bringup.scenario', '--resolve', path, '-o',
                    str(resolved)], check=True, capture_output=True, timeout=60)
    return str(resolved)


@pytest.mark.parametrize('path', SHIPPED, ids=os.path.basename)
def test_a_shipped_file_configures_each_hand_started_node_as_the_runner_does(
        launcher, ros_node, path, tmp_path):
    """`--params-file config/scenarios/X.yaml` alone (defaults from config/ otherwise;
    for a file that extends others, its resolved file): every parameter of every node
    reads back as the runner's resolved scenario has it."""
    scenario = load_scenario(path)
    tag = os.path.basename(path).split('.')[0].replace('-', '_')
    params_file = params_file_for_a_node(path, tmp_path)
    procs = {}
    for name, (package, _) in NODES.items():
        # Each node in its own namespace: they do not form a graph (nothing steps).
        procs[name] = launcher.start(package, name, name=f'{tag}_{name}',
                                     params_files=[params_file],
                                     remaps={'__ns': f'/{tag}_{name}'})
    for name, (_, parameters) in NODES.items():
        names = list(parameters) + ['use_sim_time']
        got = Parameters(ros_node, f'/{tag}_{name}/{name}').get(names)
        want = scenario.node(name)
        wrong = {n: (got[n], want[n]) for n in names if got[n] != want[n]}
        assert not wrong, f'{name}: read back vs resolved: {wrong}'
        assert procs[name].poll() is None, procs[name].describe_exit()


def test_each_shipped_scenario_is_installed_resolved():
    """share/auv_bringup/scenarios: one file per shipped scenario, without `extends`,
    holding what the scenario loader resolves for it (and the runner starts)."""
    scenarios = [p for p in SHIPPED if os.path.basename(os.path.dirname(p)) == 'scenarios']
    assert len(scenarios) == 16
    for path in scenarios:
        installed = installed_scenario(path)
        assert not extends(installed), installed
        assert load_scenario(installed).sections == load_scenario(path).sections, installed


def test_autopilot_parameters_change_at_run_time(launcher, ros_node):
    """Applied: a gain given as an integer, taken as the double, logged, on
    /parameter_events, and the next commands are the law's with the new gain. Refused:
    a gain the start-up rules refuse and a read-only parameter, each with its reason,
    and the commands after them bit-identical to an unchanged law's."""
    proc = launcher.start('auv_controller', 'autopilot', name='autopilot_dyn',
                          remaps={'__ns': '/dyn'})
    node = ros_node
    ns = '/dyn/'
    pubs = autopilot_inputs(node, ns)
    wrenches, events = [], []
    node.create_subscription(WrenchStamped, ns + interfaces.WRENCH_CMD.name, wrenches.append,
                             qos_for(interfaces.WRENCH_CMD))
    node.create_subscription(ParameterEvent, '/parameter_events',
                             lambda e: events.append(e) if e.node == '/dyn/autopilot' else None,
                             qos_for(interfaces.PARAMETER_EVENTS))
    assert node.spin_until(lambda: all(p.get_subscription_count() > 0 for p in pubs.values())
                           and node.count_publishers(ns + interfaces.WRENCH_CMD.name) > 0,
                           30.0), proc.describe_exit()
    params = node_defaults('autopilot')
    vehicle = vehicle_from_parameters(params)
    core = make_autopilot('basmc', params, vehicle)

    def step(k, dt):
        """Send instant k; the node's wrench and the core's command for it."""
        eta, nu, nu_r, ref = instant(k)
        stamp = ns_to_stamp(seconds_to_ns(k * PERIOD))

        def answer():
            return next((w for w in wrenches
                         if stamp_to_ns(w.header.stamp) == seconds_to_ns(k * PERIOD)), None)
        if k == 0:  # t_0 until the node answers (its writer then has matched our reader)
            assert node.until_answered(lambda: send_instant(pubs, 0), answer, period=5.0), \
                f'no command for 0: {proc.describe_exit()}'
        else:
            send_instant(pubs, k)
            assert node.spin_until(lambda: answer() is not None, 30.0), f'no command for {k}'
        w = answer()
        eta_read, _ = read_odometry(fill_odometry(Odometry(), stamp, eta, nu))
        want = core.step(ref, eta_read, nu_r, dt)
        return (w.wrench.force.x, w.wrench.torque.y, w.wrench.torque.z), \
            (want.X_tau, want.M_tau, want.N_tau)

    for k in range(3):
        got, want = step(k, 0.0 if k == 0 else PERIOD)
        assert got == want, (k, got, want)
    autopilot = Parameters(node, '/dyn/autopilot')
    # Refused by the start-up rules: nothing changes, the commands stay the law's.
    result = autopilot.set('basmc.k13', -1.0)
    assert not result.successful and 'basmc.k13 must be > 0' in result.reason, result.reason
    # Read-only, with the reason why.
    result = autopilot.set('law', 'pid')
    assert not result.successful and 'law is read-only' in result.reason \
        and 'chosen at start' in result.reason, result.reason
    result = autopilot.set('vehicle.X_uu', -2.0)
    assert not result.successful and 'read-only' in result.reason, result.reason
    got, want = step(3, PERIOD)
    assert got == want, 'a refused change moved the commands'
    assert autopilot.get(['basmc.k13', 'law']) == {'basmc.k13': 2.0,
                                                               'law': 'basmc'}
    # Applied: k6 (surge feedback) from 1.0 to the integer 3, taken as 3.0.
    result = autopilot.set('basmc.k6', 3)
    assert result.successful, result.reason
    assert autopilot.get(['basmc.k6']) == {'basmc.k6': 3.0}
    unchanged = make_autopilot('basmc', params, vehicle)
    for k in range(4):  # the same history, for the commands the node would have given
        unchanged.step(instant(k)[3], read_odometry(fill_odometry(
            Odometry(), ns_to_stamp(0), *instant(k)[:2]))[0], instant(k)[2],
            0.0 if k == 0 else PERIOD)
    retuned = make_autopilot('basmc', {**params, 'basmc.k6': 3.0}, vehicle)
    core.retune(retuned.gains, retuned.mapping)
    for k in (4, 5):
        got, want = step(k, PERIOD)
        eta, nu, nu_r, ref = instant(k)
        before = unchanged.step(ref, read_odometry(fill_odometry(
            Odometry(), ns_to_stamp(0), eta, nu))[0], nu_r, PERIOD)
        assert got == want, (k, got, want)
        assert abs(got[0] - before.X_tau) > 1e-6, 'the new k6 did not change the thrust'
    assert node.spin_until(lambda: any(
        p.name == 'basmc.k6' and p.value.double_value == 3.0
        for e in events for p in e.changed_parameters), 10.0), 'no parameter event'
    assert not any(p.name in ('basmc.k13', 'law') for e in events for p in e.changed_parameters)
    log = open(proc.log_path, encoding='utf-8').read()
    assert 'parameters changed (basmc.k6: 1.0 -> 3.0)' in log, log[-2000:]
    assert proc.poll() is None


def test_an_integer_for_a_double_at_start_is_the_number(launcher, ros_node):
    proc = launcher.start('auv_controller', 'autopilot', name='int_gain',
                          parameters={'basmc.k13': 2, 'safe.wrench': [0, 0, 1]},
                          remaps={'__ns': '/intgain'})
    got = Parameters(ros_node, '/intgain/autopilot').get(['basmc.k13', 'safe.wrench'])
    assert got == {'basmc.k13': 2.0, 'safe.wrench': [0.0, 0.0, 1.0]}
    assert all(isinstance(v, float) for v in [got['basmc.k13'], *got['safe.wrench']])
    assert proc.poll() is None


def test_a_file_that_extends_is_refused_by_a_node_in_one_line(launcher):
    """rcl cannot read `extends`: a node given such a file stops at start, exit code 2,
    one line that names the file (never configured from half of the scenario)."""
    path = next(p for p in SHIPPED if extends(p))
    proc = launcher.start('auv_guidance', 'guidance', name='extends_raw', params_files=[path])
    assert proc.popen.wait(30.0) == 2
    lines = [line for line in open(proc.log_path, encoding='utf-8').read().splitlines()
             if line.startswith('guidance: ')]
    assert len(lines) == 1 and lines[0].startswith('guidance: configuration error: ') \
        and f"Couldn't parse params file: '--params-file {path}'" in lines[0], lines


def test_a_wrong_type_at_start_is_one_line_and_exit_2(launcher):
    proc = launcher.start('auv_controller', 'autopilot', name='bad_type',
                          parameters={'basmc.k13': 'stiff'})
    assert proc.popen.wait(30.0) == 2
    text = open(proc.log_path, encoding='utf-8').read()
    assert 'autopilot: configuration error: autopilot: parameter basmc.k13: expected ' \
           "double, got string ('stiff')" in text, text
    assert 'Traceback' not in text, text


def test_guidance_and_path_gains_change_and_their_laws_stay(launcher, ros_node):
    """u_rd is dynamic (the next reference carries it), the law read-only; the path's
    target gains are dynamic, the path read-only."""
    guidance = launcher.start('auv_guidance', 'guidance', name='g_dyn', remaps={'__ns': '/gd'})
    path = launcher.start('auv_path', 'path', name='p_dyn', remaps={'__ns': '/pd'})
    g, p = Parameters(ros_node, '/gd/guidance'), Parameters(ros_node, '/pd/path')
    result = g.set('u_rd', 1.5)
    assert result.successful, result.reason
    result = g.set('improved.delta_psi', 0.0)
    assert not result.successful and 'improved.delta_psi must be > 0' in result.reason
    result = g.set('law', 'classic_ilos')
    assert not result.successful and 'law is read-only' in result.reason
    assert g.get(['u_rd', 'improved.delta_psi', 'law']) \
        == {'u_rd': 1.5, 'improved.delta_psi': 6.0, 'law': 'improved_ilos'}
    result = p.set('target.k2', 0.4)
    assert result.successful, result.reason
    result = p.set('target.k2', 0.0)
    assert not result.successful and 'target.k2 must be > 0' in result.reason
    result = p.set('path.fillet_radius', 5.0)
    assert not result.successful and 'the path is built at start' in result.reason
    result = p.set('use_sim_time', False)
    assert not result.successful and "the node's clock" in result.reason
    assert p.get(['target.k2']) == {'target.k2': 0.4}
    # The next reference carries the new u_rd.
    pubs = guidance_inputs_publishers(ros_node, '/gd/')
    references = []
    ros_node.create_subscription(JointState, '/gd/' + interfaces.REFERENCE.name,
                                 references.append, qos_for(interfaces.REFERENCE))
    assert ros_node.spin_until(lambda: all(p.get_subscription_count() > 0
                                           for p in pubs.values()), 30.0)
    # t_0 until the node answers (its publisher then reaches our subscription)
    assert ros_node.until_answered(lambda: send_guidance_instant(pubs, 0), lambda: references,
                                   period=5.0), 'no reference'
    values, _ = read_named_vector(references[-1], interfaces.REFERENCE_FIELDS)
    assert values[interfaces.REFERENCE_FIELDS.index('u_rd')] == 1.5
    assert guidance.poll() is None and path.poll() is None


def test_a_change_during_a_run_is_recorded_and_in_effect_from_the_next_instant(
        ros_node, domain_id, tmp_path):
    """A runner's graph with parameter services (runner.parameter_services): u_rd changed
    through the guidance's SetParameters mid-run is in the bag on /parameter_events, and
    the references recorded before it carry the old value, those after it the new."""
    import subprocess
    import sys
    import yaml
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore
    from auv_bringup.launcher import ros_environment
    scenario = tmp_path / 'tune.yaml'
    # To the path's end (~310 s): some 9 s of wall time at x30 after step 200.
    scenario.write_text(yaml.safe_dump({'/**/runner': {'ros__parameters': {
        'name': 'tune', 'duration': 350.0, 'parameter_services': True}}}))
    runner = subprocess.Popen(
        [sys.executable, '-m', 'auv_bringup.run', str(scenario), '--out', str(tmp_path),
         '--domain-id', str(domain_id)], env=ros_environment(domain_id, tmp_path / 'log'),
        stdout=open(tmp_path / 'runner.out', 'w'), stderr=subprocess.STDOUT,
        stdin=subprocess.DEVNULL)
    try:
        steps = []
        ros_node.create_subscription(JointState, '/auv/' + interfaces.PLANT_STATUS.name,
                                     lambda m: steps.append(m.position[0]),
                                     qos_for(interfaces.PLANT_STATUS))
        guidance = Parameters(ros_node, '/auv/guidance', timeout=60.0)
        assert ros_node.spin_until(lambda: steps and steps[-1] >= 200, 180.0), \
            'the run did not get going'
        result = guidance.set('u_rd', 1.3)
        assert result.successful, result.reason
        assert runner.wait(300.0) == 0, (tmp_path / 'runner.out').read_text()[-1500:]
    finally:
        end_runner(runner)
    store = get_typestore(Stores.ROS2_JAZZY)
    changes, references = [], []
    with Reader(tmp_path / 'tune' / 'bag') as reader:
        for connection, _, raw in reader.messages():
            if connection.topic == '/parameter_events':
                event = store.deserialize_cdr(raw, connection.msgtype)
                changes += [(event.stamp.sec * 10**9 + event.stamp.nanosec,
                             p.value.double_value) for p in event.changed_parameters
                            if event.node == '/auv/guidance' and p.name == 'u_rd']
            elif connection.topic == '/auv/guidance/reference':
                msg = store.deserialize_cdr(raw, connection.msgtype)
                references.append((msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec,
                                   dict(zip(msg.name, msg.position))['u_rd']))
    assert len(changes) == 1 and changes[0][1] == 1.3, changes
    changed_ns = changes[0][0]
    period_ns = 100_000_000
    before = {u for stamp, u in references if stamp < changed_ns}
    after = {u for stamp, u in references if stamp > changed_ns + period_ns}
    assert before == {1.0} and after == {1.3}, (before, after)


def test_a_renamed_node_keeps_its_defaults(launcher, ros_node):
    """-r __node:=... (a launch file's name=) changes the node's name, not its defaults."""
    proc = launcher.start('auv_controller', 'autopilot', name='renamed',
                          remaps={'__node': 'autopilot_b', '__ns': '/fleet'})
    got = Parameters(ros_node, '/fleet/autopilot_b').get(['law', 'basmc.k13', 'control_period'])
    assert got == {'law': 'basmc', 'basmc.k13': 2.0, 'control_period': 0.1}
    assert proc.poll() is None
