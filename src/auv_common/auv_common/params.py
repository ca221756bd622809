"""ROS 2 parameter files: read them, merge them, and find the project's defaults.

A parameter file is YAML ``{node_name: {ros__parameters: {...}}}``; ``/**`` applies to
every node. Nested dictionaries are flattened to dotted names (``vehicle.X_uu``), as
ROS 2 does. The defaults of every parameter are in the repository's config/ (installed
to share/auv_common/config): `DEFAULT_FILES`, read in that order.
"""

import collections
import copy
import math
import os
import re
import sys

import yaml
from ament_index_python.packages import PackageNotFoundError, get_package_share_directory

from auv_common import SETUP_HINT
from auv_common.cli import did_you_mean
from auv_common.errors import ConfigError
from auv_common.files import FileProblem, read_bounded
from auv_common.vehicle import VehicleParams

# One file per node plus the vehicle and the settings every node shares.
DEFAULT_FILES = ('remus100.yaml', 'run.yaml', 'plant.yaml', 'path.yaml', 'guidance.yaml',
                 'autopilot.yaml', 'recording.yaml', 'ident.yaml')




def similar_file(path):
    """' (did you mean FOLDER/NAME?)' for the file of `path`'s folder whose name is
    closest to the missing one (a typo), else ''."""
    folder = os.path.dirname(str(path)) or '.'
    try:
        names = sorted(os.listdir(folder))
    except OSError:
        return ''
    hint = did_you_mean(os.path.basename(str(path)), names)
    return hint.replace('mean ', f'mean {os.path.join(os.path.dirname(str(path)), "")}', 1) \
        if hint else ''


def config_dir():
    """The installed config/ directory (share/auv_common/config). Without the built
    workspace on AMENT_PREFIX_PATH (a shell that did not source scripts/env.sh) the
    process ends with one line saying so, exit code 2."""
    try:
        return os.path.join(get_package_share_directory('auv_common'), 'config')
    except (PackageNotFoundError, OSError):  # OSError: AMENT_PREFIX_PATH unset or empty
        print(f'auv: the installed config/ is not found (no auv_common on '
              f'AMENT_PREFIX_PATH): {SETUP_HINT}', file=sys.stderr, flush=True)
        raise SystemExit(2) from None


def default_files():
    """Paths of the default parameter files, in the order they are applied."""
    return [os.path.join(config_dir(), name) for name in DEFAULT_FILES]


def flatten(tree, prefix=''):
    """Nested dict to {dotted.name: value}."""
    flat = {}
    for key, value in tree.items():
        name = f'{prefix}{key}'
        if isinstance(value, dict):
            flat.update(flatten(value, name + '.'))
        else:
            flat[name] = value
    return flat


# What the project's YAML reader takes (read_yaml, parse_yaml): parameter files are small
# (config/ files are a few kB), nested a few levels, and written without aliases.
MAX_FILE_BYTES = 4 * 1024 * 1024
MAX_DEPTH = 64
INT64 = (-2 ** 63, 2 ** 63 - 1)   # the range of a ROS 2 integer parameter

# Plain scalars as rcl reads them (rcl_yaml_param_parser: strtoll, then strtod, else a
# string), not as YAML 1.1 does: `1e3` and `1.0e308` are numbers (YAML 1.1: strings), so
# are `inf`, `nan` and hex floats (`0x1p3`); `1_000`, `1:30` (sexagesimal), `0b101` and
# dates are strings (YAML 1.1: numbers, dates), and so is a number beyond the range of a
# double (`1e309`, `1e-400`: strtod's ERANGE); `y` and `n` are booleans, `~` and `null`
# strings. An integer beyond int64 stays an integer here (rcl: a double, read as a
# decimal) so that the loader can refuse it naming the key.
_INT = re.compile(r'^[-+]?(?:0[xX][0-9a-fA-F]+|0[0-7]*|[1-9][0-9]*)$')
_FLOAT = re.compile(r'^(?:[-+]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][-+]?[0-9]+)?'
                    r'|[-+]?0[xX](?:[0-9a-fA-F]+\.?[0-9a-fA-F]*|\.[0-9a-fA-F]+)[pP][-+]?[0-9]+'
                    r'|[-+]?(?:[iI][nN][fF](?:[iI][nN][iI][tT][yY])?|[nN][aA][nN])'
                    r'|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$')
_BOOL = re.compile(r'^(?:[yY]|yes|Yes|YES|true|True|TRUE|on|On|ON'
                   r'|[nN]|no|No|NO|false|False|FALSE|off|Off|OFF)$')
_TRUE = ('y', 'yes', 'true', 'on')
_NULL = re.compile(r'^$')   # only an empty value; rcl reads `~` and `null` as strings
_INT_TAG, _FLOAT_TAG = 'tag:yaml.org,2002:int', 'tag:yaml.org,2002:float'
_BOOL_TAG, _NULL_TAG = 'tag:yaml.org,2002:bool', 'tag:yaml.org,2002:null'


class _ParameterLoader(yaml.SafeLoader):
    """yaml.SafeLoader reading scalars as rcl does, refusing aliases (rcl refuses them:
    "Will not support aliasing"; so no alias bomb) and nesting deeper than MAX_DEPTH
    (no RecursionError)."""

    def __init__(self, stream):
        super().__init__(stream)
        self._depth = 0

    def compose_node(self, parent, index):
        if self.check_event(yaml.AliasEvent):
            raise yaml.composer.ComposerError(
                None, None, 'aliases (*name) are not supported (rcl refuses them too): '
                'write the value', self.peek_event().start_mark)
        event = self.peek_event()
        if getattr(event, 'tag', None) is not None:
            raise yaml.composer.ComposerError(
                None, None, f'explicit tags ({event.tag}) are not supported (rcl ignores '
                'them)', event.start_mark)
        if self._depth >= MAX_DEPTH:
            raise yaml.composer.ComposerError(
                None, None, f'nested deeper than {MAX_DEPTH} levels',
                self.peek_event().start_mark)
        self._depth += 1
        try:
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def construct_yaml_bool(self, node):
        return self.construct_scalar(node).lower() in _TRUE

    def construct_yaml_int(self, node):
        text = self.construct_scalar(node)
        digits = text.lstrip('+-')
        sign = -1 if text.startswith('-') else 1
        if digits[:2] in ('0x', '0X'):
            return sign * int(digits[2:], 16)
        return sign * int(digits, 8 if len(digits) > 1 and digits[0] == '0' else 10)

    def construct_yaml_float(self, node):
        text = self.construct_scalar(node)
        plain = text.lower().lstrip('+-')
        if plain.startswith('.') and plain[1:] in ('inf', 'nan'):
            return super().construct_yaml_float(node)
        value = float.fromhex(text) if 'x' in plain else float(text)
        mantissa = plain.split('p' if 'x' in plain else 'e')[0]
        if math.isinf(value) and not plain.startswith('inf') or \
                abs(value) < sys.float_info.min and mantissa.strip('0.x'):
            return text   # out of the range of a double: rcl's strtod fails, a string
        return value


# Only these implicit types (YAML 1.1's timestamps, merge keys and `=` are strings).
_ParameterLoader.yaml_implicit_resolvers = {}
_ParameterLoader.add_implicit_resolver(_NULL_TAG, _NULL, [''])
_ParameterLoader.add_implicit_resolver(_BOOL_TAG, _BOOL, list('yYnNtTfFoO'))
_ParameterLoader.add_implicit_resolver(_INT_TAG, _INT, list('-+0123456789'))
_ParameterLoader.add_implicit_resolver(_FLOAT_TAG, _FLOAT, list('-+0123456789.iInN'))
_ParameterLoader.add_constructor(_BOOL_TAG, _ParameterLoader.construct_yaml_bool)
_ParameterLoader.add_constructor(_INT_TAG, _ParameterLoader.construct_yaml_int)
_ParameterLoader.add_constructor(_FLOAT_TAG, _ParameterLoader.construct_yaml_float)


def _yaml_problem(error):
    """A YAML error in one line: the problem and where."""
    if isinstance(error, yaml.MarkedYAMLError):
        mark = error.problem_mark or error.context_mark
        problem = error.problem or error.context or 'error'
        where = f' at line {mark.line + 1}, column {mark.column + 1}' if mark else ''
        context = f' ({error.context})' if error.context and error.problem else ''
        return ' '.join(f'{problem}{context}{where}'.split())
    return ' '.join(str(error).split())


def parse_yaml(text, source):
    """The YAML document of `text` read as rcl reads a parameter file (see
    _ParameterLoader); ConfigError naming `source` for invalid YAML."""
    try:
        return yaml.load(text, Loader=_ParameterLoader)  # noqa: S506 (a SafeLoader)
    except yaml.YAMLError as error:
        raise ConfigError(f'{source}: not valid YAML: {_yaml_problem(error)}') from None
    except (ValueError, TypeError, OverflowError) as error:  # an explicit tag: !!int x
        raise ConfigError(f'{source}: not valid YAML: {" ".join(str(error).split())}') \
            from None


def read_yaml(path):
    """The YAML document of a file, read as rcl reads a parameter file (parse_yaml);
    ConfigError naming the file if it cannot be read, is not a regular file (a FIFO would
    block), is larger than MAX_FILE_BYTES, is not UTF-8 text or is not valid YAML."""
    try:
        data = read_bounded(path, MAX_FILE_BYTES, 'a parameter file')
    except FileProblem as error:
        hint = '' if os.path.lexists(path) else similar_file(path)
        raise ConfigError(f'{error}{hint}') from None
    if (path, data) in _PARSED:
        _PARSED.move_to_end((path, data))
        return copy.deepcopy(_PARSED[path, data])
    try:
        text = data.decode('utf-8')
    except UnicodeDecodeError as error:
        raise ConfigError(f'{path}: not UTF-8 text ({error.reason} at byte '
                          f'{error.start})') from None
    tree = parse_yaml(text, path)
    _PARSED[path, data] = tree
    while len(_PARSED) > PARSED_FILES:
        _PARSED.popitem(last=False)
    return copy.deepcopy(tree)


# The documents read_yaml parsed, by file and content (a Monte Carlo sweep loads the same
# scenario files for every run, and parsing them was most of a compiled run's time): a
# file read again with the same bytes is not parsed again; a changed file is.
_PARSED = collections.OrderedDict()
PARSED_FILES = 64


# The key of a scenario file that names the file(s) it builds on (auv_bringup.scenario).
# rcl does not know it: a file that has it is refused by a node at start.
EXTENDS = 'extends'


def read_scenario_file(path):
    """(extends, nodes) of a parameter file that may build on others: `extends` the list of
    the paths its top-level ``extends:`` names, as written (a string or a list of
    strings; [] without it), `nodes` as read_parameter_file."""
    tree = read_yaml(path)
    if tree is None:
        return [], {}
    if not isinstance(tree, dict):
        raise ConfigError(f'{path}: top level must map node names to parameters')
    extends = tree.pop(EXTENDS, [])
    if isinstance(extends, str):
        extends = [extends]
    if not isinstance(extends, list) or not all(isinstance(e, str) and e.strip()
                                                for e in extends):
        raise ConfigError(f'{path}: {EXTENDS}: expected a file name or a list of file '
                          f'names, got {extends!r}')
    nodes = {}
    for node, body in tree.items():
        if not isinstance(body, dict) or set(body) != {'ros__parameters'}:
            raise ConfigError(f'{path}: {node}: expected exactly one key ros__parameters')
        params = body['ros__parameters']
        if params is None:
            params = {}
        if not isinstance(params, dict):
            raise ConfigError(f'{path}: {node}.ros__parameters must be a mapping')
        name = str(node)
        if name.startswith('/**/'):  # '/**/plant' is the node 'plant' in any namespace
            name = name[len('/**/'):]
        nodes[name] = flatten(params)
    return extends, nodes


def read_parameter_file(path):
    """{node_name: {dotted_name: value}} of one ROS 2 parameter file.

    Raises ConfigError naming the file for YAML errors and for a layout that is not
    ``node: {ros__parameters: {...}}`` (also for ``extends:``, which only the scenario
    loader reads).
    """
    extends, nodes = read_scenario_file(path)
    if extends:
        raise ConfigError(f'{path}: {EXTENDS}: only a scenario file (auv_bringup.scenario) '
                          'may build on another')
    return nodes


def merge_parameter_files(paths):
    """Merge files in order (later wins): {node_name: {name: value}}."""
    merged = {}
    for path in paths:
        for node, params in read_parameter_file(path).items():
            merged.setdefault(node, {}).update(params)
    return merged


def parameters_for(node_name, merged):
    """The parameters a node named `node_name` gets from merged files: ``/**`` then its own."""
    values = dict(merged.get('/**', {}))
    values.update(merged.get(node_name, {}))
    values.update(merged.get('/' + node_name.lstrip('/'), {}))
    return values


def node_defaults(node_name):
    """The defaults of a node, from the installed config files."""
    return parameters_for(node_name, merge_parameter_files(default_files()))


def vehicle_from_parameters(values, source='vehicle parameters'):
    """The VehicleParams from a node's flat parameters (the `vehicle.` ones)."""
    prefix = 'vehicle.'
    return VehicleParams.from_dict(
        {k[len(prefix):]: v for k, v in values.items() if k.startswith(prefix)}, source)


# ROS 2's QoS overrides (rclpy QoSOverridingOptions): parameters
# qos_overrides.<absolute topic>.<publisher|subscription>[_<id>].<policy> of a node.
QOS_OVERRIDE_PREFIX = 'qos_overrides.'
QOS_POLICY_VALUES = {'reliability': ('reliable', 'best_effort', 'system_default'),
                     'history': ('keep_last', 'keep_all', 'system_default'),
                     'durability': ('volatile', 'transient_local', 'system_default'),
                     'liveliness': ('automatic', 'manual_by_topic', 'system_default')}
QOS_POLICY_NUMBERS = ('depth',)


def check_qos_override(key, value, where):
    """ConfigError (naming `where` and the key) unless `key` is a well-formed QoS
    override parameter and `value` a value of its policy."""
    rest = key[len(QOS_OVERRIDE_PREFIX):]
    topic, _, tail = rest.rpartition('.')
    topic, _, entity = topic.rpartition('.')
    policy = tail
    if not topic.startswith('/') or not entity.startswith(('publisher', 'subscription')):
        raise ConfigError(f'{where}: {key}: expected qos_overrides.<absolute topic>.'
                          '<publisher|subscription>.<policy>')
    if policy in QOS_POLICY_VALUES:
        if value not in QOS_POLICY_VALUES[policy]:
            raise ConfigError(f'{where}: {key}: must be one of {QOS_POLICY_VALUES[policy]}, '
                              f'got {value!r}')
    elif policy in QOS_POLICY_NUMBERS:
        if isinstance(value, bool) or not isinstance(value, int) or value < 0:
            raise ConfigError(f'{where}: {key}: must be an integer >= 0, got {value!r}')
    else:
        raise ConfigError(f'{where}: {key}: unknown QoS policy {policy!r} (expected one of '
                          f'{sorted([*QOS_POLICY_VALUES, *QOS_POLICY_NUMBERS])})')
    return value
