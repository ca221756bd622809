"""path_following.launch.py agrees with path_following.launch.xml (the file the runner
reads): the same arguments with the same defaults and descriptions, and for each set of
arguments the same nodes, names, namespace, parameters, prefix and end; and every
combination of its arguments gives every node parameters launch_ros accepts, of the
types the node declares, and every <param value> of the .xml is what launch_xml reads
from it; and how the launch ends: a node's refusal (exit 2) ends it with exit 1 and the
node's line last, the plant's end and a Ctrl-C with exit 0 (on a stand-in
LaunchService over scripted processes).

The launch and launch_ros packages are not wheels here (ROS2_ON_PYPI.md): the test gives
the Python file stand-ins of the classes it uses (tests/launch_stand_ins.py), which follow
Jazzy's launch and launch_ros source (their keywords, substitutions and parameter
normalization and evaluation) and call none of the project's code. The last tests hold
the stand-ins to the points of that source that a launch file can get wrong."""

import importlib.util
import functools
import itertools
import shlex
import sys
import types

import pytest

from auv_bringup.launch_xml import launch_file_path, read_launch_file
from auv_common.params import node_defaults

import launch_stand_ins as stand_ins


@pytest.fixture
def description(monkeypatch):
    """generate_launch_description() of the installed launch.py, on the stand-ins."""
    for name, members in stand_ins.MODULES.items():
        module = types.ModuleType(name)
        module.__dict__.update(members)
        monkeypatch.setitem(sys.modules, name, module)
    path = launch_file_path('path_following.launch.py')
    spec = importlib.util.spec_from_file_location('path_following_launch', path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.generate_launch_description()


def as_plain(value):
    """An evaluated parameter value as YAML reads it back (a sequence as a list)."""
    return list(value) if isinstance(value, tuple) else value


def started(description, given):
    """What the description starts with the arguments `given`, on the stand-ins
    (tests/launch_stand_ins.py: launch_ros's parameter semantics): the launch
    configurations and [(package, executable, full name, parameters, prefix, on_exit)]
    in launch_xml's form."""
    configurations, nodes = stand_ins.visit(description, given)
    out = []
    for node, full_name, parameters in nodes:
        parameters = [(kind, {k: as_plain(v) for k, v in content.items()})
                      if kind == 'values' else (kind, content)
                      for kind, content in parameters]
        prefix = [] if node.prefix is None else shlex.split(
            _text(configurations, node.prefix))
        on_exit = 'shutdown' if ends_the_launch(node) else ''
        out.append((node.package, node.executable, full_name, parameters, prefix, on_exit))
    return configurations, out


def ends_the_launch(node):
    """Whether the node's on_exit, for an exit 0, is a Shutdown (as the .xml's
    on_exit="shutdown"): the action itself, or what the callable returns."""
    if isinstance(node.on_exit, stand_ins.Shutdown):
        return True
    if not callable(node.on_exit):
        return False
    event = stand_ins.ProcessExited(returncode=0, action=node, name=f'{node.executable}-1',
                                    cmd=[node.executable], cwd=None, env=None, pid=1)
    actions = node.on_exit(event, stand_ins.Context())
    return [type(a) for a in actions] == [stand_ins.Shutdown]


def _text(configurations, substitutions):
    context = stand_ins.Context()
    context.launch_configurations.update(configurations)
    return stand_ins.text_of(context, substitutions)


def as_xml_reads(arguments):
    return [(n.package, n.executable, n.full_name, n.parameters, n.prefix, n.on_exit)
            for n in read_launch_file(launch_file_path(), arguments)]


def test_the_same_arguments_with_the_same_defaults_and_meaning(description):
    import xml.etree.ElementTree as ET
    xml_arguments = [(a.get('name'), a.get('description'))
                     for a in ET.parse(launch_file_path()).getroot().iter('arg')]
    py_arguments = [(a.name, a.description) for a in description.entities
                    if isinstance(a, stand_ins.DeclareLaunchArgument)]
    assert py_arguments == xml_arguments


@pytest.mark.parametrize('arguments', [
    {},
    {'record': 'true'},
    {'record': 'true', 'view': 'true', 'recorder_prefix': 'nice -n 10'},
    {'record': 'true', 'live': 'true'},
    {'plant': 'false', 'use_sim_time': 'false', 'namespace': 'fleet/auv2'},
    {'end': 'loiter', 'duration': '600.0'},
    {'end': 'stop', 'stop_at_end': 'false', 'duration': '3000.0', 'scenario': '/x/run.yaml'},
])
def test_the_same_graph_for_each_set_of_arguments(description, arguments):
    values, nodes = started(description, arguments)
    assert nodes == as_xml_reads(arguments)
    assert values['stop_at_end'] == read_stop_at_end(arguments)


def read_stop_at_end(arguments):
    plant = [n for n in read_launch_file(launch_file_path(), {**arguments, 'plant': 'true'})
             if n.name == 'plant'][0]
    return str(plant.parameters[-1][1]['stop_at_path_end']).lower()


ANSWERS = ['target', 'path/errors', 'guidance/reference', 'actuator_cmd', 'wrench_cmd']
SWITCHES = {'record': ('true', 'false'), 'view': ('true', 'false'), 'live': ('true', 'false'),
            'plant': ('true', 'false'), 'end': ('stop', 'loiter'),
            'use_sim_time': ('true', 'false', '1'), 'stop_at_end': (None, 'true', 'false', '0')}
EVERY_COMBINATION = [{k: v for k, v in zip(SWITCHES, values) if v is not None}
                     for values in itertools.product(*SWITCHES.values())]


@functools.lru_cache(maxsize=None)
def defaults_of(executable):
    return node_defaults(executable)


def declared_type_holds(value, default):
    """`value` (evaluated by launch_ros) is a value of the type of the node's default
    (config/): an integer for a double as the nodes take it (graph_node.as_declared_type),
    a sequence of one type for a list (of the default's item type when it has items)."""
    if isinstance(default, list):
        return (isinstance(value, tuple) and len(value) > 0
                and (not default or all(type(v) is type(default[0]) for v in value)))
    if isinstance(default, float):
        return type(value) in (int, float)
    return type(value) is type(default)


@pytest.mark.parametrize('arguments', EVERY_COMBINATION,
                         ids=lambda a: ','.join(f'{k}={v}' for k, v in a.items()))
def test_every_combination_gives_parameters_of_the_declared_types(description, arguments):
    _, nodes = stand_ins.visit(description, arguments)
    names = sorted(node.executable for node, _, _ in nodes)
    expected = sorted(['autopilot', 'guidance', 'path']
                      + ['recorder'] * (arguments['record'] == 'true')
                      + ['enu_view'] * (arguments['view'] == 'true')
                      + ['live_view'] * (arguments['live'] == 'true')
                      + ['plant'] * (arguments['plant'] == 'true'))
    assert names == expected
    for node, full_name, parameters in nodes:
        defaults = defaults_of(node.executable)
        for kind, content in parameters:
            if kind == 'file':
                assert content.endswith('.yaml'), (full_name, content)
                continue
            for name, value in content.items():
                assert name in defaults, (full_name, name)
                assert declared_type_holds(value, defaults[name]), \
                    (full_name, name, value, defaults[name])
        values = {k: v for kind, c in parameters if kind == 'values' for k, v in c.items()}
        if node.executable == 'recorder':
            assert values['graph_answers'] == tuple(
                ANSWERS + ['enu/odometry'] * (arguments['view'] == 'true'))
        if node.executable == 'plant':
            assert values['graph_subscribers'] == 3 + (arguments['record'] == 'true') + (
                arguments['view'] == 'true') + (arguments['live'] == 'true')
            assert values['stop_at_path_end'] is (
                arguments.get('stop_at_end', 'true' if arguments['end'] == 'stop'
                              else 'false') in ('true', '1'))
        if 'use_sim_time' in values:
            assert values['use_sim_time'] is (arguments['use_sim_time'] in ('true', '1'))
    xml_nodes = as_xml_reads(arguments)
    assert started(description, arguments)[1] == xml_nodes
    for _, _, full_name, parameters, _, _ in xml_nodes:
        for name, value in (kv for kind, c in parameters if kind == 'values'
                            for kv in c.items()):
            assert stand_ins.frontend_value_accepted(value), (full_name, name, value)


# The stand-ins hold to Jazzy's launch / launch_ros where a launch file can go wrong.

def test_a_list_of_lists_with_an_empty_item_is_refused_as_launch_ros_refuses_it():
    view = stand_ins.LaunchConfiguration('view')
    node = stand_ins.Node(package='p', executable='e', name='n', parameters=[{
        'graph_answers': [['target'], [stand_ins.IfElseSubstitution(view, 'x', '')]]}])
    context = stand_ins.Context()
    context.launch_configurations['view'] = 'false'
    with pytest.raises(TypeError, match='Got inconsistent input for "graph_answers"'):
        stand_ins.evaluate_parameters(context, node.parameters)
    context.launch_configurations['view'] = 'true'
    assert stand_ins.evaluate_parameters(context, node.parameters) == [
        ('values', {'graph_answers': ('target', 'x')})]


@pytest.mark.parametrize('value, evaluated', [
    ('', ''),                       # an empty text is the empty string, not null
    ('true', True), ('3', 3), ('0.5', 0.5), ('a/b', 'a/b'),
    ('[a, b, ]', ('a', 'b')),
])
def test_a_substitution_is_read_with_yaml_and_empty_stays_a_string(value, evaluated):
    node = stand_ins.Node(package='p', executable='e', parameters=[
        {'v': stand_ins.LaunchConfiguration('v')}])
    context = stand_ins.Context()
    context.launch_configurations['v'] = value
    assert stand_ins.evaluate_parameters(context, node.parameters) == [
        ('values', {'v': evaluated})]


@pytest.mark.parametrize('value', ['null', '[]', '[a, 1]', '{a: 1}'])
def test_a_text_that_is_no_parameter_value_is_refused(value):
    node = stand_ins.Node(package='p', executable='e', parameters=[
        {'v': stand_ins.LaunchConfiguration('v')}])
    context = stand_ins.Context()
    context.launch_configurations['v'] = value
    with pytest.raises(TypeError):
        stand_ins.evaluate_parameters(context, node.parameters)


def test_a_plain_string_stays_a_string_and_an_empty_list_is_refused():
    context = stand_ins.Context()
    assert stand_ins.evaluate_parameters(context, stand_ins.normalize_parameters(
        [{'a': 'true', 'b': {'c': '1'}}])) == [('values', {'a': 'true', 'b.c': '1'})]
    with pytest.raises(TypeError):
        stand_ins.evaluate_parameters(context, stand_ins.normalize_parameters([{'a': []}]))


@pytest.mark.parametrize('make', [
    lambda: stand_ins.Node(package='p', executable='e', colour='red'),
    lambda: stand_ins.Shutdown(when='now'),
    lambda: stand_ins.DeclareLaunchArgument('a', default='x'),
    lambda: stand_ins.GroupAction([], namespace='x'),
    lambda: stand_ins.PushRosNamespace('x', scoped=True),
    lambda: stand_ins.Node(package='p', executable='e', parameters=({'a': 1},)),
])
def test_an_unknown_keyword_is_refused(make):
    with pytest.raises(TypeError):
        make()


def test_the_substitutions_read_their_conditions_as_launch_does():
    context = stand_ins.Context()
    context.launch_configurations.update({'t': ' TRUE ', 'one': '1', 'yes': 'yes',
                                          'empty': ''})
    var = stand_ins.LaunchConfiguration
    assert stand_ins.IfCondition(var('t')).evaluate(context) is True
    with pytest.raises(stand_ins.InvalidConditionExpressionError):
        stand_ins.IfCondition(var('yes')).evaluate(context)
    assert stand_ins.IfElseSubstitution(var('one'), 'a', 'b').perform(context) == 'a'
    assert stand_ins.IfElseSubstitution(var('yes'), 'a', 'b').perform(context) == 'a'
    with pytest.raises(stand_ins.SubstitutionFailure):
        stand_ins.IfElseSubstitution(var('empty'), 'a', 'b').perform(context)
    with pytest.raises(RuntimeError):
        stand_ins.IfElseSubstitution(var('one'))
    equals = stand_ins.EqualsSubstitution
    assert equals(var('one'), 'true').perform(context) == 'true'
    assert equals('1.0', '1').perform(context) == 'true'
    assert equals('stop', 'loiter').perform(context) == 'false'
    with pytest.raises(stand_ins.SubstitutionFailure):
        var('missing').perform(context)


@pytest.mark.parametrize('value, accepted', [
    ('', True), ([], True), (['a', 'b'], True), ([1, 2], True), ([1.0, 2.5], True),
    (['a', 1], False), ([None], False), (None, False), ({'a': 1}, False),
])
def test_an_xml_value_is_held_to_the_frontends_rule(value, accepted):
    assert stand_ins.frontend_value_accepted(value) is accepted


# How the launch ends (the on_exit of every node), on the stand-in LaunchService.

CAUGHT = '[ERROR] [launch]: Caught exception in launch (see debug for traceback): '
REFUSAL = 'plant: configuration error: plant: duration must be >= 0 s, got -5.0'
LOG_LINE = '[INFO] [1798197944.214411782] [auv.plant]: plant of the paper\n'


def launched(description, arguments, scripts, ctrl_c=False, noninteractive=False):
    service = stand_ins.LaunchService(noninteractive=noninteractive)
    service.include_launch_description(description)
    return service.run(arguments, scripts, ctrl_c=ctrl_c), service.log


def names_started(log):
    return [line.split('[')[2].split(']')[0] for line in log if 'process started' in line]


@pytest.mark.parametrize('arguments', [{}, {'record': 'true', 'view': 'true'}])
@pytest.mark.parametrize('refuses', ['plant', 'autopilot'])
def test_a_refused_start_ends_the_launch_with_exit_1_and_the_nodes_line_last(
        description, arguments, refuses):
    # Its log lines on stderr first (rclpy's), then its one line, partly in a second
    # chunk (a pipe splits as it likes), then exit 2.
    line = REFUSAL.replace('plant', refuses)
    scripts = {refuses: stand_ins.Script(stderr=LOG_LINE + line[:20], exits=2)}
    scripts[refuses].stderr += line[20:] + '\n'
    code, log = launched(description, arguments, scripts)
    name = next(n for n in names_started(log) if n.startswith(refuses + '-'))
    assert code == 1
    assert log[-1] == f'{CAUGHT}{name} exited with code 2: {line}'
    # Every other node was stopped (SIGINT) and ended before that last line.
    others = [n for n in names_started(log) if n != name]
    assert len(others) == len(names_started(log)) - 1 >= 3
    for other in others:
        assert log.index(f"[INFO] [{other}]: sending signal 'SIGINT' to process[{other}]") \
            < log.index(next(x for x in log if x.startswith(f'[INFO] [{other}]: process has '
                                                            'finished cleanly')))
    assert sum(CAUGHT in x for x in log) == 1


def test_a_node_that_ends_with_no_line_of_its_own_is_named_with_its_code(description):
    code, log = launched(description, {}, {'guidance': stand_ins.Script(
        stderr=LOG_LINE, exits=1)})
    assert code == 1
    assert log[-1] == f'{CAUGHT}guidance-2 exited with code 1'


@pytest.mark.parametrize('arguments', [{}, {'record': 'true', 'live': 'true'}])
def test_the_plants_end_ends_the_launch_with_exit_0(description, arguments):
    code, log = launched(description, arguments, {'plant': stand_ins.Script(exits=0)})
    assert code == 0
    started = names_started(log)
    plant = next(n for n in started if n.startswith('plant-'))
    assert log.index(f'[INFO] [launch]: process[{plant}] was required: shutting down '
                     'launched system') < min(i for i, x in enumerate(log) if 'sending' in x)
    assert sum("sending signal 'SIGINT'" in x for x in log) == len(started) - 1
    assert not [x for x in log if 'has died' in x or CAUGHT in x]


@pytest.mark.parametrize('noninteractive', [False, True])
def test_ctrl_c_ends_the_launch_with_exit_0(description, noninteractive):
    code, log = launched(description, {'record': 'true'}, {}, ctrl_c=True,
                         noninteractive=noninteractive)
    assert code == 0
    assert not [x for x in log if 'has died' in x or CAUGHT in x]
    # Interactive: the terminal sent SIGINT to the group, launch sends none of its own.
    sent = sum("sending signal 'SIGINT'" in x for x in log)
    assert sent == (len(names_started(log)) if noninteractive else 0)


def test_a_node_that_fails_its_ctrl_c_makes_the_launch_exit_1(description):
    code, log = launched(description, {'record': 'true'},
                         {'recorder': stand_ins.Script(on_sigint=255)}, ctrl_c=True)
    assert code == 1
    assert log[-1] == f'{CAUGHT}recorder-1 exited with code 255'


# The stand-in LaunchService holds to launch_service.py / execute_local.py.

def plain_node(**more):
    return stand_ins.Node(package='p', executable='e', name='e', **more)


def test_an_exception_from_an_on_exit_callable_is_exit_1_with_its_text():
    def on_exit(event, context):
        assert (event.returncode, event.process_name) == (3, 'e-1')
        raise ValueError('no good')
    service = stand_ins.LaunchService()
    service.include_launch_description(stand_ins.LaunchDescription([
        plain_node(on_exit=on_exit)]))
    assert service.run({}, {'e': stand_ins.Script(exits=3)}) == 1
    assert service.log[-2:] == ["[ERROR] [e-1]: process has died [pid 1001, exit code 3, "
                                "cmd 'e'].", CAUGHT + 'no good']


def test_on_exit_actions_are_run_and_a_list_holds_only_actions():
    service = stand_ins.LaunchService()
    service.include_launch_description(stand_ins.LaunchDescription([
        plain_node(on_exit=[stand_ins.Shutdown(reason='done')]), plain_node()]))
    assert service.run({}, {'e': stand_ins.Script(exits=0)}) == 0
    assert "[INFO] [e-2]: sending signal 'SIGINT' to process[e-2]" in service.log
    with pytest.raises(TypeError):
        plain_node(on_exit=['not an action'])


@pytest.mark.parametrize('make', [
    lambda: stand_ins.RegisterEventHandler(stand_ins.OnProcessStart(on_start=print),
                                           once=True),
    lambda: stand_ins.OnProcessStart(on_start=print, target=None),
    lambda: stand_ins.OnProcessIO(on_output=print),
    lambda: stand_ins.OnProcessExit(on_exit=[], matcher=None),
    lambda: stand_ins.OnProcessExit(target_action='e', on_exit=[]),
])
def test_the_event_handlers_refuse_what_launch_refuses(make):
    with pytest.raises(TypeError):
        make()


def xml_params_as_launch_xml_reads_them(configurations, started_names):
    """{node name: {param: value}} of the .xml's <param value> as Jazzy's launch_xml and
    launch_ros give them (stand_ins.frontend_param), for the nodes started."""
    import xml.etree.ElementTree as ET
    out = {}
    for element in ET.parse(launch_file_path()).getroot().iter('node'):
        if element.get('name') in started_names:
            out[element.get('name')] = {
                p.get('name'): stand_ins.frontend_param(p.get('value'), configurations)
                for p in element.iter('param') if p.get('value') is not None}
    return out


@pytest.mark.parametrize('arguments', EVERY_COMBINATION,
                         ids=lambda a: ','.join(f'{k}={v}' for k, v in a.items()))
def test_the_xml_params_are_what_launch_xml_gives(description, arguments):
    # The runner's reader (auv_bringup.launch_xml) substitutes a value and then reads it
    # with YAML; launch_xml reads the raw text with YAML first. They must agree.
    configurations, _ = stand_ins.visit(description, arguments)
    nodes = read_launch_file(launch_file_path(), arguments)
    ours = {n.name: {k: v for kind, c in n.parameters if kind == 'values' for k, v in c.items()}
            for n in nodes}
    theirs = xml_params_as_launch_xml_reads_them(configurations, set(ours))
    for name, values in theirs.items():
        for key, value in values.items():
            assert value == ours[name][key], (name, key, value, ours[name][key])


@pytest.mark.parametrize('text, view, value', [
    # What Jazzy's launch_xml + launch_ros gave for these <param value> (run from source).
    ('[target, wrench_cmd, $(if $(var view) enu/odometry)]', 'false',
     ['target', 'wrench_cmd', '']),
    ('[target, wrench_cmd, $(if $(var view) enu/odometry)]', 'true',
     ['target', 'wrench_cmd', 'enu/odometry']),
    ("$(if $(var view) '[target, wrench_cmd, enu/odometry]' '[target, wrench_cmd]')", 'false',
     ['target', 'wrench_cmd']),
    ('$(if $(var view) recorder)', 'false', ''),
    ('$(if $(var view) 6 5)', 'true', 6),
])
def test_the_frontend_reads_the_raw_text_first_as_launch_xml_does(text, view, value):
    assert stand_ins.frontend_param(text, {'view': view}) == value
