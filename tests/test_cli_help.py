"""Every command line of the workspace answers --help at once: exit 0, a usage line and
a description that ends its sentence, before any ROS graph or computation starts (a
node executable used to start its node, `verdict` took --help for a bag, the
kinematic loop ran its figures, `scripts/graph_figure.py --help` drew `./--help.png`).
The commands are found, not listed: every module of src/ with a `__main__` block, every
installed console script and every script of scripts/. Each runs in an empty folder of
its own, which must stay empty: --help writes nothing."""

import concurrent.futures
import glob
import os
import re
import subprocess
import sys
import tempfile

import pytest

from domains import domain_for

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
INSTALL = os.path.join(REPO, 'install')


def modules():
    """The `python -m` modules of src/: those with an `if __name__ == '__main__'` block."""
    found = []
    for path in sorted(glob.glob(os.path.join(REPO, 'src', '*', '*', '*.py'))):
        if re.search(r"^if __name__ == '__main__':", open(path).read(), re.M):
            package, name = path.split(os.sep)[-2], os.path.basename(path)[:-3]
            found.append(f'{package}.{name}')
    return found


def executables():
    """The installed console scripts (install/<pkg>/lib/<pkg>/<name>), from setup.py."""
    found = []
    for setup in sorted(glob.glob(os.path.join(REPO, 'src', '*', 'setup.py'))):
        package = os.path.basename(os.path.dirname(setup))
        for name in re.findall(r"'(\w+) = [\w.]+:main'", open(setup).read()):
            found.append(os.path.join(INSTALL, package, 'lib', package, name))
    return found


def scripts():
    """The scripts of scripts/: `python scripts/X.py`, and the shell ones run as commands."""
    found = []
    for path in sorted(glob.glob(os.path.join(REPO, 'scripts', '*'))):
        if path.endswith('.py'):
            found.append([sys.executable, path])
        elif path.endswith('.sh'):
            found.append([path])
    return found


COMMANDS = ([[sys.executable, '-m', m] for m in modules()] + [[e] for e in executables()]
            + scripts())


def run_help(command):
    # A node that ignored --help would start: its own ROS domain keeps it off the
    # others', and the timeout ends it (the test then fails on the exit code).
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain_for('test_cli_help')))
    with tempfile.TemporaryDirectory(prefix='auv-help-') as folder:
        try:
            proc = subprocess.run(command + ['--help'], capture_output=True, text=True,
                                  timeout=60, env=env, cwd=folder)
        except subprocess.TimeoutExpired:
            return command, None, '', 'timed out: the command did not answer --help', []
        return command, proc.returncode, proc.stdout, proc.stderr, sorted(os.listdir(folder))


@pytest.fixture(scope='module')
def answers():
    with concurrent.futures.ThreadPoolExecutor(4) as pool:
        return list(pool.map(run_help, COMMANDS))


def test_the_commands_are_found():
    names = {c[-1] for c in COMMANDS}
    assert {'auv_bringup.verdict', 'auv_guidance.kinematic_loop', 'auv_bringup.run',
            'auv_batch.montecarlo', 'auv_path.path_node'} <= names
    assert {os.path.join(REPO, 'scripts', s) for s in ('graph_figure.py', 'env.sh')} <= names
    assert len(executables()) >= 8 and all(os.path.exists(e) for e in executables())


def test_every_help_exits_0_with_usage_and_whole_sentences(answers):
    wrong = []
    for command, code, out, err, written in answers:
        name = ' '.join(os.path.basename(c) for c in command[1:] or command)
        if code != 0 or not out.startswith('usage:') or 'Traceback' in out + err:
            wrong.append(f'{name}: exit {code}, {out[:80]!r} {err[-300:]!r}')
            continue
        if written:
            wrong.append(f'{name}: --help wrote {written} in the current folder')
            continue
        paragraphs = out.split('\n\n')
        text = ' '.join(paragraphs[1].split())
        if not text.endswith(('.', ')', '"')):
            wrong.append(f'{name}: description cut: ...{text[-60:]!r}')
    assert not wrong, '\n'.join(wrong)


def test_node_help_lists_its_parameters(answers):
    out = {os.path.basename(c[-1]): o for c, _, o, _, _ in answers}
    assert 'path.fillet_radius = 10.0' in out['path']
    assert 'basmc.k13 = 2.0' in out['autopilot']
    assert 'vehicle.*' in out['plant'] and 'docs/plant.md' in out['plant']
