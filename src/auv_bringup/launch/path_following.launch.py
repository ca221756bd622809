"""The path-following graph for ``ros2 launch auv_bringup path_following.launch.py``.

The same arguments (names, defaults, meaning), nodes, names, namespace, parameters and
ends as path_following.launch.xml beside it, which is the one the runner reads and which
says why each is there (tests/test_launch_py.py checks that the two agree, argument set
by argument set). Needs the launch and launch_ros packages of a ROS 2 Jazzy install.
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, GroupAction, Shutdown
from launch.conditions import IfCondition
from launch.substitutions import (EqualsSubstitution, IfElseSubstitution,
                                  LaunchConfiguration, PathJoinSubstitution)
from launch_ros.actions import Node, PushRosNamespace
from launch_ros.substitutions import FindPackageShare

ANSWERS = ['target', 'path/errors', 'guidance/reference', 'actuator_cmd', 'wrench_cmd']


def generate_launch_description():
    arg = LaunchConfiguration
    arguments = [DeclareLaunchArgument(name, default_value=default, description=text)
                 for name, default, text in (
        ('scenario', PathJoinSubstitution(
            [FindPackageShare('auv_bringup'), 'scenarios', 'paper_method1.yaml']),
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
        ('stop_at_end', EqualsSubstitution(arg('end'), 'stop'),
         "true: the simulation ends at the path's end (the plant holds that instant and "
         'exits, the launch ends, exit 0); false: it goes on until duration or Ctrl-C'),
        ('duration', '0', 'simulated s after which the plant stops and the launch ends '
                          '(exit 0); 0: no limit'),
    )]
    scenario = arg('scenario')
    # A switch given to nodes as a bool whether the argument is true/false or 1/0 (launch
    # reads a value with YAML: '1' would be an integer), as the .xml's $(if X true false).
    def switch(name):
        return IfElseSubstitution(arg(name), 'true', 'false')

    clock = {'use_sim_time': switch('use_sim_time')}
    end = {'mission.end_behaviour': arg('end')}
    # The nodes with answers subscribe to odometry once the recorder's subscriptions have
    # matched them (auv_common.answer_gate); '' without a recorder.
    gate = {'recorded_by': IfElseSubstitution(arg('record'), 'recorder', '')}

    def node(package, executable, parameters, condition=None, **more):
        return Node(package=package, executable=executable, name=executable, output='screen',
                    parameters=[scenario, *parameters], condition=condition,
                    on_exit=Shutdown(), **more)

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
            'graph_subscribers': IfElseSubstitution(
                arg('record'),
                IfElseSubstitution(arg('view'), IfElseSubstitution(arg('live'), '6', '5'),
                                   IfElseSubstitution(arg('live'), '5', '4')),
                IfElseSubstitution(arg('view'), IfElseSubstitution(arg('live'), '5', '4'),
                                   IfElseSubstitution(arg('live'), '4', '3'))),
            'stop_at_path_end': switch('stop_at_end'), 'duration': arg('duration'),
            'exit_at_end': True}], condition=IfCondition(arg('plant'))),
    ])
    return LaunchDescription([*arguments, graph])
