"""The path-following graph for ``ros2 launch auv_bringup path_following.launch.py``.

The same arguments (names, defaults, meaning), nodes, names, namespace, parameters and
ends as path_following.launch.xml beside it, which is the one the runner reads and which
says why each is there (tests/test_launch_py.py checks that the two agree, argument set
by argument set). Needs the launch and launch_ros packages of a ROS 2 Jazzy install.

Its end says more than the .xml's on_exit="shutdown" can (`Ends`): a node that exits 0
(the plant at the mission's end, each node after a Ctrl-C) ends the launch, exit 0; a
node that exits otherwise (a refused parameter: exit 2) ends it too, and once every
node has gone launch's last line names that node, its exit code and its own one-line
error, and ``ros2 launch`` exits 1 (launch's return code when an event handler raises:
launch_service.py, "Caught exception in launch").
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, GroupAction, RegisterEventHandler, Shutdown
from launch.conditions import IfCondition
from launch.event_handlers import OnProcessIO, OnProcessStart
from launch.substitutions import (EqualsSubstitution, IfElseSubstitution,
                                  LaunchConfiguration, PathJoinSubstitution)
from launch_ros.actions import Node, PushRosNamespace
from launch_ros.substitutions import FindPackageShare

ANSWERS = ['target', 'path/errors', 'guidance/reference', 'actuator_cmd', 'wrench_cmd']


class NodeFailed(RuntimeError):
    """A node of the graph exited with a code other than 0 (launch logs this error's text
    and returns 1)."""


class Ends:
    """How the launch ends. Every node's on_exit is `exited`: exit 0 -> Shutdown; any
    other code -> Shutdown too, remembered, and raised as NodeFailed when the last node
    started has exited (so it is launch's last line). A node's one-line error is the last
    line it wrote on stderr that begins '<executable>: ' (auv_common.graph_node.run_node's
    form); its log lines begin with '['."""

    def __init__(self):
        self.running = set()    # the nodes started (id of their action) not yet ended
        self.partial = {}       # executable -> stderr text after its last newline
        self.said = {}          # executable -> its last line '<executable>: ...'
        self.failure = None

    def started(self, event, context):
        self.running.add(id(event.action))

    def heard(self, executable, event):
        text = self.partial.get(executable, '') + event.text.decode('utf-8', 'replace')
        *lines, self.partial[executable] = text.split('\n')
        for line in lines:
            if line.startswith(f'{executable}: '):
                self.said[executable] = line.strip()

    def exited(self, executable, event, context):
        self.running.discard(id(event.action))
        if event.returncode != 0 and self.failure is None:
            said = self.said.get(executable)
            self.failure = (f'{event.process_name} exited with code {event.returncode}'
                            + (f': {said}' if said else ''))
        if self.failure is not None and not self.running:
            raise NodeFailed(self.failure)
        return [Shutdown(reason=self.failure or f'{event.process_name} ended')]


ARGUMENTS = (   # (name, default, description); the default of scenario is made below
    ('scenario', None,
     'parameter file of the run: a shipped scenario, installed resolved '
     '(share/auv_bringup/scenarios), or your own (resolved: python -m '
     'auv_bringup.scenario --resolve)'),
    ('namespace', 'auv', "namespace of the graph's nodes and topics"),
    ('use_sim_time', 'true', "true: the nodes follow /clock (the simulated plant's); "
                             'false: the wall clock (a real vehicle)'),
    ('plant', 'true', "start the simulated plant; false when a vehicle's driver "
                      'publishes odometry and water_velocity'),
    ('record', 'false', "record the graph's topics to an MCAP bag (recorder.output)"),
    ('recorder_prefix', '', "command prefix of the recorder, e.g. 'nice -n 10'"),
    ('view', 'false', 'start enu_view: odometry, path and markers in ENU/FLU (REP-103) '
                      'for RViz and Foxglove'),
    ('live', 'false', "start live_view: the graph's topics on a Foxglove WebSocket, "
                      'ws://127.0.0.1:8765 (live_view.host, live_view.port)'),
    ('end', 'stop', "the mission's end (mission.end_behaviour of every node): stop "
                    "(propeller stopped, fins neutral) or loiter (circle the path's end)"),
    ('stop_at_end', None,
     "true: the simulation ends at the path's end (the plant holds that instant and "
     'exits, the launch ends, exit 0); false: it goes on until duration or Ctrl-C'),
    ('duration', '0', 'simulated s after which the plant stops and the launch ends '
                      '(exit 0); 0: no limit'),
)


def arg(name):
    return LaunchConfiguration(name)


def switch(name):
    """A switch given to nodes as a bool whether the argument is true/false or 1/0 (launch
    reads a value with YAML: '1' would be an integer), as the .xml's $(if X true false)."""
    return IfElseSubstitution(arg(name), 'true', 'false')


def declared_arguments():
    """The launch arguments of ARGUMENTS, with the defaults that are substitutions."""
    made = {'scenario': PathJoinSubstitution(
                [FindPackageShare('auv_bringup'), 'scenarios', 'paper_method1.yaml']),
            'stop_at_end': EqualsSubstitution(arg('end'), 'stop')}
    return [DeclareLaunchArgument(name, default_value=made.get(name, default),
                                  description=text) for name, default, text in ARGUMENTS]


def plant_subscribers():
    """The odometry subscribers of the graph the arguments start, that the plant waits
    for: path, guidance, autopilot, and the recorder, enu_view and live_view if started."""
    return IfElseSubstitution(
        arg('record'),
        IfElseSubstitution(arg('view'), IfElseSubstitution(arg('live'), '6', '5'),
                           IfElseSubstitution(arg('live'), '5', '4')),
        IfElseSubstitution(arg('view'), IfElseSubstitution(arg('live'), '5', '4'),
                           IfElseSubstitution(arg('live'), '4', '3')))


def generate_launch_description():
    scenario = arg('scenario')
    clock = {'use_sim_time': switch('use_sim_time')}
    end = {'mission.end_behaviour': arg('end')}
    # The nodes with answers subscribe to odometry once the recorder's subscriptions have
    # matched them (auv_common.answer_gate); '' without a recorder.
    gate = {'recorded_by': IfElseSubstitution(arg('record'), 'recorder', '')}

    ends = Ends()
    listeners = []

    def node(package, executable, parameters, condition=None, **more):
        made = Node(package=package, executable=executable, name=executable, output='screen',
                    parameters=[scenario, *parameters], condition=condition,
                    on_exit=lambda event, context: ends.exited(executable, event, context),
                    **more)
        listeners.extend([
            RegisterEventHandler(OnProcessStart(target_action=made, on_start=ends.started)),
            RegisterEventHandler(OnProcessIO(
                target_action=made, on_stderr=lambda event: ends.heard(executable, event)))])
        return made

    graph = GroupAction([
        PushRosNamespace(arg('namespace')),
        node('auv_bag', 'recorder', [{
            **clock, 'scenario_file': scenario,
            # One text, read with YAML as the .xml's value is: a flow list that is never
            # empty and has no empty item ('[..., wrench_cmd, ]' without the view).
            # Not a list of lists: launch_ros reads each item with YAML on its own, and
            # an empty item is null, which no parameter can hold.
            'graph_answers': [f'[{", ".join(ANSWERS)}, ',
                              IfElseSubstitution(arg('view'), 'enu/odometry', ''), ']']}],
            condition=IfCondition(arg('record')), prefix=arg('recorder_prefix')),
        node('auv_controller', 'autopilot', [{**clock, **end, **gate}]),
        node('auv_guidance', 'guidance', [{**clock, **end, **gate}]),
        node('auv_path', 'path', [{**clock, **end, **gate}]),
        node('auv_bringup', 'enu_view', [{**clock, **gate}],
             condition=IfCondition(arg('view'))),
        node('auv_bringup', 'live_view', [clock], condition=IfCondition(arg('live'))),
        node('auv_dynamics', 'plant', [{
            'graph_subscribers': plant_subscribers(),
            'stop_at_path_end': switch('stop_at_end'), 'duration': arg('duration'),
            'exit_at_end': True}], condition=IfCondition(arg('plant'))),
    ])
    return LaunchDescription([*declared_arguments(), *listeners, graph])
