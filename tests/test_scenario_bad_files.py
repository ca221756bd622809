"""Every bad scenario file is rejected before anything starts, with one message that
names the file, the key and the problem: types and unknown keys (auv_bringup.scenario),
then the checks each node makes of its parameters at start (plant and vehicle, path,
guidance, autopilot and its safe state, recorder, replay), run at load time."""

import subprocess
import sys

import pytest
import yaml

from auv_bringup.scenario import load_scenario
from auv_common.params import ConfigError

HELIX = [0.0, -20.0, 5.0, 0.0, -20.0, 45.0]

# (section, {key: value}, what the message must say: the key and the problem)
BAD = [
    ('plant', {'vehicle.weight': -299.0}, 'vehicle.weight must be > 0'),
    ('plant', {'vehicle.fin_angle_max_deg': 95.0}, 'vehicle.fin_angle_max_deg must be < 90'),
    ('plant', {'vehicle.I_yy': 0.0}, 'vehicle.I_yy must be > 0'),
    ('plant', {'integration_step': 0.03}, 'integration_step 0.03 s must divide control_period'),
    ('plant', {'uncertainty.times': [0.0, 240.0, 120.0]},
     'uncertainty.times must increase strictly'),
    ('plant', {'uncertainty.times': [10.0, 120.0, 240.0]}, 'uncertainty.times must start at 0.0'),
    ('plant', {'uncertainty.multipliers': [1.2, -1.0, 0.8]},
     'uncertainty.multipliers must be finite and > 0'),
    ('plant', {'current.model': 'tidal'}, 'current.model must be one of'),
    ('plant', {'current.model': 'gauss_markov', 'current.gauss_markov.speed.min': 0.4},
     'current.gauss_markov.speed: need min <= mean <= max'),
    ('plant', {'current.model': 'gauss_markov',
               'current.gauss_markov.direction.time_constant': 0.0},
     'current.gauss_markov.direction.time_constant must be > 0'),
    ('plant', {'current.velocity': [0.2, 0.2]}, 'current.velocity must be 3 finite numbers'),
    ('plant', {'initial.eta': [0.0, 0.0, 0.0, 0.0, 0.0]}, 'initial.eta must be 6 finite numbers'),
    ('plant', {'mode': 'fast'}, 'mode must be one of'),
    ('plant', {'step_timeout': 0.0}, 'step_timeout must be > 0'),
    ('plant', {'use_sim_time': True}, 'use_sim_time: must be false'),
    ('path', {'path.waypoints': HELIX + [0.0, -20.0, 45.0],
              'path.segment_types': ['helix', 'line']},
     'waypoints 2 and 3 are the same point'),
    ('path', {'path.waypoints': HELIX + [1.0]}, 'is not a list of (x, y, z) triples'),
    ('path', {'path.segment_types': ['helix', 'line']}, 'path.segment_types: 2 types for 6 legs'),
    ('path', {'path.segment_types': ['helix', 'line', 'spiral', 'line', 'line', 'line']},
     'path.segment_types: leg 3'),
    ('path', {'path.helix.radius': 0.0}, 'path.helix.radius: must be a finite number > 0'),
    ('path', {'target.k2': 0.0}, 'target.k2 must be > 0'),
    ('path', {'target.s0': 1000.0}, 'target.s0 must be in [0, '),
    ('path', {'target.start': 'middle'}, 'target.start must be one of'),
    ('path', {'path.sample_spacing': 0.0}, 'path.sample_spacing: must be a finite number > 0'),
    ('guidance', {'law': 'pure_pursuit'}, 'law must be one of'),
    ('guidance', {'improved.delta_psi': 0.0}, 'improved.delta_psi must be > 0'),
    ('/**', {'u_rd': -1.0}, 'u_rd: must be a finite number > 0'),
    ('guidance', {'law': 'classic_ilos', 'classic.sigma_y': -0.1}, 'classic.sigma_y must be >= 0'),
    ('autopilot', {'law': 'lqr'}, 'law must be one of'),
    ('autopilot', {'basmc.k7': 0.0}, 'basmc.k7 must be > 0'),
    ('autopilot', {'basmc.diff_time_constant': 0.04},
     'basmc.diff_time_constant = 0.04 s must be more than half of control_period'),
    ('autopilot', {'law': 'pid', 'pid.yaw.kp': -1.0}, 'pid.yaw.kp must be a finite number >= 0'),
    ('autopilot', {'actuators.min_speed': 0.0}, 'actuators.min_speed must be > 0'),
    ('autopilot', {'safe.rudder': 1.0}, 'safe.rudder: must be within'),
    ('autopilot', {'safe.propeller': 1000.0}, 'safe.propeller: must be within'),
    ('autopilot', {'safe.reference_timeout': 0.0}, 'safe.reference_timeout: must be > 0'),
    ('autopilot', {'safe.wrench': [0.0, 0.0]}, 'safe.wrench: must be 3 finite numbers'),
    ('autopilot', {'vehicle.weight': 0.0}, 'vehicle.weight must be > 0'),
    ('recorder', {'compression': 'gzip'}, 'compression must be one of'),
    ('recorder', {'chunk_size': 10}, 'chunk_size must be >= 1024'),
    ('recorder', {'flush_period': 0.0}, 'flush_period must be > 0'),
    ('recorder', {'topics': ['odometry']}, 'topics must be absolute names'),
    ('replay', {'rate': -1.0}, 'rate must be a number >= 0'),
    ('replay', {'remap': ['a:=b']}, 'remap must be'),
    ('/**', {'sync_mode': 'closest'}, 'sync_mode: must be one of'),
    ('/**', {'mission.end_behaviour': 'hover'}, "mission.end_behaviour must be one of ('stop', 'loiter')"),
    ('/**', {'mission.loiter.radius': 0.0}, 'mission.loiter.radius must be a number > 0'),
    ('guidance', {'u_rd': 1.2}, "guidance.u_rd: the mission's speed"),
    ('autopilot', {'mission.end_behaviour': 'loiter'}, "autopilot.mission.end_behaviour: the mission's end"),
    ('/**', {'health_period': 0.0}, 'health_period: must be > 0'),
    ('runner', {'name': ''}, 'runner.name: must not be empty (a run name is one folder name)'),
    ('runner', {'stall_timeout': 0.0}, 'runner.stall_timeout: must be > 0'),
    ('runner', {'recorder_nice': 25}, 'runner.recorder_nice: must be in 0..19, got 25'),
]


def scenario_file(tmp_path, section, values):
    tree = {}
    for dotted, value in values.items():
        node = tree
        *parents, leaf = dotted.split('.')
        for part in parents:
            node = node.setdefault(part, {})
        node[leaf] = value
    path = tmp_path / f'bad_{section.strip("/*") or "all"}.yaml'
    path.write_text(yaml.safe_dump({section: {'ros__parameters': tree}}))
    return path


def test_the_list_is_long_and_distinct():
    assert len(BAD) >= 20
    assert len({(s, tuple(sorted(v))) + (m,) for s, v, m in BAD}) == len(BAD)


@pytest.mark.parametrize('section,values,expected', BAD,
                         ids=[f'{s}:{",".join(v)}' for s, v, _ in BAD])
def test_bad_file_names_file_key_and_problem(tmp_path, section, values, expected):
    path = scenario_file(tmp_path, section, values)
    with pytest.raises(ConfigError) as info:
        load_scenario(path)
    text = str(info.value)
    assert text.startswith(f'{path}: '), text
    assert expected in text, text
    assert '\n' not in text


def test_the_same_values_with_good_numbers_load(tmp_path):
    """The checks are not over-eager: neighbouring good values pass."""
    good = [('plant', {'integration_step': 0.025}), ('autopilot', {'safe.rudder': -0.2}),
            ('plant', {'uncertainty.times': [0.0, 100.0], 'uncertainty.multipliers': [1.1, 0.9]}),
            ('/**', {'control_period': 0.05, 'sync_mode': 'latest'}),
            ('recorder', {'topics': ['/auv/odometry']}),
            ('replay', {'rate': 0.0, 'remap': ['/auv/odometry:=/x/odometry']})]
    for section, values in good:
        overrides = {'plant': {'integration_step': 0.01}} if section == '/**' else None
        load_scenario(scenario_file(tmp_path, section, values), overrides=overrides)


def test_runner_cli_prints_one_line_and_exits_2(tmp_path):
    path = scenario_file(tmp_path, 'autopilot', {'basmc.k7': 0.0})
    result = subprocess.run([sys.executable, '-m', 'auv_bringup.run', str(path), '--out',
                             str(tmp_path / 'out')], capture_output=True, text=True, timeout=60)
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert str(path) in lines[0] and 'basmc.k7 must be > 0' in lines[0]
    assert 'Traceback' not in result.stderr
    assert not (tmp_path / 'out').exists(), 'the runner started something'
