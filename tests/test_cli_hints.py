"""Errors suggest the fix: a mistyped parameter, section or file gets a "did
you mean", a run folder given where a bag is wanted points at its bag/, `run --name`
without `--out` does not write beside `make run`'s runs/latest, and Ctrl-C of a Monte
Carlo ends with a report of what finished, no traceback."""

import os
import signal
import subprocess
import sys
import time

import pytest

from auv_bag.bag_reader import BagError, read_run
from auv_bringup import run as runner
from auv_bringup.scenario import load_scenario
from auv_common.cli import bag_hint, did_you_mean
from auv_common.params import ConfigError

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def write(path, text):
    path.write_text(text)
    return str(path)


def test_did_you_mean():
    assert did_you_mean('guidanse', ('plant', 'guidance')) == ' (did you mean guidance?)'
    assert did_you_mean('delta_psy', ('improved.delta_psi', 'projected.delta_psi', 'law')) \
        == ' (did you mean improved.delta_psi or projected.delta_psi?)'
    assert did_you_mean('zzzz', ('plant', 'guidance')) == ''


def test_scenario_errors_suggest(tmp_path):
    bad_key = write(tmp_path / 'a.yaml',
                    '/**/autopilot:\n  ros__parameters:\n    basmc.k14: 5.0\n')
    with pytest.raises(ConfigError,
                       match=r'basmc.k14: unknown parameter \(did you mean basmc.k13\?\)'):
        load_scenario(bad_key)
    bad_section = write(tmp_path / 'b.yaml',
                        '/**/guidanse:\n  ros__parameters:\n    law: classic_ilos\n')
    with pytest.raises(ConfigError, match=r'did you mean guidance\?'):
        load_scenario(bad_section)
    missing = os.path.join(REPO, 'config', 'scenarios', 'lawnmover.yaml')
    with pytest.raises(ConfigError, match=r'did you mean .*config/scenarios/lawnmower.yaml\?'):
        load_scenario(missing)


def test_a_run_folder_points_at_its_bag(tmp_path):
    (tmp_path / 'method1' / 'bag').mkdir(parents=True)
    assert 'did you mean' in bag_hint(tmp_path / 'method1')
    assert bag_hint(tmp_path / 'method1' / 'bag') == ''
    with pytest.raises(BagError, match=r'did you mean .*method1/bag\?'):
        read_run(tmp_path / 'method1')


def test_a_named_run_does_not_go_beside_make_run(monkeypatch, tmp_path):
    seen = []

    class Result:
        bag_dir, status, exit_code = '', 'complete', 0

    def fake_run(scenario, out, *args, **kwargs):
        seen.append((scenario.name, out))
        return Result()

    monkeypatch.setattr(runner, 'run_scenario', fake_run)
    monkeypatch.setattr(runner.isolation, 'parse_domain_id', lambda value: value)
    assert runner.main(['--name', 'mine']) == 0
    assert runner.main([]) == 0
    assert runner.main(['--name', 'mine', '--out', str(tmp_path)]) == 0
    assert seen[0] == ('mine', 'runs') and seen[1][1] == 'runs/latest'
    assert seen[2] == ('mine', str(tmp_path))


def test_ctrl_c_of_a_monte_carlo_reports_what_finished(tmp_path):
    out = tmp_path / 'mc'
    command = [sys.executable, '-m', 'auv_batch.montecarlo',
               os.path.join(REPO, 'config', 'sweeps', 'robustness.yaml'),
               '--out', str(out), '--runs', '50', '--workers', '2']
    # A shell's Ctrl-C: SIGINT to the whole process group, SIGINT not ignored.
    proc = subprocess.Popen(command, start_new_session=True, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    csv_path = out / 'runs.csv'
    deadline = time.monotonic() + 600
    while time.monotonic() < deadline and proc.poll() is None:
        if csv_path.exists() and len(csv_path.read_text().splitlines()) >= 3:
            break
        time.sleep(0.5)
    assert proc.poll() is None, 'the sweep ended before it could be interrupted'
    os.killpg(proc.pid, signal.SIGINT)
    output, _ = proc.communicate(timeout=600)
    assert proc.returncode == 130, output[-2000:]
    assert 'Traceback' not in output, output[-2000:]
    done = len(csv_path.read_text().splitlines()) - 1
    assert f'interrupted: {done} of 100 runs finished' in output
    assert '--report' in output
    report = (out / 'report.md').read_text()
    assert f'Interrupted (Ctrl-C): {done} of 100 runs finished' in report
    assert (out / 'figures' / 'boxplots.png').exists()


def test_env_sh_runs_one_command_or_says_what_is_missing(tmp_path):
    env_sh = os.path.join(REPO, 'scripts', 'env.sh')
    ran = subprocess.run(['bash', env_sh, 'python', '-c', 'import auv_common.cli; print("ok")'],
                         capture_output=True, text=True, timeout=120)
    assert ran.returncode == 0 and ran.stdout.strip() == 'ok', ran.stderr
    # A tree with a venv but no built workspace: one line naming `make build`, exit 2,
    # sourced or run.
    (tmp_path / 'scripts').mkdir()
    (tmp_path / 'scripts' / 'env.sh').write_text(open(env_sh).read())
    (tmp_path / '.venv' / 'bin').mkdir(parents=True)
    (tmp_path / '.venv' / 'bin' / 'python').write_text('#!/bin/sh\n')
    os.chmod(tmp_path / '.venv' / 'bin' / 'python', 0o755)
    for command in (['bash', str(tmp_path / 'scripts' / 'env.sh'), 'true'],
                    ['bash', '-c', f'source {tmp_path}/scripts/env.sh']):
        ran = subprocess.run(command, capture_output=True, text=True, timeout=60)
        assert ran.returncode == 2
        assert ran.stderr.count('\n') == 1 and 'make build' in ran.stderr, ran.stderr


def test_a_shell_without_the_environment_gets_one_line():
    env = {k: v for k, v in os.environ.items() if k != 'AMENT_PREFIX_PATH'}
    ran = subprocess.run([sys.executable, '-m', 'auv_bringup.scenario'], env=env,
                         capture_output=True, text=True, timeout=120)
    assert ran.returncode == 2 and 'Traceback' not in ran.stderr
    assert ran.stderr.startswith('auv: the installed config/ is not found') and \
        'source scripts/env.sh' in ran.stderr and ran.stderr.count('\n') == 1
