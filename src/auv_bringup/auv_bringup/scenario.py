"""Scenarios: a run's complete parameter set, checked before anything starts.

A scenario file is a ROS 2 parameter file whose sections (``/**``, ``plant``, ``path``,
``guidance``, ``autopilot``, ``runner``, ``recorder``) override the defaults of
config/ (auv_common.params.DEFAULT_FILES). Every key of a scenario must exist in the
defaults and have the default's type; the packages then check meaning (ranges, paths).
The resolved scenario (defaults + overrides, one file) is what every node is started
with and what the bag records.
"""

import math
import os

import yaml

from auv_common.params import (QOS_OVERRIDE_PREFIX, ConfigError, check_qos_override,
                               default_files, merge_parameter_files, read_parameter_file)

NODES = ('plant', 'path', 'guidance', 'autopilot', 'recorder', 'replay', 'runner')
# Facts of the whole mission that several nodes read: one value, in /** only.
SHARED_ONLY = {'u_rd': "the mission's speed (the guidance tracks it, the path node checks "
                       'feasibility at it)',
               'mission.end_behaviour': "the mission's end", 'mission.loiter.radius':
               "the mission's end", 'mission.loiter.speed': "the mission's end"}
ALL_NODES = '/**'


class Scenario:
    """The resolved parameters of a run: {section: {dotted_name: value}}."""

    def __init__(self, sections, sources):
        self.sections = sections
        self.sources = list(sources)

    def node(self, name):
        """Parameters that node `name` gets: ``/**`` then its own section."""
        values = dict(self.sections.get(ALL_NODES, {}))
        values.update(self.sections.get(name, {}))
        return values

    @property
    def runner(self):
        return self.node('runner')

    @property
    def name(self):
        return str(self.runner['name'])

    def to_parameter_yaml(self):
        """The resolved scenario as one ROS 2 parameter file (text)."""
        tree = {}
        for section, values in self.sections.items():
            params = {}
            for dotted, value in sorted(values.items()):
                node = params
                *parents, leaf = dotted.split('.')
                for part in parents:
                    node = node.setdefault(part, {})
                node[leaf] = value
            # A node section applies to the node of that name in any namespace (the
            # graph's nodes live in /auv): rcl matches '/**/<name>'.
            key = section if section == ALL_NODES else f'{ALL_NODES}/{section}'
            tree[key] = {'ros__parameters': params}
        header = ''.join(f'# source: {os.path.basename(s)}\n' for s in self.sources)
        return header + yaml.safe_dump(tree, sort_keys=False, default_flow_style=None, width=100)

    def renamed(self, name):
        """This scenario with runner.name set to `name` (checked as a folder name)."""
        check_run_name(name, 'run name')
        sections = {k: dict(v) for k, v in self.sections.items()}
        sections.setdefault('runner', {})['name'] = str(name)
        return Scenario(sections, self.sources)

    def write(self, path):
        with open(path, 'w', encoding='utf-8') as stream:
            stream.write(self.to_parameter_yaml())
        return path


def _type_name(value):
    if isinstance(value, bool):
        return 'bool'
    if isinstance(value, int):
        return 'integer'
    if isinstance(value, float):
        return 'number'
    if isinstance(value, str):
        return 'string'
    if isinstance(value, list):
        return 'list'
    return type(value).__name__


def _check_value(path, section, key, value, default):
    """Raise ConfigError unless `value` has the type of `default`."""
    want, got = _type_name(default), _type_name(value)
    where = f'{path}: {section}.{key}'
    if want == 'number' and got == 'integer':
        return float(value)
    if want != got:
        raise ConfigError(f'{where}: expected {want}, got {got} ({value!r})')
    if want == 'number' and not math.isfinite(value):
        raise ConfigError(f'{where}: must be finite, got {value!r}')
    if want == 'list':
        if default and value:
            kind = _type_name(default[0])
            for i, item in enumerate(value):
                k = _type_name(item)
                if kind == 'number' and k == 'integer':
                    continue
                if k != kind:
                    raise ConfigError(f'{where}[{i}]: expected {kind}, got {k} ({item!r})')
                if k == 'number' and not math.isfinite(item):
                    raise ConfigError(f'{where}[{i}]: must be finite, got {item!r}')
            if kind == 'number':
                return [float(v) for v in value]
        if not value and default:
            raise ConfigError(f'{where}: must not be empty')
    return value


def scenario_paths(path):
    """The files of a scenario: None -> [], one path -> [path], a sequence -> list."""
    if path is None:
        return []
    if isinstance(path, (str, os.PathLike)):
        return [str(path)]
    return [str(p) for p in path]


def load_scenario(path=None, defaults=None, overrides=None):
    """Resolve a scenario: defaults, then the file at `path` (None: none; a list: several
    files, applied in order, later keys win, as several --params-file do), then
    `overrides` ({section: {key: value}}). Raises ConfigError naming the file and key."""
    default_paths = list(defaults or default_files())
    sections = merge_parameter_files(default_paths)
    known = {section: set(sections.get(ALL_NODES, {})) | set(values)
             for section, values in sections.items()}
    files = scenario_paths(path)
    layers = [(p, read_parameter_file(p)) for p in files]
    if overrides:
        layers.append(('overrides', overrides))
    for source, tree in layers:
        for section, values in tree.items():
            section = ALL_NODES if section == ALL_NODES else section.lstrip('/')
            if section != ALL_NODES and section not in NODES:
                raise ConfigError(f'{source}: unknown section {section!r} '
                                  f'(expected one of {(ALL_NODES,) + NODES})')
            for key, value in values.items():
                if key in SHARED_ONLY and section != ALL_NODES:
                    raise ConfigError(f'{source}: {section}.{key}: {SHARED_ONLY[key]}: set it '
                                      f'in /** (every node reads the same)')
                if key.startswith(QOS_OVERRIDE_PREFIX) and section != ALL_NODES:
                    sections.setdefault(section, {})[key] = check_qos_override(
                        key, value, f'{source}: {section}')
                    continue
                default = _default_for(sections, section, key)
                if default is None and key not in known.get(section, set()):
                    raise ConfigError(f'{source}: {section}.{key}: unknown parameter')
                sections.setdefault(section, {})[key] = _check_value(
                    source, section, key, value, default)
    scenario = Scenario(sections, default_paths + [s for s, _ in layers])
    validate(scenario, source=' + '.join(files) if files else 'defaults')
    return scenario


def _default_for(sections, section, key):
    if key in sections.get(section, {}):
        return sections[section][key]
    if key in sections.get(ALL_NODES, {}):
        return sections[ALL_NODES][key]
    if section == ALL_NODES:
        for values in sections.values():
            if key in values:
                return values[key]
    return None


def _check_plant(values):
    from auv_dynamics.plant_node import check_parameters
    if values.get('use_sim_time'):
        raise ConfigError('use_sim_time: must be false for the plant (it publishes /clock '
                          'and runs on the wall clock)')
    check_parameters(values, source='plant')


def _check_path(values):
    from auv_common.lockstep import check_health_period
    from auv_path.parameters import check_parameters
    check_health_period(values, 'path')
    try:
        check_parameters(values)
    except ConfigError as error:
        raise ConfigError(f'path: {error}') from None


def _check_guidance(values):
    from auv_common.lockstep import check_health_period
    from auv_guidance.laws import make_guidance
    check_health_period(values, 'guidance')
    make_guidance(values['law'], values, source='guidance')


def _check_autopilot(values):
    from auv_controller.autopilot_node import check_parameters
    check_parameters(values, source='autopilot')


def _check_recorder(values):
    from auv_bag.recorder_node import check_parameters
    check_parameters(values, source='recorder')


def _check_replay(values):
    from auv_bag.playback import check_parameters
    check_parameters(values, source='replay')


def _check_mission(values):
    from auv_common.mission import MissionEnd
    MissionEnd.from_parameters(values, 'mission')


def _check_sync_mode(values):
    from auv_common.sync import MODES
    if values['sync_mode'] not in MODES:
        raise ConfigError(f'sync_mode: must be one of {MODES}, got {values["sync_mode"]!r}')


# (section, callable(values) raising ConfigError / ValueError): the checks each node
# makes of its parameters at start, run on the resolved scenario before anything starts.
VALIDATORS = [(ALL_NODES, _check_sync_mode), (ALL_NODES, _check_mission),
              ('plant', _check_plant), ('path', _check_path),
              ('guidance', _check_guidance), ('autopilot', _check_autopilot),
              ('recorder', _check_recorder), ('replay', _check_replay)]


def check_run_name(name, where):
    """ConfigError unless `name` can be a run's folder name (non-empty, no / or \\)."""
    if not str(name).strip() or any(c in str(name) for c in '/\\\0'):
        raise ConfigError(f'{where}: must be a non-empty folder name without / or \\, '
                          f'got {name!r}')


def validate(scenario, source):
    """Check the meaning of the resolved parameters; errors name the source file."""
    runner = scenario.runner
    for key in ('duration', 'startup_timeout', 'stall_timeout', 'progress_period',
                'discovery_time'):
        if not runner[key] > 0.0:
            raise ConfigError(f'{source}: runner.{key}: must be > 0, got {runner[key]}')
    if not 0 <= runner['recorder_nice'] <= 19:
        raise ConfigError(f'{source}: runner.recorder_nice: must be in 0..19, got '
                          f'{runner["recorder_nice"]}')
    check_run_name(runner['name'], f'{source}: runner.name')
    period = scenario.node('plant')['control_period']
    if not period > 0.0:
        raise ConfigError(f'{source}: control_period: must be > 0, got {period}')
    for section, check in VALIDATORS:
        values = scenario.node(section) if section != ALL_NODES else \
            scenario.sections.get(ALL_NODES, {})
        try:
            check(values)
        except ConfigError as error:
            raise ConfigError(f'{source}: {error}') from None
        except (ValueError, TypeError, ArithmeticError) as error:
            raise ConfigError(f'{source}: {section}: {error}') from None
