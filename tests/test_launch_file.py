"""The launch description (share/auv_bringup/launch/path_following.launch.xml) as
auv_bringup.launch_xml reads it: what ros2 launch would start with each argument, and a
clear error for what it cannot use. The runner starts every graph test from this file."""

import os

import pytest

from auv_bringup.launch_xml import LaunchFileError, launch_file_path, read_launch_file
from auv_bringup.run import launch_arguments, stop_order, stop_stages
from auv_bringup.scenario import load_scenario
from auv_common import interfaces
from auv_common.params import config_dir


def test_defaults_start_the_simulated_graph_on_sim_time():
    nodes = read_launch_file(launch_file_path())
    assert [(n.package, n.executable, n.full_name) for n in nodes] == [
        ('auv_controller', 'autopilot', '/auv/autopilot'),
        ('auv_guidance', 'guidance', '/auv/guidance'),
        ('auv_path', 'path', '/auv/path'),
        ('auv_dynamics', 'plant', '/auv/plant')]
    # The shipped scenario as the build installs it, resolved (rcl reads it as it is).
    scenario = os.path.join(os.path.dirname(os.path.dirname(launch_file_path())),
                            'scenarios', 'paper_method1.yaml')
    for node in nodes:
        assert node.parameters[0] == ('file', scenario) and node.prefix == []
        # Every node's end ends the launch: the plant's at the mission's end, any other's
        # when it dies.
        assert node.on_exit == 'shutdown'
        # The plant keeps its own clock (use_sim_time false, config/plant.yaml); it holds
        # t_0 for the three other nodes, stops at the path's end and exits.
        extra = ([('values', {'graph_subscribers': 3, 'stop_at_path_end': True,
                              'duration': 0, 'exit_at_end': True})] if node.name == 'plant'
                 else [('values', {'use_sim_time': True, 'mission.end_behaviour': 'stop',
                                   'recorded_by': ''})])   # no recorder: no answer gate
        assert node.parameters[1:] == extra, node.name


def test_arguments_choose_the_nodes_their_namespace_and_clock(tmp_path):
    nodes = read_launch_file(launch_file_path(), {
        'scenario': str(tmp_path / 'vehicle.yaml'), 'namespace': 'fleet/auv2',
        'use_sim_time': 'false', 'plant': 'false', 'record': 'true', 'view': 'true',
        'live': 'true', 'recorder_prefix': 'nice -n 5'})
    assert [n.full_name for n in nodes] == ['/fleet/auv2/recorder', '/fleet/auv2/autopilot',
                                           '/fleet/auv2/guidance', '/fleet/auv2/path',
                                           '/fleet/auv2/enu_view', '/fleet/auv2/live_view']
    assert nodes[-1].parameters[1:] == [('values', {'use_sim_time': False})]
    recorder = nodes[0]
    assert recorder.prefix == ['nice', '-n', '5']
    assert recorder.parameters == [('file', str(tmp_path / 'vehicle.yaml')),
                                   ('values', {'use_sim_time': False,
                                               'scenario_file': str(tmp_path / 'vehicle.yaml'),
                                               'graph_answers': [
                                                   'target', 'path/errors', 'guidance/reference',
                                                   'actuator_cmd', 'wrench_cmd',
                                                   'enu/odometry']})]
    args = nodes[1].ros_arguments(lambda node, values: f'/tmp/{node.name}.yaml')
    assert args == ['--ros-args', '-r', '__node:=autopilot', '-r', '__ns:=/fleet/auv2',
                    '--params-file', str(tmp_path / 'vehicle.yaml'),
                    '--params-file', '/tmp/autopilot.yaml']


def test_the_runner_gives_the_file_its_run():
    scenario = load_scenario(os.path.join(config_dir(), 'scenarios', 'paper_method2.yaml'))
    args = launch_arguments(scenario, '/runs/x/scenario.yaml', record=True)
    assert args == {'scenario': '/runs/x/scenario.yaml', 'namespace': 'auv',
                    'use_sim_time': 'true', 'plant': 'true', 'record': 'true',
                    'recorder_prefix': '', 'view': 'false', 'live': 'false',
                    # runner.recorder_nice: 0
                    'end': 'stop', 'stop_at_end': 'true', 'duration': '350.0'}
    niced = load_scenario(os.path.join(config_dir(), 'scenarios', 'paper_method2.yaml'),
                          overrides={'runner': {'recorder_nice': 10}})
    assert launch_arguments(niced, '/x.yaml', record=True)['recorder_prefix'] == 'nice -n 10'
    names = [n.name for n in read_launch_file(launch_file_path(), args)]
    assert names == ['recorder', 'autopilot', 'guidance', 'path', 'plant']
    assert stop_order(names) == ['plant', 'path', 'guidance', 'autopilot', 'recorder']
    # Stopped together by stages: the plant first unless it has stopped advancing, the
    # recorder last (the autopilot's last safe command goes into the bag).
    assert stop_stages(names) == [['plant'], ['path', 'guidance', 'autopilot'], ['recorder']]
    assert stop_stages(names, plant_stopped=True) == [
        ['plant', 'path', 'guidance', 'autopilot'], ['recorder']]
    assert stop_stages(['path', 'plant']) == [['plant'], ['path']]


@pytest.mark.parametrize('record', ['true', 'false'])
@pytest.mark.parametrize('view', ['true', 'false'])
def test_the_file_gives_the_start_gates_its_own_graph(record, view):
    """The plant waits for every other node the file starts (each listens to odometry);
    the recorder for the answers (interfaces.ANSWERS) of each node the file starts; each
    node with answers, when the file records, for the recorder's subscriptions to them
    (recorded_by, auv_common.answer_gate) before it listens to odometry."""
    nodes = {n.name: n for n in read_launch_file(launch_file_path(),
                                                 {'record': record, 'view': view})}
    values = {name: {k: v for kind, group in n.parameters if kind == 'values'
                     for k, v in group.items()} for name, n in nodes.items()}
    assert values['plant']['graph_subscribers'] == len(nodes) - 1
    if record == 'true':
        assert sorted(values['recorder']['graph_answers']) == sorted(
            t.name for name in nodes for t in interfaces.ANSWERS.get(name, ()))
    gated = {name for name in nodes if 'recorded_by' in values[name]}
    assert gated == set(interfaces.ANSWERS) & set(nodes), gated
    for name in gated:
        assert values[name]['recorded_by'] == ('recorder' if record == 'true' else ''), name


@pytest.mark.parametrize('arguments,end,stops,duration', [
    ({}, 'stop', True, 0),
    ({'end': 'loiter'}, 'loiter', False, 0),
    ({'end': 'loiter', 'duration': '600'}, 'loiter', False, 600),
    ({'end': 'stop', 'stop_at_end': 'false', 'duration': '3000.0'}, 'stop', False, 3000.0),
])
def test_the_mission_end_arguments(arguments, end, stops, duration):
    nodes = {n.name: n for n in read_launch_file(launch_file_path(), arguments)}
    plant = nodes['plant'].parameters[-1][1]
    assert (plant['stop_at_path_end'], plant['duration'], plant['exit_at_end']) == (
        stops, duration, True)
    for name in ('path', 'guidance', 'autopilot'):
        assert nodes[name].parameters[-1][1]['mission.end_behaviour'] == end


def write(tmp_path, body):
    path = tmp_path / 'x.launch.xml'
    path.write_text(f'<launch>{body}</launch>')
    return path


@pytest.mark.parametrize('body,arguments,message', [
    ('<arg name="a" default="1"/>', {'b': '2'}, "unknown launch argument(s) ['b']"),
    ('<arg name="a"/>', {}, '<arg a>: no default and not given'),
    ('<node pkg="p" exec="e" if="maybe"/>', {}, "if='maybe': a condition must be true or false"),
    ('<node pkg="p" exec="e" respawn="true"/>', {}, "attribute(s) ['respawn'] not supported"),
    ('<include file="x"/>', {}, '<include>: element not supported here'),
    ('<node exec="e"/>', {}, "attribute 'pkg' is required"),
    ('<node pkg="$(var nope)" exec="e"/>', {}, '$(var nope): no such launch argument'),
    ('<node pkg="p" exec="e" name="$(eval 1)"/>', {}, 'substitution $(eval 1) not supported'),
    ('<node pkg="p" exec="e" on_exit="restart"/>', {}, "on_exit='restart': only \"shutdown\""),
    ('<node pkg="p" exec="e" name="$(if 1 a"/>', {}, 'no closing ")" where expected'),
    ('<node pkg="p" exec="e" name="$(if maybe a b)"/>', {}, "$(if)='maybe': a condition"),
    ('<node pkg="p" exec="e" name="$(if 1 \'a b)"/>', {}, "unterminated '"),
    ('<node pkg="p" exec="e"><param name="k" value="[1, 2"/></node>', {}, 'is not YAML'),
    ('<node pkg="p" exec="e"><env name="A" value="1"/></node>', {}, '<env>: element not supported'),
])
def test_what_the_reader_cannot_use_is_an_error_naming_it(tmp_path, body, arguments, message):
    path = write(tmp_path, body)
    with pytest.raises(LaunchFileError) as info:
        read_launch_file(path, arguments)
    assert str(path) in str(info.value) and message in str(info.value), str(info.value)


def test_substitutions_conditions_and_groups(tmp_path, monkeypatch):
    monkeypatch.setenv('AUV_TEST_DEPTH', '7')
    path = write(tmp_path, '''
        <arg name="on" default="True"/>
        <group if="$(var on)">
          <push-ros-namespace namespace="outer"/>
          <node pkg="p" exec="e" name="n1" namespace="inner">
            <param name="depth" value="$(env AUV_TEST_DEPTH)"/>
            <param name="where" value="$(find-pkg-share q)/x"/>
            <param from="/f.yaml"/>
            <param name="k" value="2.5"/>
            <remap from="a" to="b"/>
          </node>
        </group>
        <node pkg="p" exec="e" unless="$(var on)"/>
        <node pkg="p" exec="e2" name="n2" unless="0"/>''')
    nodes = read_launch_file(path, find_package_share=lambda pkg: f'/share/{pkg}')
    assert [n.on_exit for n in nodes] == ['', '']
    assert [n.full_name for n in nodes] == ['/outer/inner/n1', '/n2']
    assert nodes[0].parameters == [('values', {'depth': 7, 'where': '/share/q/x'}),
                                   ('file', '/f.yaml'), ('values', {'k': 2.5})]
    assert nodes[0].remaps == [('a', 'b')]


@pytest.mark.parametrize('text,value', [
    ('$(if $(var on) $(if $(var off) 5 4) 3)', '4'),
    ("[a$(if $(var on) ', b')$(if $(var off) ', c')]", '[a, b]'),
    ('$(if $(not-equals $(var name) stop) yes no)', 'yes'),
    ('$(equals $(var on) 1) $(equals 2.0 2) $(equals stop Stop)', 'true true false'),
    ('x$(var name)/$ y', 'xloiter/$ y'),
])
def test_nested_substitutions_as_launch_reads_them(tmp_path, text, value):
    escaped = text.replace('"', '&quot;')
    path = write(tmp_path, f'''<arg name="on" default="true"/><arg name="off" default="False"/>
        <arg name="name" default="loiter"/><node pkg="p" exec="e">'''
                 f'<param name="k" value="{escaped}"/></node>')
    node, = read_launch_file(path)
    assert node.parameters == [('values', {'k': yaml_value(value)})]


def yaml_value(text):
    import yaml
    return yaml.safe_load(text)
