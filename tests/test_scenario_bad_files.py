"""Every bad scenario file is rejected before anything starts, with one message that
names the file, the key and the problem: types and unknown keys (auv_bringup.scenario),
then the checks each node makes of its parameters at start (plant and vehicle, path,
guidance, autopilot and its safe state, recorder, replay), run at load time."""

import os
import subprocess
import sys

import pytest
import yaml

from auv_bringup.scenario import load_scenario
from auv_common.params import MAX_FILE_BYTES, ConfigError

HELIX = [0.0, -20.0, 5.0, 0.0, -20.0, 45.0]

# (section, {key: value}, what the message must say: the key and the problem)
BAD = [
    ('plant', {'vehicle.weight': -299.0}, 'vehicle.weight must be > 0'),
    ('plant', {'vehicle.fin_angle_max_deg': 95.0},
     'vehicle.fin_angle_max_deg must be in (0, 90), got 95.0'),
    ('plant', {'vehicle.I_yy': 0.0}, 'vehicle.I_yy must be > 0'),
    ('plant', {'integration_step': 0.03}, 'integration_step 0.03 s must divide control_period'),
    ('plant', {'uncertainty.times': [0.0, 240.0, 120.0]},
     'uncertainty.times must increase strictly'),
    ('plant', {'uncertainty.times': [10.0, 120.0, 240.0]}, 'uncertainty.times must start at 0.0'),
    ('plant', {'uncertainty.multipliers': [1.2, -1.0, 0.8]},
     'uncertainty.multipliers[1] must be > 0, got -1.0'),
    ('plant', {'current.model': 'tidal'}, 'current.model must be one of'),
    ('plant', {'current.model': 'gauss_markov', 'current.gauss_markov.speed.min': 0.4},
     'current.gauss_markov.speed: need min <= mean <= max'),
    ('plant', {'current.model': 'gauss_markov',
               'current.gauss_markov.direction.time_constant': 0.0},
     'current.gauss_markov.direction.time_constant must be > 0'),
    ('plant', {'current.velocity': [0.2, 0.2]}, 'current.velocity must be 3 finite numbers'),
    ('plant', {'initial.eta': [0.0, 0.0, 0.0, 0.0, 0.0]}, 'initial.eta must be 6 finite numbers'),
    ('plant', {'current.seed': -1}, 'current.seed must be >= 0, got -1'),
    ('plant', {'current.gauss_markov.elevation.sigma': -0.1},
     'current.gauss_markov.elevation.sigma must be >= 0, got -0.1'),
    ('plant', {'current.gauss_markov.speed.min': -0.1},
     'current.gauss_markov.speed.min must be >= 0, got -0.1'),
    ('plant', {'uncertainty.times': [0.0, -1.0]}, 'uncertainty.times[1] must be >= 0, got -1.0'),
    ('plant', {'integration_step': 0.0}, 'integration_step must be > 0, got 0.0'),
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
    ('path', {'path.sample_spacing': 0.0}, 'path.sample_spacing must be > 0'),
    ('guidance', {'law': 'pure_pursuit'}, 'law must be one of'),
    ('guidance', {'improved.delta_psi': 0.0}, 'improved.delta_psi must be > 0'),
    ('/**', {'u_rd': -1.0}, 'u_rd: must be a finite number > 0'),
    ('guidance', {'law': 'classic_ilos', 'classic.sigma_y': -0.1}, 'classic.sigma_y must be >= 0'),
    ('autopilot', {'law': 'lqr'}, 'law must be one of'),
    ('autopilot', {'basmc.k7': 0.0}, 'basmc.k7 must be > 0'),
    ('autopilot', {'basmc.diff_time_constant': 0.04},
     'basmc.diff_time_constant = 0.04 s must be more than half of control_period'),
    # The one rule (config/autopilot.yaml, docs/autopilot.md): T > control_period / 2.
    ('autopilot', {'basmc.diff_time_constant': 0.05},
     'basmc.diff_time_constant = 0.05 s must be more than half of control_period = 0.1 s'),
    ('autopilot', {'pid.diff_time_constant': 0.05},
     'pid.diff_time_constant = 0.05 s must be more than half of control_period = 0.1 s'),
    ('autopilot', {'law': 'pid', 'pid.yaw.kp': -1.0}, 'pid.yaw.kp must be >= 0'),
    ('autopilot', {'actuators.min_speed': 0.0}, 'actuators.min_speed must be > 0'),
    ('autopilot', {'safe.rudder': 1.0}, 'safe.rudder: must be within'),
    ('autopilot', {'safe.propeller': 1000.0}, 'safe.propeller: must be within'),
    ('autopilot', {'safe.reference_timeout': 0.0}, 'safe.reference_timeout must be > 0'),
    ('autopilot', {'safe.wrench': [0.0, 0.0]}, 'safe.wrench must be 3 finite numbers'),
    ('autopilot', {'vehicle.weight': 0.0}, 'vehicle.weight must be > 0'),
    ('recorder', {'compression': 'gzip'}, 'compression must be one of'),
    ('recorder', {'chunk_size': 10}, 'chunk_size must be >= 1024'),
    ('recorder', {'flush_period': 0.0}, 'flush_period must be > 0'),
    ('recorder', {'topics': ['odometry']}, 'topics must be absolute names'),
    ('replay', {'rate': -1.0}, 'rate must be a number >= 0'),
    ('replay', {'remap': ['a:=b']}, 'remap must be'),
    ('/**', {'sync_mode': 'closest'}, 'sync_mode: must be one of'),
    ('/**', {'mission.end_behaviour': 'hover'},
     "mission.end_behaviour must be one of ('stop', 'loiter')"),
    ('/**', {'mission.loiter.radius': 0.0}, 'mission.loiter.radius must be > 0'),
    ('guidance', {'u_rd': 1.2}, "guidance.u_rd: the mission's speed"),
    ('autopilot', {'mission.end_behaviour': 'loiter'},
     "autopilot.mission.end_behaviour: the mission's end"),
    ('/**', {'health_period': 0.0}, 'health_period: must be > 0'),
    ('runner', {'name': ''}, 'runner.name: must not be empty (a run name is one folder name)'),
    ('runner', {'stall_timeout': 0.0}, 'runner.stall_timeout: must be > 0'),
    ('runner', {'recorder_nice': 25}, 'runner.recorder_nice: must be in [0, 19], got 25'),
    # A run name is one folder under --out, nothing else.
    ('runner', {'name': '..'}, "runner.name: must not be . or .., which name the output folder "
                               "or its parent (a run name is one folder name), got '..'"),
    ('runner', {'name': '.'}, "runner.name: must not be . or .., which name the output folder "
                              "or its parent (a run name is one folder name), got '.'"),
    ('runner', {'name': '../up'}, "runner.name: must not contain / or \\ (a run name is one "
                                  "folder name), got '../up'"),
    ('runner', {'name': '/tmp/abs'}, "must not contain / or \\ (a run name is one folder name), "
                                     "got '/tmp/abs'"),
    ('runner', {'name': 'a\\b'}, "must not contain / or \\ (a run name is one folder name), "
                                  "got 'a\\\\b'"),
    ('runner', {'name': 'x' * 300},
     'runner.name: must be at most 255 bytes (a file name), has 300'),
    ('runner', {'name': '\u00e9' * 128},
     'runner.name: must be at most 255 bytes (a file name), has 256'),
    ('runner', {'name': 'run\nname'}, "must not contain control characters (a run name is one "
                                     "folder name), got 'run\\nname'"),
    ('runner', {'name': 'run\x1b[2J'}, "must not contain control characters (a run name is one "
                                       "folder name), got 'run\\x1b[2J'"),
    ('runner', {'name': ' run'}, 'runner.name: must not start or end with blanks'),
    # Integers of ROS 2 parameters are int64.
    ('plant', {'current.seed': 2 ** 63}, 'plant.current.seed: 9223372036854775808 is out of the '
                                          'range of a ROS 2 integer parameter'),
    ('plant', {'current.seed': -2 ** 63 - 1}, 'is out of the range of a ROS 2 integer parameter'),
    ('plant', {'current.seed': 1e20}, 'plant.current.seed: expected integer, got number (1e+20)'),
    ('plant', {'current.velocity': [1, 0.5, 0]}, 'plant.current.velocity: a list mixes integers '
                                                 'and numbers (rcl refuses it'),
    # One value of the control period (and of the sync mode) for every node.
    ('plant', {'control_period': 0.7}, 'plant.control_period: the period of every instant'),
    ('autopilot', {'control_period': 0.1}, 'autopilot.control_period: the period of every instant'),
    ('guidance', {'sync_mode': 'latest'}, 'guidance.sync_mode: how every node matches its inputs'),
    ('/**', {'control_period': 0.7}, 'basmc.diff_time_constant = 0.3 s must be more than half'),
    # An initial pitch at the Euler-angle singularity: the key, not a traceback.
    ('plant', {'initial.eta': [0.0, 0.0, 0.0, 0.0, 1.5707963267948966, 0.0]},
     'plant: initial.eta[4] (pitch) = 1.5707963267948966 rad: pitch angle theta = 90.00 deg'),
    ('plant', {'initial.eta': [0.0, 0.0, 0.0, 0.0, -1.5, 0.0]}, 'initial.eta[4] (pitch)'),
]

# Files that are not a parameter file at all: (name, text, message).
DEEP = 3000
BOMB = 'a0: &a0 [x, x, x, x, x, x, x, x, x]\n' + ''.join(
    f'a{i}: &a{i} [{", ".join([f"*a{i - 1}"] * 9)}]\n' for i in range(1, 12))
DICT_BOMB = 'b0: &b0 {k: v}\n' + ''.join(
    f'b{i}: &b{i} {{{", ".join(f"k{j}: *b{i - 1}" for j in range(9))}}}\n' for i in range(1, 12))
BAD_TEXT = [
    ('bomb', BOMB, 'not valid YAML: aliases (*name) are not supported (rcl refuses them too)'),
    ('dict_bomb', DICT_BOMB, 'not valid YAML: aliases (*name) are not supported'),
    ('recursive', 'a: &a [*a]\n', 'not valid YAML: aliases (*name) are not supported'),
    ('recursive_map', '/**: &r\n  ros__parameters: {x: *r}\n', 'aliases (*name) are not supported'),
    ('alias', '/**/runner:\n  ros__parameters:\n    duration: &d 20.0\n    '
              'stall_timeout: *d\n', 'aliases (*name) are not supported'),
    ('deep_list', '/**/runner:\n  ros__parameters:\n    name: ' + '[' * DEEP + ']' * DEEP + '\n',
     'not valid YAML: nested deeper than 64 levels'),
    ('deep_map', '/**/runner:\n  ros__parameters:\n    name: ' + '{a: ' * DEEP + '1' + '}' * DEEP
     + '\n', 'not valid YAML: nested deeper than 64 levels'),
    ('seed_1e20', '/**/plant:\n  ros__parameters:\n    current:\n      seed: 1e20\n',
     'plant.current.seed: expected integer, got number (1e+20)'),
    ('seed_big',
     '/**/plant:\n  ros__parameters:\n    current:\n      seed: 100000000000000000000\n',
     'plant.current.seed: 100000000000000000000 is out of the range of a ROS 2 integer'),
    ('beyond_double', '/**/runner:\n  ros__parameters:\n    duration: 1e309\n',
     "runner.duration: expected number, got string ('1e309')"),
    ('sexagesimal', '/**/runner:\n  ros__parameters:\n    duration: 1:30\n',
     "runner.duration: expected number, got string ('1:30')"),
    ('inf', '/**/runner:\n  ros__parameters:\n    duration: inf\n',
     'runner.duration: must be finite, got inf'),
    ('mixed_list', '/**/plant:\n  ros__parameters:\n    current:\n      velocity: [1e-1, 0, 0]\n',
     'a list mixes integers and numbers'),
    ('not_utf8', b'\xff\xfe/**:\n', 'not UTF-8 text'),
]


@pytest.mark.parametrize('name,text,expected', BAD_TEXT, ids=[n for n, _, _ in BAD_TEXT])
def test_bad_text_is_one_line_naming_the_file(tmp_path, name, text, expected):
    path = tmp_path / f'{name}.yaml'
    (path.write_bytes if isinstance(text, bytes) else path.write_text)(text)
    with pytest.raises(ConfigError) as info:
        load_scenario(path)
    message = str(info.value)
    assert message.startswith(f'{path}: ') and expected in message, message
    assert '\n' not in message


def test_exponent_floats_are_numbers(tmp_path):
    """`1e3` and `1.0e308` are numbers, as rcl reads them (YAML 1.1 would say strings)."""
    path = tmp_path / 'exp.yaml'
    path.write_text('/**/runner:\n  ros__parameters:\n    duration: 1e3\n    stall_timeout: '
                    '1.0e308\n    startup_timeout: 3E+1\n/**/plant:\n  ros__parameters:\n'
                    '    current:\n      velocity: [2e-1, 1.5E-1, 0e0]\n')
    scenario = load_scenario(path)
    runner = scenario.runner
    assert (runner['duration'], runner['stall_timeout'], runner['startup_timeout']) == \
        (1000.0, 1e308, 30.0)
    assert scenario.node('plant')['current.velocity'] == [0.2, 0.15, 0.0]


def test_a_fifo_or_a_folder_is_refused_without_blocking(tmp_path):
    """Read in a child process with a time limit, so that a regression (open() waiting for
    a writer) fails the test instead of hanging it."""
    fifo = tmp_path / 'scenario.fifo'
    os.mkfifo(fifo)
    for path, expected in ((fifo, 'not a regular file'), (tmp_path, 'not a regular file'),
                           ('/dev/zero', 'not a regular file')):
        result = subprocess.run([sys.executable, '-m', 'auv_bringup.scenario', str(path)],
                                capture_output=True, text=True, timeout=60)
        assert result.returncode == 2, result.stderr
        assert result.stderr == f'error: {path}: {expected}\n', result.stderr


def test_a_huge_file_is_refused_before_it_is_parsed(tmp_path):
    path = tmp_path / 'huge.yaml'
    with open(path, 'wb') as stream:
        stream.truncate(MAX_FILE_BYTES + 1)
    with pytest.raises(ConfigError, match=f'{MAX_FILE_BYTES + 1} bytes, more than a parameter '
                                          f'file \\({MAX_FILE_BYTES} bytes at most\\)'):
        load_scenario(path)


def test_a_name_changed_after_loading_is_checked_again():
    scenario = load_scenario(None)
    scenario.sections['runner']['name'] = '..'
    with pytest.raises(ConfigError, match=r'runner\.name: must not be \. or \.\.'):
        scenario.name  # noqa: B018 - the property checks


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
            ('autopilot', {'basmc.diff_time_constant': 0.051, 'pid.diff_time_constant': 0.051}),
            ('plant', {'uncertainty.times': [0.0, 100.0], 'uncertainty.multipliers': [1.1, 0.9]}),
            ('/**', {'control_period': 0.05, 'sync_mode': 'latest'}),
            ('recorder', {'topics': ['/auv/odometry']}),
            ('replay', {'rate': 0.0, 'remap': ['/auv/odometry:=/x/odometry']})]
    for section, values in good:
        overrides = {'plant': {'integration_step': 0.01}} if section == '/**' else None
        loaded = load_scenario(scenario_file(tmp_path, section, values), overrides=overrides)
        for key, value in values.items():   # loaded as written, not replaced by a default
            assert loaded.sections[section][key] == value, (section, key)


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


@pytest.mark.parametrize('args,expected', [
    (['--domain-id', '-1'], 'error: --domain-id: ROS_DOMAIN_ID must be in 0..232 on Linux, '
                            'got -1'),
    (['--domain-id', '300'], 'error: --domain-id: ROS_DOMAIN_ID must be in 0..232 on Linux, '
                             'got 300'),
    (['--domain-id', 'x'], "error: --domain-id: expected an integer in 0..232 or auto, got 'x'"),
    (['--name', '..'], 'error: run name: must not be . or .., which name the output folder or '
                       'its parent'),
    (['--name', 'x' * 300], 'error: run name: must be at most 255 bytes (a file name), has 300'),
])
def test_runner_cli_refuses_bad_arguments_before_anything_starts(tmp_path, args, expected):
    """Nothing is created, nothing is deleted: a `..` name would have made the run folder
    the parent of --out and removed its bag/."""
    keep = tmp_path / 'bag' / 'precious.mcap'
    keep.parent.mkdir()
    keep.write_bytes(b'user data')
    result = subprocess.run([sys.executable, '-m', 'auv_bringup.run', *args, '--out',
                             str(tmp_path / 'out')], capture_output=True, text=True, timeout=60)
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(expected), result.stderr
    assert keep.read_bytes() == b'user data'
    assert sorted(p.name for p in tmp_path.iterdir()) == ['bag']
