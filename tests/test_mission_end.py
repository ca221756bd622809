"""The mission ends: once the virtual target reaches the path's end, the graph switches to
the configured end behaviour for good. `stop`: propeller stopped, fins neutral, the
vehicle coasts to rest near the end; `loiter`: it circles the end at its depth on the
loiter circle. In batch, and through the four nodes started by hand (no runner, the
plant not stopping at the path's end), a minute past the end."""

import math

import numpy as np
import pytest
import yaml
from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from auv_batch.batch import BatchRun
from auv_bringup.scenario import load_scenario
from auv_common import interfaces
from auv_common.ros_io import qos_for, read_completion, read_odometry, stamp_to_ns
from auv_path.loiter import loiter_path

END = np.array([60.0, 0.0, 5.0])
RADIUS = 20.0
BAND = 1.0        # m: the loiter's stated band about its circle
STOP_RANGE = 25.0  # m from the end, a minute after it (calm water: it coasts ~24 m)
AFTER = 60.0      # s past the end

# A 60 m line; the vehicle starts at rest at its start. Stop in calm water (in a current
# a stopped vehicle drifts with it: 0.28 m/s more); loiter in the paper's current.
CASES = {
    'stop': {'/**': {'mission.end_behaviour': 'stop'},
             'plant': {'current.velocity': [0.0, 0.0, 0.0]}},
    'loiter': {'/**': {'mission.end_behaviour': 'loiter', 'mission.loiter.radius': RADIUS,
                       'mission.loiter.speed': 1.0},
               'plant': {'current.velocity': [0.2, 0.2, 0.0]}},
}


def sections(case):
    tree = {'path': {'path.waypoints': [0.0, 0.0, 5.0, *END.tolist()],
                     'path.segment_types': ['line']},
            'plant': {'initial.eta': [0.0, 0.0, 5.0, 0.0, 0.0, 0.0],
                      'uncertainty.times': [0.0], 'uncertainty.multipliers': [1.0]},
            '/**': {}}
    for section, values in CASES[case].items():
        tree[section].update(values)
    return tree


def check_after_end(case, t, xyz, t_c):
    """The vehicle a minute past the end: within STOP_RANGE of it (stop), or on the loiter
    circle within BAND, at the end's depth (loiter)."""
    minute = (t > t_c) & (t <= t_c + AFTER)
    after = (t > t_c + 0.5 * AFTER) & (t <= t_c + AFTER)
    distance = np.linalg.norm(xyz - END, axis=1)
    assert t[-1] >= t_c + AFTER, 'the run did not last a minute past the end'
    if case == 'stop':
        assert distance[minute].max() < STOP_RANGE, distance[minute].max()
        # Nearly at rest by then: it moved less than 3 m in the minute's last 10 s.
        last = minute & (t >= t_c + AFTER - 10.0)
        assert np.linalg.norm(xyz[last][-1] - xyz[last][0]) < 3.0
    else:
        horizontal = np.linalg.norm(xyz[after, :2] - END[:2], axis=1)
        assert np.all(np.abs(horizontal - RADIUS) < BAND), \
            (horizontal.min(), horizontal.max())
        assert np.all(np.abs(xyz[after, 2] - END[2]) < BAND)
        assert distance[minute].max() < RADIUS + BAND


@pytest.mark.parametrize('case', sorted(CASES))
def test_batch_run_goes_on_with_the_end_behaviour(case):
    scenario = load_scenario(overrides={**sections(case), 'runner': {'duration': 140.0}})
    result = BatchRun(scenario, fast=True).run(stop_on_complete=False)
    assert result.status == 'duration'
    length = result.extra['target'][0, 4]
    t_c = result.t[np.argmax(result.s >= length - 1e-9)]
    check_after_end(case, result.t, result.eta[:, :3], t_c)
    commands = result.commands[result.t > t_c]
    if case == 'stop':
        assert np.all(commands == 0.0), 'not propeller stopped and fins neutral'
    else:
        assert commands[:, 0].min() > 10.0, 'the loiter was not driven'


def test_the_loiter_circle_is_entered_smoothly():
    path, loop_from = loiter_path(END, 0.3, RADIUS)
    entry = path.evaluate(0.0)
    assert np.allclose(entry.position, END) and entry.psi == pytest.approx(0.3)
    join = path.evaluate(loop_from)
    assert np.linalg.norm(join.position[:2] - END[:2]) == pytest.approx(RADIUS)
    before = path.evaluate(loop_from - 1e-9)
    assert join.psi == pytest.approx(before.psi, abs=1e-6)       # no tangent jump
    assert join.psi == pytest.approx(0.3 + math.pi)
    for s in np.linspace(loop_from, path.length, 40):
        p = path.evaluate(s)
        assert np.linalg.norm(p.position[:2] - END[:2]) == pytest.approx(RADIUS)
        assert p.position[2] == pytest.approx(END[2]) and p.theta == 0.0


@pytest.mark.parametrize('case', sorted(CASES))
def test_hand_started_graph_ends_its_mission(launcher, ros_node, tmp_path, case):
    """Plant, path, guidance and autopilot started as `ros2 run` starts them, with one
    parameter file; the plant steps on past the path's end (no stop_at_path_end)."""
    tree = sections(case)
    tree['plant']['duration'] = 200.0
    params = tmp_path / 'mission.yaml'
    params.write_text(yaml.safe_dump({('/**' if s == '/**' else f'/**/{s}'):
                                      {'ros__parameters': v} for s, v in tree.items()}))
    odometry, completion, states, diagnostics = [], [], [], []
    ns = interfaces.NAMESPACE + '/'
    ros_node.create_subscription(Odometry, ns + interfaces.ODOMETRY.name,
                                 lambda m: odometry.append(read_odometry(m)[0][:3].tolist()
                                                           + [stamp_to_ns(m.header.stamp)]),
                                 qos_for(interfaces.ODOMETRY))
    ros_node.create_subscription(JointState, ns + interfaces.PATH_COMPLETE.name,
                                 lambda m: completion.append((read_completion(m) or (None,))[0]),
                                 qos_for(interfaces.PATH_COMPLETE))
    ros_node.create_subscription(String, ns + interfaces.MISSION_STATE.name,
                                 lambda m: states.append(m.data),
                                 qos_for(interfaces.MISSION_STATE))
    ros_node.create_subscription(DiagnosticArray, interfaces.DIAGNOSTICS.name,
                                 lambda m: diagnostics.extend(
                                     s.message for s in m.status
                                     if s.name == 'auv_controller/autopilot'),
                                 qos_for(interfaces.DIAGNOSTICS))
    for package, executable in (('auv_controller', 'autopilot'), ('auv_guidance', 'guidance'),
                                ('auv_path', 'path')):
        launcher.start(package, executable, params_files=[params])
    # Before the end: 'following' (latched, so it reaches the test whenever it matches).
    assert ros_node.spin_until(lambda: states == ['following'], 60.0), states
    # The plant holds t_0 until the three nodes (and this test) listen to odometry.
    plant = launcher.start('auv_dynamics', 'plant', params_files=[params],
                           parameters={'start_subscribers': 4})
    assert ros_node.spin_until(lambda: any(c is not None for c in completion), 300.0), \
        f'the path did not complete: {plant.describe_exit()}'
    t_c = next(c for c in completion if c is not None)
    assert ros_node.spin_until(lambda: odometry and odometry[-1][3] > t_c + AFTER * 1e9,
                               300.0), 'the graph did not go on past the end'
    track = np.array(sorted({row[3]: row for row in odometry}.values(), key=lambda r: r[3]))
    check_after_end(case, track[:, 3] * 1e-9, track[:, :3], t_c * 1e-9)
    assert ros_node.spin_until(lambda: states and states[-1] == case, 30.0), states
    assert states.count(case) == 1
    assert any(text.startswith('mission complete') and f': {case} from' in text
               for text in diagnostics), diagnostics[-5:]
