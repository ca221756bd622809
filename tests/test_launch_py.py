"""path_following.launch.py agrees with path_following.launch.xml (the file the runner
reads): the same arguments with the same defaults and descriptions, and for each set of
arguments the same nodes, names, namespace, parameters, prefix and end; and every
combination of its arguments gives every node parameters launch_ros accepts, of the
types the node declares.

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
        on_exit = 'shutdown' if isinstance(node.on_exit, stand_ins.Shutdown) else ''
        out.append((node.package, node.executable, full_name, parameters, prefix, on_exit))
    return configurations, out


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
    py_arguments = [(a.name, a.description) for a in description.entities[:-1]]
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
