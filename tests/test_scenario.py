"""Scenario files: resolved over the defaults, and rejected with a message that names
the file, the key and the problem."""

import glob
import os

import pytest
import yaml

from auv_bringup.scenario import load_scenario
from auv_common.params import ConfigError, config_dir, read_yaml


def write(tmp_path, tree, name='scenario.yaml'):
    path = tmp_path / name
    path.write_text(yaml.safe_dump(tree) if not isinstance(tree, str) else tree)
    return path


def test_defaults_resolve_to_the_paper_scenario():
    scenario = load_scenario(None)
    assert scenario.runner['duration'] == 350.0
    assert scenario.node('plant')['vehicle.X_uu'] == -1.62
    assert scenario.node('autopilot')['control_period'] > 0


def test_override_changes_one_value_and_keeps_the_rest(tmp_path):
    path = write(tmp_path, {'runner': {'ros__parameters': {'duration': 12}},
                            '/**': {'ros__parameters': {'control_period': 0.05}},
                            'plant': {'ros__parameters': {'integration_step': 0.01}}})
    scenario = load_scenario(path)
    assert scenario.runner['duration'] == 12.0 and isinstance(scenario.runner['duration'], float)
    assert scenario.node('guidance')['control_period'] == 0.05
    assert scenario.node('plant')['vehicle.I_yy'] == 3.45


def test_resolved_file_round_trips(tmp_path):
    scenario = load_scenario(None)
    path = scenario.write(tmp_path / 'resolved.yaml')
    again = load_scenario(path)
    assert again.sections == scenario.sections


@pytest.mark.parametrize('tree,expected', [
    ({'runner': {'ros__parameters': {'durration': 3.0}}}, 'runner.durration: unknown parameter'),
    ({'runner': {'ros__parameters': {'duration': 'long'}}},
     'runner.duration: expected number, got string'),
    ({'runner': {'ros__parameters': {'duration': -1.0}}}, 'runner.duration: must be > 0'),
    ({'runner': {'ros__parameters': {'duration': float('nan')}}},
     'runner.duration: must be finite'),
    ({'planet': {'ros__parameters': {'x': 1}}}, "unknown section 'planet'"),
    ({'runner': {'parameters': {'duration': 3.0}}}, 'expected exactly one key ros__parameters'),
    ({'runner': {'ros__parameters': {'record': 'yes'}}},
     'runner.record: expected bool, got string'),
    ({'/**': {'ros__parameters': {'control_period': 0.0}}}, 'control_period: must be > 0'),
])
def test_bad_scenarios_name_file_key_and_problem(tmp_path, tree, expected):
    path = write(tmp_path, tree)
    with pytest.raises(ConfigError) as info:
        load_scenario(path)
    assert str(path) in str(info.value)
    assert expected in str(info.value)


def test_invalid_yaml_names_the_file(tmp_path):
    path = write(tmp_path, 'runner: {ros__parameters: {duration: [1, 2}\n')
    with pytest.raises(ConfigError, match='not valid YAML') as info:
        load_scenario(path)
    assert str(path) in str(info.value)


def test_missing_file_names_the_file(tmp_path):
    with pytest.raises(ConfigError, match='cannot read'):
        load_scenario(tmp_path / 'nope.yaml')


def test_several_files_apply_in_order_and_name_the_bad_one(tmp_path):
    """A condition file and a method file: later keys win, the rest adds up (as several
    --params-file do); an error names the file it is in."""
    conditions = write(tmp_path, {'runner': {'ros__parameters': {'name': 'calm', 'duration': 40}},
                                  'plant': {'ros__parameters': {'current.velocity': [0, 0, 0]}}},
                       'calm.yaml')
    method = write(tmp_path, {'guidance': {'ros__parameters': {'law': 'classic_ilos'}},
                              'runner': {'ros__parameters': {'duration': 30}}}, 'method.yaml')
    scenario = load_scenario([conditions, method])
    assert scenario.runner['duration'] == 30.0 and scenario.name == 'calm'
    assert scenario.node('plant')['current.velocity'] == [0.0, 0.0, 0.0]
    assert scenario.node('guidance')['law'] == 'classic_ilos'
    assert scenario.renamed('calm-method2').name == 'calm-method2'
    assert scenario.name == 'calm'
    with pytest.raises(ConfigError, match=r'must not contain / or \\'):
        scenario.renamed('a/b')
    bad = write(tmp_path, {'guidance': {'ros__parameters': {'lw': 'x'}}}, 'bad.yaml')
    with pytest.raises(ConfigError, match=r'bad\.yaml: guidance\.lw: unknown parameter'):
        load_scenario([conditions, bad])


# --- extends: scenario files that build on one another ---

def scenario_text(name, body, extends=None):
    """A scenario file's text: `extends` (a name or a list), then runner.name and `body`
    ({section: {key: value}} with dotted keys written as they are)."""
    tree = {}
    if extends is not None:
        tree['extends'] = extends
    for section, values in {'/**/runner': {'name': name}, **body}.items():
        tree.setdefault(section, {'ros__parameters': {}})['ros__parameters'].update(values)
    return yaml.safe_dump(tree, sort_keys=False)


def test_extends_applies_the_chain_in_order_and_records_where_each_value_came_from(tmp_path):
    (tmp_path / 'methods').mkdir()
    base = {'/**/runner': {'duration': 40.0},
            '/**/plant': {'current': {'velocity': [0.0, 0.1, 0.0]}}}
    write(tmp_path, scenario_text('base', base), 'base.yaml')
    write(tmp_path, scenario_text('middle', {'/**/runner': {'duration': 30.0}}, 'base.yaml'),
          'middle.yaml')
    write(tmp_path, yaml.safe_dump({'/**/guidance': {'ros__parameters': {'law': 'classic_ilos'}}}),
          'methods/m2.yaml')
    top = write(tmp_path, scenario_text('top', {'/**/plant': {'vehicle': {'X_uu': -2.0}}},
                                        ['middle.yaml', 'methods/m2.yaml']), 'top.yaml')
    scenario = load_scenario(top)
    assert (scenario.name, scenario.runner['duration']) == ('top', 30.0)
    assert scenario.node('plant')['current.velocity'] == [0.0, 0.1, 0.0]
    assert scenario.node('plant')['vehicle.X_uu'] == -2.0
    assert scenario.node('guidance')['law'] == 'classic_ilos'
    # The same as the files of the chain given in order, without extends.
    flat = [write(tmp_path, yaml.safe_dump({k: v for k, v in yaml.safe_load(
        (tmp_path / f).read_text()).items() if k != 'extends'}), f'flat_{i}.yaml')
        for i, f in enumerate(['base.yaml', 'middle.yaml', 'methods/m2.yaml', 'top.yaml'])]
    assert load_scenario(flat).sections == scenario.sections
    text = scenario.to_parameter_yaml()
    header = [line for line in text.splitlines() if line.startswith('#')]
    assert header[-8:] == [
        f'# source: {tmp_path}/base.yaml (extended by {tmp_path}/middle.yaml)',
        f'# source: {tmp_path}/middle.yaml (extended by {top})',
        f'# source: {tmp_path}/methods/m2.yaml (extended by {top})',
        f'# source: {top}',
        f'# set by {tmp_path}/base.yaml: plant.current.velocity',
        f'# set by {tmp_path}/middle.yaml: runner.duration',
        f'# set by {tmp_path}/methods/m2.yaml: guidance.law',
        f'# set by {top}: runner.name, plant.vehicle.X_uu'], header
    # The resolved file is complete without the chain: rcl reads it, the loader too.
    resolved = scenario.write(tmp_path / 'resolved.yaml')
    assert 'extends' not in yaml.safe_load(resolved.read_text())
    assert load_scenario(resolved).sections == scenario.sections


@pytest.mark.parametrize('files,expected', [
    ({'a.yaml': 'a.yaml'}, 'a.yaml: extends: cycle: a.yaml -> a.yaml'),
    ({'a.yaml': 'b.yaml', 'b.yaml': 'c.yaml', 'c.yaml': 'a.yaml'},
     'a.yaml: extends: cycle: a.yaml -> b.yaml -> c.yaml -> a.yaml'),
    ({'a.yaml': ['b.yaml', 'c.yaml'], 'b.yaml': None, 'c.yaml': 'b.yaml', },
     None),   # a diamond is no cycle
    ({'a.yaml': 'missing.yaml'}, 'a.yaml: extends: missing.yaml: no such file'),
    ({'a.yaml': 5}, 'a.yaml: extends: expected a file name or a list of file names, got 5'),
    ({'a.yaml': ['']}, "a.yaml: extends: expected a file name or a list of file names, got ['']"),
])
def test_extends_refuses_cycles_and_bad_bases_naming_the_chain(tmp_path, files, expected):
    for name, base in files.items():
        write(tmp_path, scenario_text(name[0], {}, base), name)
    if expected is None:
        assert load_scenario(tmp_path / 'a.yaml').name == 'a'
        return
    with pytest.raises(ConfigError) as info:
        load_scenario(tmp_path / 'a.yaml')
    assert expected in str(info.value) and '\n' not in str(info.value), str(info.value)


def test_a_long_chain_is_refused_and_a_bad_key_names_its_file(tmp_path):
    for i in range(20):
        write(tmp_path, scenario_text(f's{i}', {}, f's{i + 1}.yaml' if i < 19 else None),
              f's{i}.yaml')
    with pytest.raises(ConfigError, match=r'more than 16 files in the chain \(s0\.yaml -> '):
        load_scenario(tmp_path / 's0.yaml')
    write(tmp_path, scenario_text('base', {'/**/guidance': {'lw': 'x'}}), 'base.yaml')
    write(tmp_path, scenario_text('top', {}, 'base.yaml'), 'top.yaml')
    with pytest.raises(ConfigError, match=rf'^{tmp_path}/base\.yaml: guidance\.lw: unknown'):
        load_scenario(tmp_path / 'top.yaml')


def test_only_scenario_files_extend(tmp_path):
    """The defaults of config/ (and any file read as a plain parameter file) cannot."""
    from auv_common.params import read_parameter_file
    path = write(tmp_path, scenario_text('x', {}, 'y.yaml'), 'x.yaml')
    with pytest.raises(ConfigError, match='x.yaml: extends: only a scenario file'):
        read_parameter_file(path)
    with pytest.raises(ConfigError, match='x.yaml: extends: only a scenario file'):
        load_scenario(None, defaults=[path])


def test_resolve_command_writes_the_file_a_hand_started_node_takes(tmp_path):
    """`python -m auv_bringup.scenario --resolve FILE`: the resolved parameter file (no
    extends; every value), to stdout or -o; a bad file is one line, exit 2."""
    import subprocess
    import sys
    write(tmp_path, scenario_text('base', {'/**/runner': {'duration': 40.0}}), 'base.yaml')
    top = write(tmp_path, scenario_text('top', {}, 'base.yaml'), 'top.yaml')
    out = tmp_path / 'resolved.yaml'
    command = [sys.executable, '-m', 'auv_bringup.scenario', '--resolve', str(top)]
    printed = subprocess.run(command, capture_output=True, text=True, timeout=60, check=True)
    subprocess.run(command + ['-o', str(out)], capture_output=True, text=True, timeout=60,
                   check=True)
    assert printed.stdout == out.read_text()
    tree = yaml.safe_load(out.read_text())
    assert 'extends' not in tree and tree['/**/runner']['ros__parameters']['duration'] == 40.0
    assert tree['/**']['ros__parameters']['vehicle']['X_uu'] == -1.62
    assert load_scenario(out).sections == load_scenario(top).sections
    bad = write(tmp_path, scenario_text('bad', {}, 'bad.yaml'), 'bad.yaml')
    failed = subprocess.run(command[:-1] + [str(bad)], capture_output=True, text=True, timeout=60)
    assert failed.returncode == 2 and failed.stdout == ''
    assert failed.stderr == f'error: {bad}: extends: cycle: bad.yaml -> bad.yaml\n'


# The shipped variants say only what differs from another file (`extends`). Before they
# did, each was written out whole; those whole texts are kept in tests/data/before_extends
# (comments dropped; a file added since has none). Each file's resolution must stay what
# the whole text gives: its resolved parameters, over today's config/ defaults, equal.
BEFORE_EXTENDS = os.path.join(os.path.dirname(os.path.abspath(__file__)), 'data',
                              'before_extends')
SHIPPED = sorted(glob.glob(os.path.join(config_dir(), 'scenarios', '*.yaml'))
                 + glob.glob(os.path.join(config_dir(), 'methods', '*.yaml')))


def test_shipped_files_that_extend_resolve_as_their_whole_texts_did():
    extending = compared = 0
    for path in SHIPPED:
        relative = os.path.relpath(path, config_dir())
        whole = os.path.join(BEFORE_EXTENDS, relative.replace('/', '_'))
        if not os.path.exists(whole):
            continue      # a file added since: nothing to compare it with
        compared += 1
        assert 'extends' not in yaml.safe_load(open(whole, encoding='utf-8'))
        assert load_scenario(path).sections == load_scenario(whole).sections, relative
        extending += 'extends' in yaml.safe_load(open(path, encoding='utf-8'))
    assert compared == 21 and extending == 13


def test_a_parameter_file_read_again_is_parsed_again_only_when_its_bytes_changed(tmp_path):
    """read_yaml keeps what it parsed by file and content (a sweep reads the same files
    for every run): the same bytes give an equal tree, a copy the caller may change; new
    bytes are parsed anew."""
    path = tmp_path / 'p.yaml'
    path.write_text('/**:\n  ros__parameters:\n    u_rd: 1.0\n')
    first = read_yaml(str(path))
    first['/**']['ros__parameters']['u_rd'] = 9.0          # the caller's copy
    assert read_yaml(str(path)) == {'/**': {'ros__parameters': {'u_rd': 1.0}}}
    path.write_text('/**:\n  ros__parameters:\n    u_rd: 1.5\n')
    assert read_yaml(str(path)) == {'/**': {'ros__parameters': {'u_rd': 1.5}}}
    path.write_text('/**:\n  ros__parameters:\n    u_rd: [1.5\n')
    with pytest.raises(ConfigError, match='not valid YAML'):
        read_yaml(str(path))
