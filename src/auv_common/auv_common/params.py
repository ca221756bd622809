"""ROS 2 parameter files: read them, merge them, and find the project's defaults.

A parameter file is YAML ``{node_name: {ros__parameters: {...}}}``; ``/**`` applies to
every node. Nested dictionaries are flattened to dotted names (``vehicle.X_uu``), as
ROS 2 does. The defaults of every parameter are in the repository's config/ (installed
to share/auv_common/config): `DEFAULT_FILES`, read in that order.
"""

import os

import yaml

# One file per node plus the vehicle and the settings every node shares.
DEFAULT_FILES = ('remus100.yaml', 'run.yaml', 'plant.yaml', 'path.yaml', 'guidance.yaml',
                 'autopilot.yaml', 'recording.yaml')


class ConfigError(ValueError):
    """A parameter file or value is wrong; the message names the file and the key."""


def config_dir():
    """The installed config/ directory (share/auv_common/config)."""
    from ament_index_python.packages import get_package_share_directory
    return os.path.join(get_package_share_directory('auv_common'), 'config')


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


# libyaml's safe loader where PyYAML has it (the same documents, ~10x faster: every node
# reads config/ at start); the pure-Python one otherwise.
SAFE_LOADER = getattr(yaml, 'CSafeLoader', yaml.SafeLoader)


def read_yaml(path):
    """The YAML document of a file; ConfigError naming the file if it cannot be read,
    is not UTF-8 text or is not valid YAML."""
    try:
        with open(path, encoding='utf-8') as stream:
            return yaml.load(stream, Loader=SAFE_LOADER)
    except OSError as error:
        raise ConfigError(f'{path}: cannot read: {error.strerror}') from None
    except yaml.YAMLError as error:
        raise ConfigError(f'{path}: not valid YAML: {error}') from None
    except UnicodeDecodeError as error:
        raise ConfigError(f'{path}: not UTF-8 text ({error.reason} at byte '
                          f'{error.start})') from None


def read_parameter_file(path):
    """{node_name: {dotted_name: value}} of one ROS 2 parameter file.

    Raises ConfigError naming the file for YAML errors and for a layout that is not
    ``node: {ros__parameters: {...}}``.
    """
    tree = read_yaml(path)
    if tree is None:
        return {}
    if not isinstance(tree, dict):
        raise ConfigError(f'{path}: top level must map node names to parameters')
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
    from auv_common.vehicle import VehicleParams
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
