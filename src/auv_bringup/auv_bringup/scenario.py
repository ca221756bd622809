"""Scenarios: a run's complete parameter set, checked before anything starts.

A scenario file is a ROS 2 parameter file whose sections (``/**``, ``plant``, ``path``,
``guidance``, ``autopilot``, ``runner``, ``recorder``) override the defaults of
config/ (auv_common.params.DEFAULT_FILES). Every key of a scenario must exist in the
defaults and have the default's type; the packages then check meaning (ranges, paths).
The resolved scenario (defaults + overrides, one file) is what every node is started
with and what the bag records.
"""

import argparse
import glob
import os
import sys
import unicodedata

import yaml

from auv_bag import playback, recorder_node
from auv_bringup import live_view_node
from auv_common import navigation
from auv_common.cli import description, did_you_mean
from auv_common.mission import MissionEnd
from auv_common.params import (EXTENDS, INT64, QOS_OVERRIDE_PREFIX, ConfigError,
                               check_qos_override, config_dir, default_files,
                               merge_parameter_files, read_scenario_file, similar_file)
from auv_common.schema import BOOL, INT, POSITIVE, STR, Schema, Spec, number
from auv_common.sync import MODES
from auv_controller import autopilot, autopilot_node
from auv_dynamics import plant_node
from auv_guidance import guidance_node, laws
from auv_ident import maneuvers_node
from auv_path import path_node
from auv_path import parameters as path_parameters

NODES = ('plant', 'path', 'guidance', 'autopilot', 'recorder', 'replay', 'runner', 'maneuvers',
         'live_view')
# Facts of the whole mission that several nodes read: one value, in /** only (a node
# section that sets one is refused, whatever the value: the nodes would disagree).
SHARED_ONLY = {'u_rd': "the mission's speed (the guidance tracks it, the path node checks "
                       'feasibility at it)',
               'control_period': 'the period of every instant (the plant steps by it, the '
                                 'other nodes integrate their laws with it)',
               'sync_mode': 'how every node matches its inputs',
               'mission.end_behaviour': "the mission's end", 'mission.loiter.radius':
               "the mission's end", 'mission.loiter.speed': "the mission's end",
               **{key: 'the navigation filter every node runs alike'
                  for key in navigation.PARAMETERS}}
ALL_NODES = '/**'

# The runner's parameters (config/run.yaml, section runner; auv_bringup.run reads them):
# what a run is. runner.name is also checked as a folder name (check_run_name).
RUNNER = Schema({
    'name': Spec('run name, also the name of its folder under the output folder and of '
                 'its bag', kind=STR),
    'description': Spec('what the run is, one line (the report and the bag say it)', kind=STR),
    'duration': Spec('simulated time after which the run ends', 's', **POSITIVE),
    'stop_at_path_end': Spec('also end the run when the virtual target reaches the end of '
                             'the path', kind=BOOL),
    'record': Spec('record every topic to a rosbag2 (MCAP) folder', kind=BOOL),
    'startup_timeout': Spec('wall time for the graph to take its first step', 's',
                            **POSITIVE),
    'stall_timeout': Spec('wall time without a step before the run is declared stalled, '
                          'naming the node that holds it up', 's', **POSITIVE),
    'progress_period': Spec('wall time between progress lines', 's', **POSITIVE),
    'discovery_time': Spec('wall time the runner waits for discovery on its ROS domain '
                           'before it starts anything', 's', **POSITIVE),
    'parameter_services': Spec('the nodes the runner starts offer the ROS 2 parameter '
                               'services (what `ros2 param` uses)', kind=BOOL),
    'recorder_nice': Spec('niceness increment of the recorder process', kind=INT, low=0,
                          high=19),
    'view': Spec('also start enu_view (the graph in ENU/FLU for RViz and Foxglove)',
                 kind=BOOL),
    'live': Spec("also start live_view (the graph's topics on a Foxglove WebSocket)",
                 kind=BOOL),
})


def check_runner(values, source):
    """ConfigError '<source>: runner.<key>: must be ...' for the first runner parameter
    of `values` outside its Spec (RUNNER), then runner.name as a folder name."""
    for name, spec in RUNNER.items():
        if name in values:
            spec.check(values[name], f'{source}: runner.{name}:')
    check_run_name(values['name'], f'{source}: runner.name')


def registered_laws(section):
    """The parameters of the laws registered for `section` ('guidance', 'autopilot') now,
    those registered at run time included (auv_guidance.laws.register,
    auv_controller.autopilot.register): a Schema, empty for another section."""
    registry = {'guidance': laws.REGISTRY, 'autopilot': autopilot.REGISTRY}.get(section)
    return Schema() if registry is None else Schema.of_laws(registry)


class Scenario:
    """The resolved parameters of a run: {section: {dotted_name: value}}; `sources` the
    files applied in order (defaults first), `origins` {(section, key): source} of every
    value that a scenario file (not config/) set, `extended_by` {base: the file that
    extends it}."""

    def __init__(self, sections, sources, origins=None, extended_by=None):
        self.sections = sections
        self.sources = list(sources)
        self.origins = dict(origins or {})
        self.extended_by = dict(extended_by or {})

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
        """runner.name, checked again (a folder under the output folder: it must never
        reach outside it, also when a caller changed the sections)."""
        name = self.runner['name']
        check_run_name(name, 'runner.name')
        return name

    def to_parameter_yaml(self):
        """The resolved scenario as one ROS 2 parameter file (text): every value, and in
        its header the files it was resolved from and which file set which key."""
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
        return self.provenance() + yaml.safe_dump(tree, sort_keys=False,
                                                  default_flow_style=None, width=100)

    def provenance(self):
        """Comment lines: the sources in order, then the keys each scenario file set."""
        lines = []
        for source in self.sources:
            by = self.extended_by.get(source)
            lines.append(f'# source: {_shown(source)}'
                         + (f' (extended by {_shown(by)})' if by else ''))
        setters = dict.fromkeys(self.sources + list(self.origins.values()))
        for source in setters:
            keys = [f'{sec}.{key}' for (sec, key), src in self.origins.items() if src == source]
            if keys:
                lines.append(f'# set by {_shown(source)}: {", ".join(keys)}')
        return ''.join(' '.join(line.split()) + '\n' for line in lines)

    def renamed(self, name):
        """This scenario with runner.name set to `name` (checked as a folder name)."""
        check_run_name(name, 'run name')
        sections = {k: dict(v) for k, v in self.sections.items()}
        sections.setdefault('runner', {})['name'] = str(name)
        origins = dict(self.origins)
        origins[('runner', 'name')] = '--name'
        return Scenario(sections, self.sources, origins, self.extended_by)

    def write(self, path):
        with open(path, 'w', encoding='utf-8') as stream:
            stream.write(self.to_parameter_yaml())
        return path


def _shown(source):
    """A source as the header names it: relative to config/ for the shipped files
    (`scenarios/paper_method1.yaml`), the path as given otherwise."""
    text = str(source)
    root = _config_root()
    return os.path.relpath(text, root) if text.startswith(root) else text


def _config_root():
    try:
        return os.path.join(config_dir(), '')
    except (LookupError, ValueError):
        return os.sep + '\0'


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


def _as_number(where, value):
    """An integer given for a number: the float. Beyond int64 refused (rcl would read it
    as a double, and a leading 0 as decimal where YAML says octal: ambiguous)."""
    return float(_check_integer(where, value))


def _check_integer(where, value):
    if not INT64[0] <= value <= INT64[1]:
        raise ConfigError(f'{where}: {value} is out of the range of a ROS 2 integer '
                          f'parameter ({INT64[0]}..{INT64[1]})')
    return value


def _check_value(path, section, key, value, default):
    """Raise ConfigError unless `value` has the type of `default`."""
    want, got = _type_name(default), _type_name(value)
    where = f'{path}: {section}.{key}'
    if want == 'number' and got == 'integer':
        return _as_number(where, value)
    if want in ('number', 'integer') and got == 'bool':   # the project's line for it
        number(value, where, integer=want == 'integer')
    if want != got:
        raise ConfigError(f'{where}: expected {want}, got {got} ({value!r})')
    if want == 'integer':
        return _check_integer(where, value)
    if want == 'number':
        number(value, f'{where}:')   # finite
    if want == 'list':
        kinds = {_type_name(item) for item in value}
        if kinds == {'integer', 'number'} and path != OVERRIDES:  # rcl reads files only
            raise ConfigError(f'{where}: a list mixes integers and numbers (rcl refuses it: '
                              'write 2.0 for 2)')
        if default and value:
            kind = _type_name(default[0])
            for i, item in enumerate(value):
                k = _type_name(item)
                if kind == 'number' and k == 'integer':
                    _as_number(f'{where}[{i}]', item)
                    continue
                if k != kind:
                    raise ConfigError(f'{where}[{i}]: expected {kind}, got {k} ({item!r})')
                if k == 'number':
                    number(item, f'{where}[{i}]:')   # finite
                if k == 'integer':
                    _check_integer(f'{where}[{i}]', item)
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


# The source of load_scenario's `overrides` (values from code, not from a file).
OVERRIDES = 'overrides'
# How many files an `extends` chain may hold (a longer one is a mistake, not a design).
MAX_EXTENDS = 16


def scenario_layers(path, chain=()):
    """[(file, {section: {key: value}}, extended_by)] of a scenario file: the files it
    `extends` (relative to its own folder; each resolved the same way, in order) before
    the file itself. ConfigError for a cycle (naming the chain), for a chain longer than
    MAX_EXTENDS and for a file that cannot be read."""
    real = os.path.realpath(path)
    names = [os.path.basename(c) for c in chain]
    if real in chain:
        cycle = ' -> '.join(names[list(chain).index(real):] + [os.path.basename(real)])
        raise ConfigError(f'{path}: {EXTENDS}: cycle: {cycle}')
    if len(chain) >= MAX_EXTENDS:
        raise ConfigError(f'{path}: {EXTENDS}: more than {MAX_EXTENDS} files in the chain '
                          f'({" -> ".join(names)} -> ...)')
    bases, tree = read_scenario_file(path)
    layers = []
    for base in bases:
        base_path = os.path.normpath(os.path.join(os.path.dirname(str(path)),
                                                  os.path.expanduser(base)))
        if not os.path.exists(base_path):
            raise ConfigError(f'{path}: {EXTENDS}: {base}: no such file ({base_path})'
                              f'{similar_file(base_path)}')
        for layer in scenario_layers(base_path, chain + (real,)):
            layers.append(layer if layer[2] else (layer[0], layer[1], str(path)))
    layers.append((str(path), tree, None))
    return layers


def load_scenario(path=None, defaults=None, overrides=None):
    """Resolve a scenario: defaults, then the file at `path` (None: none; a list: several
    files, applied in order, later keys win, as several --params-file do; each file after
    the files it `extends`), then `overrides` ({section: {key: value}}). Raises
    ConfigError naming the file and key."""
    default_paths = list(defaults or default_files())
    sections = merge_parameter_files(default_paths)
    known = {section: set(sections.get(ALL_NODES, {})) | set(values)
             for section, values in sections.items()}
    registered = {section: registered_laws(section) for section in ('guidance', 'autopilot')}
    files = scenario_paths(path)
    layers = [layer for p in files for layer in scenario_layers(p)]
    if overrides:
        layers.append((OVERRIDES, overrides, None))
    origins = {}
    for source, tree, _ in layers:
        for section, values in tree.items():
            section = ALL_NODES if section == ALL_NODES else section.lstrip('/')
            if section != ALL_NODES and section not in NODES:
                raise ConfigError(f'{source}: unknown section {section!r} '
                                  f'(expected one of {(ALL_NODES,) + NODES})'
                                  f'{did_you_mean(section, NODES)}')
            for key, value in values.items():
                origins[(section, key)] = source
                if key in SHARED_ONLY and section != ALL_NODES:
                    raise ConfigError(f'{source}: {section}.{key}: {SHARED_ONLY[key]}: set it '
                                      f'in /** (every node reads the same)')
                if key.startswith(QOS_OVERRIDE_PREFIX) and section != ALL_NODES:
                    sections.setdefault(section, {})[key] = check_qos_override(
                        key, value, f'{source}: {section}')
                    continue
                default = _default_for(sections, section, key)
                if default is None and key not in known.get(section, set()):
                    sections.setdefault(section, {})[key] = _check_registered(
                        source, section, key, value, known, registered)
                    continue
                sections.setdefault(section, {})[key] = _check_value(
                    source, section, key, value, default)
    scenario = Scenario(sections, default_paths + [s for s, _, _ in layers], origins,
                        {s: by for s, _, by in layers if by})
    validate(scenario, source=' + '.join(files) if files else 'defaults')
    return scenario


def _check_registered(source, section, key, value, known, registered):
    """The value of a key config/ has no default of: a parameter of a law registered at
    run time, checked by its Spec; else ConfigError 'unknown parameter'."""
    spec = registered.get(section, Schema()).spec(key)
    if spec is None:
        names = known.get(section, set()) | set(registered.get(section, ()))
        raise ConfigError(f'{source}: {section}.{key}: unknown parameter'
                          f'{did_you_mean(key, names)}')
    return spec.check(value, f'{source}: {section}.{key}')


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


# The facts of the whole run the loader checks in /** itself (the nodes check them too).
SHARED = Schema({
    'control_period': Spec('the period of every instant', 's', **POSITIVE),
    'sync_mode': Spec('how every node matches its inputs', kind=STR, choices=MODES),
})


def _check_shared(values, _source):
    """ConfigError 'control_period: must be ...' / 'sync_mode: must be ...' (SHARED)."""
    for name, spec in SHARED.items():
        spec.check(values[name], f'{name}:')


# (section, check(values, source), source): the start-up check of each node (the one its
# configure calls) and of the run's shared facts, on the resolved scenario before
# anything starts.
VALIDATORS = [(ALL_NODES, _check_shared, ''),
              (ALL_NODES, MissionEnd.from_parameters, 'mission'),
              (ALL_NODES, navigation.NavigationSettings.from_parameters, 'navigation'),
              ('plant', plant_node.check_parameters, 'plant'),
              ('path', path_node.check_parameters, 'path'),
              ('guidance', guidance_node.check_parameters, 'guidance'),
              ('autopilot', autopilot_node.check_parameters, 'autopilot'),
              ('recorder', recorder_node.check_parameters, 'recorder'),
              ('replay', playback.check_parameters, 'replay'),
              ('maneuvers', maneuvers_node.check_parameters, 'maneuvers'),
              ('live_view', live_view_node.check_parameters, 'live_view')]


# The longest file name of the file systems a run's folder lives on (NAME_MAX, bytes).
NAME_MAX = 255


def check_run_name(name, where):
    """ConfigError unless `name` is a single safe path component, the name of a run's
    folder under the output folder: a non-empty string of at most NAME_MAX bytes (UTF-8),
    not `.` or `..`, without / or \\, control characters or surrounding blanks."""
    text = name if isinstance(name, str) else None
    problem = None
    if text is None:
        problem = f'must be a string, got {type(name).__name__}'
    elif not text.strip():
        problem = 'must not be empty'
    elif text in ('.', '..'):
        problem = 'must not be . or .., which name the output folder or its parent'
    elif any(c in text for c in '/\\'):
        problem = 'must not contain / or \\'
    elif any(unicodedata.category(c) in ('Cc', 'Cf', 'Zl', 'Zp') for c in text):
        problem = 'must not contain control characters'
    elif text != text.strip():
        problem = 'must not start or end with blanks'
    elif len(text.encode('utf-8')) > NAME_MAX:
        problem = (f'must be at most {NAME_MAX} bytes (a file name), has '
                   f'{len(text.encode("utf-8"))}')
    if problem:
        shown = repr(name) if text is None else repr(text if len(text) <= 40
                                                     else text[:40] + '...')
        raise ConfigError(f'{where}: {problem} (a run name is one folder name), got {shown}')


# The shortest period of the graph's periodic work (wall s): a mistyped 1e-9 would make
# a node send /diagnostics or poll the graph as fast as it can and flood the others.
MIN_PERIOD = 0.01
PERIODS = (('path', 'health_period'), ('guidance', 'health_period'),
           ('autopilot', 'health_period'), ('plant', 'startup_republish_period'),
           ('recorder', 'discovery_period'), ('recorder', 'flush_period'),
           ('runner', 'progress_period'))


def check_periods(scenario, source):
    """ConfigError naming the file and key for a period of PERIODS below MIN_PERIOD
    wall s, or plant.diagnostics_period (simulated s) below control_period (at most one
    status an instant)."""
    for section, key in PERIODS:
        value = scenario.node(section).get(key)
        if value is not None and value < MIN_PERIOD:
            where = scenario.origins.get((section, key)) or scenario.origins.get(
                (ALL_NODES, key)) or source
            raise ConfigError(f'{where}: {section}.{key}: must be at least {MIN_PERIOD} s '
                              f'(a period, not a rate), got {value!r}')
    plant = scenario.node('plant')
    if plant['diagnostics_period'] < plant['control_period'] * (1 - 1e-9):
        where = scenario.origins.get(('plant', 'diagnostics_period')) or source
        raise ConfigError(f'{where}: plant.diagnostics_period: must be at least '
                          f'control_period ({plant["control_period"]} s: one status an '
                          f'instant at most), got {plant["diagnostics_period"]!r}')


def plant_current(plant):
    """The magnitude of the plant's current, m/s: |current.velocity| (constant) or
    current.gauss_markov.speed.max."""
    if plant['current.model'] == 'gauss_markov':
        return float(plant['current.gauss_markov.speed.max'])
    return float(sum(float(v) ** 2 for v in plant['current.velocity']) ** 0.5)


def current_mismatch(scenario):
    """'' or the sentence saying that the plant's current exceeds the one the path is
    checked and fitted against (path.feasibility_current), naming both and the key."""
    return path_parameters.current_mismatch(plant_current(scenario.node('plant')),
                                            scenario.node('path'))


def _check_current(scenario, source):
    """ConfigError with path.fit_to_vehicle on where the plant's current exceeds
    path.feasibility_current (the fitted path would be too tight for it); with the fit
    off the same sentence is a warning (main prints it: sweeps sample currents above the
    paper's, and a path only checked flies as given)."""
    message = current_mismatch(scenario)
    if message and scenario.node('path')['path.fit_to_vehicle'] is True:
        where = scenario.origins.get(('path', 'path.fit_to_vehicle')) or source
        raise ConfigError(f'{where}: path.fit_to_vehicle: {message}')


def validate(scenario, source):
    """Check the meaning of the resolved parameters; errors name the source file."""
    check_runner(scenario.runner, source)
    for section, check, name in VALIDATORS:
        values = scenario.node(section) if section != ALL_NODES else \
            scenario.sections.get(ALL_NODES, {})
        try:
            check(values, name)
        except ConfigError as error:
            raise ConfigError(f'{source}: {error}') from None
        except (ValueError, TypeError, ArithmeticError) as error:
            raise ConfigError(f'{source}: {section}: {error}') from None
    check_periods(scenario, source)
    _check_current(scenario, source)


class CommandLineParser(argparse.ArgumentParser):
    """argparse for the commands that take scenario files: errors in one line
    (``error: ...``, exit code 2), like the loader's; the positional scenario files."""

    def __init__(self, description, scenario_help='(default: the paper, method 1)',
                 prog=None):
        super().__init__(description=description, prog=prog)
        self.add_argument('scenario', nargs='*', help='scenario parameter file(s), applied '
                          f'in order, each after the files it extends {scenario_help}')

    def error(self, message):
        self.exit(2, f'error: {message}\n')


def load_from_command_line(files, name=None):
    """The Scenario of the command line's files (renamed to `name` if given), or None
    after printing the loader's one-line error on stderr."""
    try:
        scenario = load_scenario(files or None)
        return scenario.renamed(name) if name else scenario
    except ConfigError as error:
        print(f'error: {error}', file=sys.stderr)
        return None


def resolve_shipped(out_dir, source_dir=None):
    """Each shipped scenario (config/scenarios/*.yaml, installed with auv_common) resolved
    into `out_dir` under its own name: one complete parameter file each, no `extends`,
    which rcl reads as it is (``--params-file``, the launch file's ``scenario``).
    auv_bringup's setup.py writes them at build time into share/auv_bringup/scenarios.
    Returns the paths written; a shipped file that does not resolve is a ConfigError
    (the build fails, naming it)."""
    source_dir = source_dir or os.path.join(config_dir(), 'scenarios')
    os.makedirs(out_dir, exist_ok=True)
    written = []
    for path in sorted(glob.glob(os.path.join(source_dir, '*.yaml'))):
        target = os.path.join(out_dir, os.path.basename(path))
        load_scenario(path).write(target)
        written.append(target)
    if not written:
        raise ConfigError(f'{source_dir}: no scenario files to resolve')
    return written


def main(argv=None):
    """``python -m auv_bringup.scenario [--resolve] FILE ...``: check a scenario (the
    files applied in order, each after the files it extends) and, with --resolve, write
    the resolved parameter file: every parameter of every node, one file that rcl reads
    (a hand-started node cannot read `extends`: give it this file with --params-file)."""
    parser = CommandLineParser(description(main.__doc__).replace('``', ''),
                               '(none: the defaults of config/)',
                               prog='python -m auv_bringup.scenario')
    parser.add_argument('--resolve', action='store_true',
                        help='write the resolved parameter file (to --output or stdout)')
    parser.add_argument('-o', '--output', help='file to write the resolved scenario to')
    args = parser.parse_args(argv)
    scenario = load_from_command_line(args.scenario)
    if scenario is None:
        return 2
    changes, warnings = path_parameters.check_path_parameters(scenario.node('path'))
    for change in changes:
        print(f'note: path.fit_to_vehicle: {change}', file=sys.stderr)
    for warning in warnings:
        print(f'warning: path.feasibility: {warning}', file=sys.stderr)
    if current_mismatch(scenario):
        print(f'warning: {current_mismatch(scenario)}', file=sys.stderr)
    if not (args.resolve or args.output):
        print(f'{scenario.name}: ok ({len(scenario.sources)} files)')
        return 0
    if args.output:
        try:
            scenario.write(args.output)
        except OSError as error:
            print(f'error: {args.output}: cannot write: {error.strerror}', file=sys.stderr)
            return 1
    else:
        sys.stdout.write(scenario.to_parameter_yaml())
    return 0


if __name__ == '__main__':
    sys.exit(main())
