"""Stand-ins for the parts of ROS 2 Jazzy's launch and launch_ros that
path_following.launch.py imports, so that tests/test_launch_py.py can evaluate the
description where no launch wheels exist (ROS2_ON_PYPI.md).

Written here, not copied; what each does was read from the Jazzy source (docs/graph.md,
"What was checked against the real launch"): launch 3.4.3 (ros2/launch jazzy, commit
09403fce) and launch_ros 0.26.6 (ros2/launch_ros jazzy, commit 62c56e53). The points a
launch file can get wrong, and so the points kept here:

- Constructors take the keywords of the real classes and no others (Node ->
  ExecuteProcess -> ExecuteLocal -> Action; Shutdown -> EmitEvent -> Action; ...): an
  unknown keyword is a TypeError, as it is there.
- A substitution's text is the concatenation of its parts' texts; an empty text stays ''
  (nothing is dropped).
- IfCondition: the text, stripped and lower-cased, must be true/1 or false/0.
  IfElseSubstitution: the condition's text read as a bool with YAML ('1'/'0' first; ''
  or a non-bool is a failure); if_value == else_value == '' is refused at construction.
  EqualsSubstitution: both texts bool-like (true/false/1/0) -> compared as bools; both
  numbers -> math.isclose; else text equality.
- Node parameters (launch_ros utilities normalize_parameters / evaluate_parameters):
  normalized when the Node is made, evaluated when it runs. A dict value that is a str is
  YAML-dumped (so it stays a str); a substitution (or a list mixing str and
  substitutions) is one text read with YAML, '' read as the empty string, and the result
  must be a bool/int/float/str or a non-empty sequence of one such type; a list holding
  lists is a list of texts, each read with YAML on its own (so '' is null) and then held
  to the same rule; an empty list is refused. Nested dicts are flattened with '.'.
- An XML launch file's <param value> (launch_ros Node.parse -> ParameterValue, no type):
  the text read with YAML ('' kept), a scalar or a list of one type.

Nothing here imports the project's code (the code under test).
"""

import collections.abc
import math
import os

import yaml


class SubstitutionFailure(Exception):
    pass


class InvalidConditionExpressionError(Exception):
    pass


# --- substitutions -------------------------------------------------------------------

class Substitution:
    def perform(self, context):
        raise NotImplementedError


class TextSubstitution(Substitution):
    def __init__(self, *, text):
        self.text = text

    def perform(self, context):
        return self.text


def as_substitutions(value):
    """A str, a substitution, or an iterable of those -> a list of substitutions."""
    if isinstance(value, str):
        return [TextSubstitution(text=value)]
    if isinstance(value, Substitution):
        return [value]
    if isinstance(value, collections.abc.Iterable):
        out = []
        for item in value:
            if isinstance(item, str):
                out.append(TextSubstitution(text=item))
            elif isinstance(item, Substitution):
                out.append(item)
            else:
                raise TypeError(f'not a str or substitution: {item!r}')
        return out
    raise TypeError(f'not a str, substitution or iterable of them: {value!r}')


def text_of(context, substitutions):
    return ''.join(s.perform(context) for s in substitutions)


def _is_substitution(value):
    if isinstance(value, Substitution):
        return True
    return (isinstance(value, collections.abc.Iterable) and not isinstance(value, str)
            and any(isinstance(v, Substitution) for v in value))


class LaunchConfiguration(Substitution):
    def __init__(self, variable_name, *, default=None):
        self.name = as_substitutions(variable_name)
        if default is None:
            self.default = None
        else:
            items = (default if isinstance(default, collections.abc.Iterable)
                     and not isinstance(default, str) else [default])
            self.default = as_substitutions(
                [i if isinstance(i, (str, Substitution)) else str(i) for i in items])

    def perform(self, context):
        name = text_of(context, self.name)
        if name in context.launch_configurations:
            return context.launch_configurations[name]
        if self.default is None:
            raise SubstitutionFailure(f"launch configuration '{name}' does not exist")
        return text_of(context, self.default)


class EqualsSubstitution(Substitution):
    def __init__(self, left, right):
        def side(value):
            if not _is_substitution(value):
                value = ('' if value is None else str(value).lower()
                         if isinstance(value, bool) else str(value))
            return as_substitutions(value)
        self.left, self.right = side(left), side(right)

    def perform(self, context):
        left, right = text_of(context, self.left), text_of(context, self.right)
        bools = ('true', 'false', '1', '0')
        if left.lower() in bools and right.lower() in bools:
            same = (left.lower() in ('true', '1')) == (right.lower() in ('true', '1'))
            return str(same).lower()
        try:
            return str(math.isclose(float(left), float(right))).lower()
        except ValueError:
            return str(left == right).lower()


def _yaml_bool(text):
    """The condition of IfElseSubstitution: '1'/'0', else YAML, and it must be a bool."""
    if text == '':
        raise SubstitutionFailure("condition '' is not a bool")
    text = {'1': 'true', '0': 'false'}.get(text, text)
    try:
        value = yaml.safe_load(text)
    except yaml.YAMLError as error:
        raise SubstitutionFailure(f'condition {text!r} is not YAML: {error}')
    if not isinstance(value, bool):
        raise SubstitutionFailure(f'condition {text!r} is not a bool')
    return value


class IfElseSubstitution(Substitution):
    def __init__(self, condition, if_value='', else_value=''):
        if if_value == else_value == '':
            raise RuntimeError('One of if_value and else_value must be specified')
        self.condition = as_substitutions(condition)
        self.if_value = as_substitutions(if_value)
        self.else_value = as_substitutions(else_value)

    def perform(self, context):
        chosen = (self.if_value if _yaml_bool(text_of(context, self.condition))
                  else self.else_value)
        return text_of(context, chosen)


class PathJoinSubstitution(Substitution):
    def __init__(self, substitutions):
        self.parts = as_substitutions(substitutions)

    def perform(self, context):
        return os.path.join(*(p.perform(context) for p in self.parts))


class FindPackageShare(Substitution):
    def __init__(self, package):
        self.package = as_substitutions(package)

    def perform(self, context):
        from ament_index_python.packages import get_package_share_directory
        return get_package_share_directory(text_of(context, self.package))


# --- conditions ----------------------------------------------------------------------

class IfCondition:
    def __init__(self, predicate_expression):
        self.expression = as_substitutions(predicate_expression)

    def evaluate(self, context):
        text = text_of(context, self.expression).strip().lower()
        if text in ('true', '1'):
            return True
        if text in ('false', '0'):
            return False
        raise InvalidConditionExpressionError(
            f"condition {text!r}: expected one of ['true', '1', 'false', '0']")


# --- actions (each takes exactly the keywords of its real class) ---------------------

class Action:
    def __init__(self, *, condition=None):
        self.condition = condition


class LaunchDescription:
    def __init__(self, initial_entities=None, *, deprecated_reason=None):
        self.entities = list(initial_entities or [])


class DeclareLaunchArgument(Action):
    def __init__(self, name, *, default_value=None, description=None, choices=None,
                 **kwargs):
        super().__init__(**kwargs)
        if choices is not None and len(choices) == 0:
            raise RuntimeError('Provided choices arg is empty.')
        self.name = name
        self.default_value = (None if default_value is None
                              else as_substitutions(default_value))
        self.description = description
        self.choices = choices


class GroupAction(Action):
    def __init__(self, actions, *, scoped=True, forwarding=True,
                 launch_configurations=None, **left_over_kwargs):
        super().__init__(**left_over_kwargs)
        self.actions = list(actions)
        self.scoped = scoped


class PushRosNamespace(Action):
    def __init__(self, namespace, **kwargs):
        super().__init__(**kwargs)
        self.namespace = as_substitutions(namespace)


class EmitEvent(Action):
    def __init__(self, *, event, **kwargs):
        super().__init__(**kwargs)
        self.event = event


class Shutdown(EmitEvent):
    def __init__(self, *, reason='reason not given', **kwargs):
        super().__init__(event=('shutdown', reason), **kwargs)


class ExecuteLocal(Action):
    def __init__(self, *, process_description, shell=False, sigterm_timeout=None,
                 sigkill_timeout=None, emulate_tty=False, output='log',
                 output_format='[{this.process_description.final_name}] {line}',
                 cached_output=False, log_cmd=False, on_exit=None, respawn=False,
                 respawn_delay=None, respawn_max_retries=-1, **kwargs):
        super().__init__(**kwargs)
        self.output = output
        self.on_exit = on_exit


class ExecuteProcess(ExecuteLocal):
    def __init__(self, *, cmd, prefix=None, name=None, cwd=None, env=None,
                 additional_env=None, **kwargs):
        super().__init__(process_description=('process', cmd, name), **kwargs)
        self.prefix = None if prefix is None else as_substitutions(prefix)


class Node(ExecuteProcess):
    def __init__(self, *, executable, package=None, name=None, namespace=None,
                 exec_name=None, parameters=None, remappings=None, ros_arguments=None,
                 arguments=None, **kwargs):
        if parameters is not None and not isinstance(parameters, list):
            raise TypeError(f"Node: 'parameters' must be a list, got {parameters!r}")
        kwargs['name'] = exec_name
        super().__init__(cmd=[package, executable], **kwargs)
        self.package, self.executable = package, executable
        self.node_name, self.namespace = name, namespace
        self.parameters = [] if parameters is None else normalize_parameters(parameters)


# --- parameters (launch_ros normalize_parameters / evaluate_parameters) --------------

class ParameterFile:
    def __init__(self, path):
        self.path = as_substitutions(path)


class Text:
    """A parameter value that is one text of substitutions, read with YAML."""
    def __init__(self, substitutions):
        self.substitutions = substitutions


class Texts:
    """A parameter value that is a list of texts, each read with YAML."""
    def __init__(self, items):
        self.items = items


def normalize_parameters(parameters):
    if isinstance(parameters, str) or not isinstance(parameters, collections.abc.Sequence):
        raise TypeError(f'Expecting list of parameters, got {parameters!r}')
    return [normalize_parameter_dict(p) if isinstance(p, collections.abc.Mapping)
            else ParameterFile(p) for p in parameters]


def normalize_parameter_dict(parameters, prefix=None):
    if not isinstance(parameters, collections.abc.Mapping):
        raise TypeError('expected dict')
    out = {}
    for name, value in parameters.items():
        name = as_substitutions(name)
        if prefix:
            name = [*prefix, TextSubstitution(text='.'), *name]
        key = tuple(name)
        if isinstance(value, collections.abc.Mapping):
            out.update(normalize_parameter_dict(value, name))
        elif isinstance(value, str):
            out[key] = Text([TextSubstitution(text=yaml.dump(value))])
        elif isinstance(value, Substitution):
            out[key] = Text([value])
        elif isinstance(value, (float, bool, int, bytes)):
            out[key] = value
        elif isinstance(value, collections.abc.Sequence):
            out[key] = _normalize_array(value)
        else:
            raise TypeError(f'Unexpected type for parameter value {value!r}')
    return out


def _normalize_array(value):
    kinds = set()
    for item in value:
        if isinstance(item, Substitution):
            kinds.add(Substitution)
        elif isinstance(item, (str, bool, int, float)):
            kinds.add(type(item))
        elif isinstance(item, collections.abc.Iterable):
            kinds.add(tuple)
        else:
            raise TypeError(f'subvalue {item!r} is not a str, number, bool or '
                            'substitution(s)')
    if kinds == {int}:
        return tuple(value)
    if kinds in ({float}, {int, float}):
        return tuple(float(v) for v in value)
    if Substitution in kinds and kinds <= {str, Substitution}:
        return Text(as_substitutions(value))
    if kinds == {bool}:
        return tuple(value)
    return Texts([as_substitutions(yaml.dump(v) if isinstance(v, (str, bool, int, float))
                                   else v) for v in value])


def _uniform(sequence):
    """evaluate_parameter_dict's rule for a sequence: non-empty, the first item's type
    one of bool/int/float/str and every item an instance of it."""
    if not sequence:
        return False
    first = type(sequence[0])
    return first in (bool, int, float, str) and all(isinstance(v, first) for v in sequence)


def evaluate_parameter_dict(context, parameters):
    out = {}
    for key, value in parameters.items():
        name = text_of(context, key)
        if isinstance(value, Text):
            text = text_of(context, value.substitutions) or "''"
            try:
                loaded = yaml.safe_load(text)
            except yaml.YAMLError:
                raise TypeError(f'Unable to parse the value of parameter {name} as yaml.')
            if type(loaded) in (bool, int, float, str, bytes):
                value = loaded
            elif isinstance(loaded, collections.abc.Sequence):
                if not _uniform(loaded):
                    raise TypeError('Expected a non-empty sequence, with items of uniform '
                                    f'type. Got inconsistent input for "{name}"')
                value = tuple(loaded)
            else:
                raise TypeError(f'Allowed value types are bytes, bool, int, float, str, '
                                f'Sequence[...]. Got {type(loaded)} for "{name}".')
        elif isinstance(value, Texts):
            if not value.items:
                raise TypeError(f'parameter {name}: an empty list is not a value')
            loaded = [yaml.safe_load(text_of(context, item)) for item in value.items]
            if not _uniform(loaded):
                raise TypeError('Expected a non-empty sequence, with items of uniform '
                                f'type. Got inconsistent input for "{name}"')
            value = tuple(loaded)
        elif isinstance(value, tuple):
            if not value:
                raise TypeError(f'parameter {name}: an empty list is not a value')
            value = tuple(type(value[0])(v) for v in value)
        elif not isinstance(value, (float, int, str, bool, bytes)):
            raise TypeError(f'parameter {name}: unexpected value {value!r}')
        out[name] = value
    return out


def evaluate_parameters(context, parameters):
    """[('file', path) | ('values', {name: value})] in order."""
    return [('file', text_of(context, p.path)) if isinstance(p, ParameterFile)
            else ('values', evaluate_parameter_dict(context, p)) for p in parameters]


def frontend_value_accepted(value):
    """Whether a <param value="..."> of an XML launch file, read with YAML, is a value
    launch_ros takes (ParameterValue with no type: launch's coerce_to_type rule, '' kept
    as ''): a bool/int/float/str, or a list (empty allowed) whose every item is an
    instance of the type of its first item that is not a str (str if there is none)."""
    if isinstance(value, list):
        first = next((type(v) for v in value if type(v) is not str), str)
        return first in (bool, int, float, str) and all(isinstance(v, first) for v in value)
    return isinstance(value, (bool, int, float, str))


# --- running a description -----------------------------------------------------------

class Context:
    def __init__(self):
        self.launch_configurations = {}


def _absolute(namespace):
    return '/' + namespace.strip('/') if namespace else '/'


def _join(base, name):
    return base.rstrip('/') + '/' + name.lstrip('/')


def visit(description, arguments):
    """What `description` starts with the launch arguments `arguments` ({name: str}):
    (configurations, [(node, full name, evaluated parameters)]). Arguments are declared
    and nodes made in order as launch visits them; a scoped group keeps its
    configurations (the pushed namespace) to itself."""
    context = Context()
    context.launch_configurations.update(arguments)
    started = []

    def run(entities):
        for entity in entities:
            if getattr(entity, 'condition', None) is not None \
                    and not entity.condition.evaluate(context):
                continue
            if isinstance(entity, DeclareLaunchArgument):
                name = entity.name
                if name not in context.launch_configurations:
                    if entity.default_value is None:
                        raise RuntimeError(f"Required launch argument '{name}' "
                                           'was not provided')
                    context.launch_configurations[name] = text_of(
                        context, entity.default_value)
                if entity.choices is not None and \
                        context.launch_configurations[name] not in entity.choices:
                    raise RuntimeError(f"argument '{name}': not one of {entity.choices}")
            elif isinstance(entity, GroupAction):
                saved = dict(context.launch_configurations)
                run(entity.actions)
                if entity.scoped:
                    context.launch_configurations = saved
            elif isinstance(entity, PushRosNamespace):
                pushed = text_of(context, entity.namespace)
                previous = context.launch_configurations.get('ros_namespace')
                context.launch_configurations['ros_namespace'] = _absolute(
                    _join(previous, pushed) if previous and pushed else previous or pushed)
            elif isinstance(entity, Node):
                base = context.launch_configurations.get('ros_namespace')
                own = None if entity.namespace is None else text_of(
                    context, as_substitutions(entity.namespace))
                namespace = _absolute(own if own and own.startswith('/') or not base
                                      else _join(base, own) if own else base)
                name = text_of(context, as_substitutions(entity.node_name))
                started.append((entity, _join(namespace, name),
                                evaluate_parameters(context, entity.parameters)))
            elif isinstance(entity, Action):
                pass
            else:
                raise TypeError(f'not a launch entity: {entity!r}')

    run(description.entities)
    return context.launch_configurations, started


MODULES = {
    'launch': {'LaunchDescription': LaunchDescription},
    'launch.actions': {'DeclareLaunchArgument': DeclareLaunchArgument,
                       'GroupAction': GroupAction, 'Shutdown': Shutdown,
                       'EmitEvent': EmitEvent, 'ExecuteProcess': ExecuteProcess},
    'launch.conditions': {'IfCondition': IfCondition},
    'launch.substitutions': {'EqualsSubstitution': EqualsSubstitution,
                             'IfElseSubstitution': IfElseSubstitution,
                             'LaunchConfiguration': LaunchConfiguration,
                             'PathJoinSubstitution': PathJoinSubstitution,
                             'TextSubstitution': TextSubstitution},
    'launch_ros': {},
    'launch_ros.actions': {'Node': Node, 'PushRosNamespace': PushRosNamespace},
    'launch_ros.substitutions': {'FindPackageShare': FindPackageShare},
}
