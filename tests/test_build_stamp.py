"""`make build` (scripts/build.sh) builds only when something changed: a clean clone
builds everything; a second build with nothing changed is skipped in a line; a file of
src/ or config/ changed, added or removed, or --force, builds again; a failed build
leaves no stamp; a long package step prints a line every AUV_BUILD_TICK s. Run on a copy
of the script in a folder of its own, with a stand-in colcon (no real build)."""

import os
import shutil
import stat
import subprocess

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

# The stand-in: counts its calls, takes FAKE_SLEEP s for package `slow`, fails on
# FAKE_FAIL, and leaves what a build leaves (install/setup.bash).
COLCON = '''#!/usr/bin/env bash
echo call >> "$ROOT/calls"
echo "Starting >>> slow"
echo "--- stderr: slow (noise that the build hides)"
sleep "${FAKE_SLEEP:-0}"
if [ -n "${FAKE_FAIL:-}" ]; then echo "Failed <<< slow [0.1s, exited with code 1]"; exit 1; fi
echo "Finished <<< slow [0.1s]"
echo "Summary: 1 package finished [0.1s]"
mkdir -p install/pkg && touch install/setup.bash
'''


def workspace(tmp_path):
    root = tmp_path / 'ws'
    (root / 'scripts').mkdir(parents=True)
    shutil.copy(os.path.join(REPO, 'scripts', 'build.sh'), root / 'scripts' / 'build.sh')
    (root / 'src' / 'pkg' / 'pkg' / '__pycache__').mkdir(parents=True)
    (root / 'src' / 'pkg' / 'setup.py').write_text('# setup\n')
    (root / 'src' / 'pkg' / 'pkg' / 'core.py').write_text('X = 1\n')
    (root / 'config').mkdir()
    (root / 'config' / 'run.yaml').write_text('a: 1\n')
    venv = root / '.venv' / 'bin'
    venv.mkdir(parents=True)
    (venv / 'activate').write_text(f'export VIRTUAL_ENV={root / ".venv"}\n'
                                   f'export PATH={venv}:$PATH\n')
    (venv / 'colcon').write_text(COLCON)
    (venv / 'colcon').chmod(stat.S_IRWXU)
    (root / '.venv' / '.installed').touch()
    return root


def build(root, *args, **env):
    done = subprocess.run([str(root / 'scripts' / 'build.sh'), *args], cwd=str(root),
                          env=dict(os.environ, ROOT=str(root), **env), capture_output=True,
                          text=True, timeout=60)
    calls = (root / 'calls').read_text().count('call') if (root / 'calls').exists() else 0
    return done.returncode, done.stdout + done.stderr, calls


SKIPPED = ('   up to date: nothing in src/ or config/ changed since the last build; '
           'skipped (make build FORCE=1 builds anyway)\n')


def test_a_build_runs_once_until_something_changes(tmp_path):
    root = workspace(tmp_path)
    code, out, calls = build(root)
    assert code == 0 and calls == 1 and out.startswith('   building (no install/ yet)\n'), out
    assert '   Starting >>> slow\n   Finished <<< slow [0.1s]\n' in out and 'noise' not in out
    assert build(root) == (0, SKIPPED, 1)
    # Byte code written by a run is not a change.
    (root / 'src' / 'pkg' / 'pkg' / '__pycache__' / 'core.cpython-311.pyc').write_bytes(b'x')
    assert build(root) == (0, SKIPPED, 1)
    (root / 'config' / 'run.yaml').write_text('a: 2\n')
    code, out, calls = build(root)
    assert (code, calls) == (0, 2) and out.startswith('   building (src/ or config/ changed)')
    assert build(root)[2] == 2
    (root / 'src' / 'pkg' / 'pkg' / 'new.py').write_text('')     # a file added
    assert build(root)[2] == 3
    (root / 'src' / 'pkg' / 'pkg' / 'new.py').unlink()            # and removed
    assert build(root)[2] == 4
    code, out, calls = build(root, '--force')
    assert (code, calls) == (0, 5) and out.startswith('   building (forced)'), out
    (root / '.venv' / '.installed').touch()                        # the venv reinstalled
    os.utime(root / '.venv' / '.installed', (1, 1))
    assert build(root)[2] == 6


def test_a_failed_build_leaves_no_stamp(tmp_path):
    root = workspace(tmp_path)
    assert build(root)[2] == 1
    (root / 'config' / 'run.yaml').write_text('a: 2\n')
    code, out, calls = build(root, FAKE_FAIL='1')
    assert code == 1 and calls == 2
    assert out.rstrip().endswith('the build failed (exit 1): its output is above and in '
                                 'build/colcon.out'), out
    assert 'noise that the build hides' in out          # the whole log, on failure
    assert not (root / 'install' / '.auv-build-inputs').exists()
    assert build(root)[2] == 3                         # so the next one builds


def test_a_long_step_says_it_is_still_going(tmp_path):
    root = workspace(tmp_path)
    code, out, _ = build(root, FAKE_SLEEP='3.5', AUV_BUILD_TICK='1')
    ticks = [line for line in out.splitlines() if line.startswith('   ... still building')]
    assert code == 0 and 2 <= len(ticks) <= 4, out
    assert ticks[0].startswith('   ... still building: slow (') and ticks[0].endswith(' s)')


def test_an_unknown_argument_is_refused(tmp_path):
    root = workspace(tmp_path)
    assert build(root, '--fast')[:2] == (
        2, 'scripts/build.sh: unknown argument --fast (see --help)\n')
