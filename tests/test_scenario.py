"""Scenario files: resolved over the defaults, and rejected with a message that names
the file, the key and the problem."""

import pytest
import yaml

from auv_bringup.scenario import load_scenario
from auv_common.params import ConfigError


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
    ({'runner': {'ros__parameters': {'duration': 'long'}}}, 'runner.duration: expected number, got string'),
    ({'runner': {'ros__parameters': {'duration': -1.0}}}, 'runner.duration: must be > 0'),
    ({'runner': {'ros__parameters': {'duration': float('nan')}}}, 'runner.duration: must be finite'),
    ({'planet': {'ros__parameters': {'x': 1}}}, "unknown section 'planet'"),
    ({'runner': {'parameters': {'duration': 3.0}}}, 'expected exactly one key ros__parameters'),
    ({'runner': {'ros__parameters': {'record': 'yes'}}}, 'runner.record: expected bool, got string'),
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
