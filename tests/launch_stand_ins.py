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
  the text read with YAML ('' kept), a scalar or a list of one type. `frontend_param`
  reads it in launch_xml's order (entity.py get_attr, type_utils.coerce_to_type, then
  frontend parse_if_substitutions; launch_ros evaluate_parameters at run time): the
  attribute's raw text is read with YAML *before* any substitution; a list's items are
  then substituted and read with YAML one by one ('' kept as ''), a text as a whole.
  So '[a, $(if $(var x) b)]' is ['a', ''] when x is false (checked with Jazzy's
  launch_xml and launch_ros run from their sources).
- Events and their handlers (launch_service.py run_async / __process_event,
  actions/execute_local.py execute / __execute_process / __on_shutdown,
  event_handlers/on_action_event_base.py, shutdown_action.py): a queue of events, each
  given to every registered handler that matches it, in the order they were registered;
  a node's handlers are registered when it executes (its OnShutdown, then its
  OnProcessExit with its `on_exit`: a list of actions, or a callable(event, context)
  whose result is the actions); a process's ProcessStarted, then its output
  (ProcessIO), then "process has died [...]" for a code other than 0 and its
  ProcessExited. An exception escaping a handler is logged as "Caught exception in
  launch (see debug for traceback): <text>", shuts the launch down and makes the return
  code 1; otherwise it is 0. A Shutdown (the action, or a Ctrl-C) makes every running
  process's OnShutdown send it SIGINT, except for a Ctrl-C of an interactive launch (the
  terminal sent it to the process group: launch sends none).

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
        raise SubstitutionFailure(f'condition {text!r} is not YAML: {error}') from None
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
        # The handler that execute() registers (execute_local.py: OnProcessExit with
        # on_exit; on_action_event_base.py checks the entities at construction).
        self.exit_handler = OnProcessExit(target_action=self, on_exit=on_exit) \
            if on_exit is not None else None


class RegisterEventHandler(Action):
    def __init__(self, event_handler, **kwargs):
        super().__init__(**kwargs)
        self.event_handler = event_handler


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


# --- events and event handlers -------------------------------------------------------

class Event:
    pass


class ShutdownEvent(Event):
    def __init__(self, *, reason='reason not given', due_to_sigint=False):
        self.reason, self.due_to_sigint = reason, due_to_sigint


class RunningProcessEvent(Event):
    def __init__(self, *, action, name, cmd, cwd, env, pid):
        self.action, self.process_name, self.cmd = action, name, cmd
        self.cwd, self.env, self.pid = cwd, env, pid

    @property
    def execute_process_action(self):
        return self.action


class ProcessStarted(RunningProcessEvent):
    pass


class ProcessExited(RunningProcessEvent):
    def __init__(self, *, returncode, **kwargs):
        super().__init__(**kwargs)
        self.returncode = returncode


class ProcessIO(RunningProcessEvent):
    def __init__(self, *, text, fd, **kwargs):
        super().__init__(**kwargs)
        self.text, self.fd = text, fd

    from_stdin = property(lambda self: self.fd == 0)
    from_stdout = property(lambda self: self.fd == 1)
    from_stderr = property(lambda self: self.fd == 2)


class BaseEventHandler:
    def __init__(self, *, matcher, handle_once=False):
        self.matcher, self.handle_once = matcher, handle_once

    def matches(self, event):
        return self.matcher(event)


class OnActionEventBase(BaseEventHandler):
    def __init__(self, *, action_matcher, on_event, target_event_cls, target_action_cls,
                 **kwargs):
        if not (action_matcher is None or isinstance(action_matcher, target_action_cls)
                or callable(action_matcher)):
            raise TypeError(f"action_matcher must be an '{target_action_cls.__name__}' "
                            'instance or a callable')

        def matcher(event):
            if not isinstance(event, target_event_cls):
                return False
            if isinstance(action_matcher, target_action_cls):
                return event.action is action_matcher
            if callable(action_matcher):
                return action_matcher(event.action)
            return True
        super().__init__(matcher=matcher, **kwargs)
        if callable(on_event):
            self.on_event, self.actions = on_event, []
        else:
            if isinstance(on_event, collections.abc.Iterable):
                items = list(on_event)
                if not all(isinstance(a, Action) for a in items):
                    raise TypeError("expected all items in 'on_event' iterable to be of "
                                    "type 'LaunchDescriptionEntity'")
            else:
                items = [on_event]
            self.on_event, self.actions = None, items

    def handle(self, event, context):
        return self.actions if self.actions else self.on_event(event, context)


class OnProcessExit(OnActionEventBase):
    def __init__(self, *, target_action=None, on_exit, **kwargs):
        super().__init__(action_matcher=target_action, on_event=on_exit,
                         target_event_cls=ProcessExited, target_action_cls=ExecuteLocal,
                         **kwargs)


class OnProcessStart(OnActionEventBase):
    def __init__(self, *, target_action=None, on_start, **kwargs):
        super().__init__(action_matcher=target_action, on_event=on_start,
                         target_event_cls=ProcessStarted, target_action_cls=ExecuteProcess,
                         **kwargs)


class OnProcessIO(OnActionEventBase):
    def __init__(self, *, target_action=None, on_stdin=None, on_stdout=None,
                 on_stderr=None, **kwargs):
        def handle(event, _context):
            for wanted, function in ((event.from_stdout, on_stdout),
                                     (event.from_stderr, on_stderr),
                                     (event.from_stdin, on_stdin)):
                if wanted and function is not None:
                    return function(event)
            return None
        super().__init__(action_matcher=target_action, on_event=handle,
                         target_event_cls=ProcessIO, target_action_cls=ExecuteLocal,
                         **kwargs)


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
                raise TypeError(f'Unable to parse the value of parameter {name} as yaml.') \
                    from None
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


def _frontend_yaml(text):
    """type_utils.coerce_to_type with no type and can_be_str: '' stays '', text that is
    no YAML (or no allowed value) stays the text."""
    if not text:
        return text
    try:
        value = yaml.safe_load(text)
    except yaml.YAMLError:
        return text
    return value if frontend_value_accepted(value) else text


def _substitute(text, configurations):
    """The frontend's substitutions $(var NAME) and $(if COND A [B]) (grammar.lark:
    arguments split on single spaces, 'quoted' or bare, nested) of `text`."""
    out, i = [], 0
    while i < len(text):
        if text.startswith('$(', i):
            value, i = _substitution(text, i, configurations)
            out.append(value)
        else:
            j = text.find('$(', i)
            j = len(text) if j < 0 else j
            out.append(text[i:j])
            i = j
    return ''.join(out)


def _substitution(text, i, configurations):
    """(value, index after the ')') of the substitution at text[i:]."""
    i += 2
    name_end = i
    while name_end < len(text) and text[name_end] not in ' )':
        name_end += 1
    name, i, arguments = text[i:name_end], name_end, []
    while text[i] == ' ':
        i += 1
        if text[i] == "'":
            end = text.index("'", i + 1)
            arguments.append(_substitute(text[i + 1:end], configurations))
            i = end + 1
            continue
        parts = []
        while text[i] not in ' )':
            if text.startswith('$(', i):
                value, i = _substitution(text, i, configurations)
                parts.append(value)
            else:
                parts.append(text[i])
                i += 1
        arguments.append(''.join(parts))
    if text[i] != ')':
        raise SubstitutionFailure(f'unterminated substitution in {text!r}')
    if name == 'var':
        value = configurations[arguments[0]]
    elif name == 'if':
        condition, *values = arguments
        values += [''] * (2 - len(values))
        value = values[0] if _yaml_bool(condition) else values[1]
    else:
        raise SubstitutionFailure(f'substitution {name!r}: not in the stand-ins')
    return value, i + 1


def frontend_param(text, configurations):
    """The value a <param value="text"> of an XML launch file gives the node (no type),
    with the launch `configurations` ({name: text}): see the module's docstring."""
    raw = _frontend_yaml(text)
    if isinstance(raw, list):
        return [_frontend_yaml(_substitute(str(item), configurations))
                if isinstance(item, str) and '$(' in item else item for item in raw]
    if isinstance(raw, str) and '$(' in raw:
        return _frontend_yaml(_substitute(raw, configurations))
    return raw


# --- running a description -----------------------------------------------------------

class Context:
    def __init__(self):
        self.launch_configurations = {}
        self.event_handlers = []     # registered by RegisterEventHandler, in order


def _absolute(namespace):
    return '/' + namespace.strip('/') if namespace else '/'


def _join(base, name):
    return base.rstrip('/') + '/' + name.lstrip('/')


def visit(description, arguments, context=None):
    """What `description` starts with the launch arguments `arguments` ({name: str}):
    (configurations, [(node, full name, evaluated parameters)]). Arguments are declared,
    event handlers registered (in `context`) and nodes made in order as launch visits
    them; a scoped group keeps its configurations (the pushed namespace) to itself."""
    context = context or Context()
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
            elif isinstance(entity, RegisterEventHandler):
                context.event_handlers.append(entity.event_handler)
            elif isinstance(entity, Action):
                pass
            else:
                raise TypeError(f'not a launch entity: {entity!r}')

    run(description.entities)
    return context.launch_configurations, started


class Script:
    """What a stand-in process does (there is no process): write `stderr` (text), then
    exit with `exits` by itself (None: it runs until a signal), or with `on_sigint` when
    it gets SIGINT (from launch or from the terminal)."""

    def __init__(self, stderr='', exits=None, on_sigint=0):
        self.stderr, self.exits, self.on_sigint = stderr, exits, on_sigint


class LaunchService:
    """launch_service.py's LaunchService.run for processes that are `Script`s: the
    description visited, every node executed (its handlers registered, as
    ExecuteLocal.execute does), then the events processed one at a time in order.
    `run(arguments, scripts, ctrl_c=False)`: scripts {executable: Script} (missing: one
    that runs until SIGINT and then exits 0); ctrl_c: the terminal's Ctrl-C once every
    process has started and before any ends by itself (SIGINT to the process group: each
    process gets it, and launch shuts down due_to_sigint). Returns the return code;
    `log` holds launch's lines as it prints them."""

    def __init__(self, *, argv=None, noninteractive=False, debug=False):
        self.noninteractive = noninteractive
        self.descriptions = []
        self.log = []

    def include_launch_description(self, description):
        self.descriptions.append(description)

    def run(self, arguments, scripts, ctrl_c=False):
        context = Context()
        nodes = []
        for description in self.descriptions:
            nodes += visit(description, arguments, context)[1]
        queue, running, shutting_down, return_code = [], {}, False, 0
        for k, (node, _, _) in enumerate(nodes, start=1):
            name = f'{node.executable}-{k}'
            details = {'action': node, 'name': name, 'cmd': [node.executable],
                       'cwd': None, 'env': None, 'pid': 1000 + k}
            running[id(node)] = (node, details, scripts.get(node.executable, Script()))
            if node.exit_handler is not None:
                context.event_handlers.append(node.exit_handler)
        for _node, details, _script in running.values():
            self.log.append(f"[INFO] [{details['name']}]: process started with pid "
                            f"[{details['pid']}]")
            queue.append(ProcessStarted(**details))

        ending = set()   # processes that have been given their exit code

        def end(key, code):
            if key in ending:
                return
            ending.add(key)
            _, details, script = running[key]
            if script.stderr:
                queue.append(ProcessIO(text=script.stderr.encode(), fd=2, **details))
            queue.append(('exit', key, code))

        def shut_down(event):
            nonlocal shutting_down
            if shutting_down:
                return
            shutting_down = True
            send = not event.due_to_sigint or self.noninteractive
            for key, (_node, details, script) in list(running.items()):
                if send:
                    self.log.append(f"[INFO] [{details['name']}]: sending signal 'SIGINT' "
                                    f"to process[{details['name']}]")
                    end(key, script.on_sigint)

        def process(event):
            for handler in tuple(context.event_handlers):
                if not handler.matches(event):
                    continue
                entities = handler.handle(event, context)
                entities = entities if isinstance(entities, collections.abc.Iterable) \
                    else (entities,)
                for entity in [e for e in entities if e is not None]:
                    if not isinstance(entity, Action):
                        raise RuntimeError('expected a LaunchDescriptionEntity from '
                                           f"event_handler, got '{entity}'")
                    if isinstance(entity, EmitEvent):
                        if isinstance(event, ProcessExited) and isinstance(entity, Shutdown):
                            self.log.append(f'[INFO] [launch]: process[{event.process_name}]'
                                            ' was required: shutting down launched system')
                        queue.append(ShutdownEvent(reason=entity.event[1]))

        if ctrl_c:
            self.log.append('[WARNING] [launch]: user interrupted with ctrl-c (SIGINT)')
            queue.append(ShutdownEvent(reason='ctrl-c (SIGINT)', due_to_sigint=True))
            for key, (_, _, script) in list(running.items()):
                end(key, script.on_sigint)
        while queue or running:
            if not queue:   # the next process that ends by itself, else SIGTERM (5 s on)
                waiting = [k for k in running if k not in ending]
                key = next((k for k in waiting if running[k][2].exits is not None), None)
                if key is not None:
                    end(key, running[key][2].exits)
                else:
                    for key in waiting:
                        end(key, -15)
                continue
            event = queue.pop(0)
            if isinstance(event, tuple):    # __execute_process: the process has ended
                _, key, code = event
                _, details, _ = running.pop(key)
                if code == 0:
                    self.log.append(f"[INFO] [{details['name']}]: process has finished "
                                    f"cleanly [pid {details['pid']}]")
                else:
                    self.log.append(f"[ERROR] [{details['name']}]: process has died [pid "
                                    f"{details['pid']}, exit code {code}, cmd "
                                    f"'{details['cmd'][0]}'].")
                event = ProcessExited(returncode=code, **details)
            if isinstance(event, ProcessIO):
                self.log += [f"[{event.process_name}] {line}"
                             for line in event.text.decode().splitlines()]
            try:
                process(event)
                if isinstance(event, ShutdownEvent):
                    shut_down(event)
            except Exception as error:  # noqa: BLE001 - as run_async
                self.log.append('[ERROR] [launch]: Caught exception in launch (see debug '
                                f'for traceback): {error}')
                shut_down(ShutdownEvent(reason=str(error)))
                return_code = 1
        return return_code


MODULES = {
    'launch': {'LaunchDescription': LaunchDescription},
    'launch.actions': {'DeclareLaunchArgument': DeclareLaunchArgument,
                       'GroupAction': GroupAction, 'Shutdown': Shutdown,
                       'EmitEvent': EmitEvent, 'ExecuteProcess': ExecuteProcess,
                       'RegisterEventHandler': RegisterEventHandler},
    'launch.conditions': {'IfCondition': IfCondition},
    'launch.event_handlers': {'OnProcessExit': OnProcessExit, 'OnProcessIO': OnProcessIO,
                              'OnProcessStart': OnProcessStart},
    'launch.substitutions': {'EqualsSubstitution': EqualsSubstitution,
                             'IfElseSubstitution': IfElseSubstitution,
                             'LaunchConfiguration': LaunchConfiguration,
                             'PathJoinSubstitution': PathJoinSubstitution,
                             'TextSubstitution': TextSubstitution},
    'launch_ros': {},
    'launch_ros.actions': {'Node': Node, 'PushRosNamespace': PushRosNamespace},
    'launch_ros.substitutions': {'FindPackageShare': FindPackageShare},
}
