"""`make run` keeps the last results: what runs/latest held moves to runs/previous (the
one before is deleted) and the run says so in one line; a folder in use is left alone;
the runner says when it replaces runs/latest/NAME (auv_bringup.isolation)."""

import os
import subprocess
import sys

import pytest

from auv_bringup import isolation


def write(path, text):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, 'w') as stream:
        stream.write(text)


def test_previous_folder_names():
    assert isolation.previous_folder('/x/runs/latest') == '/x/runs/previous'
    assert isolation.previous_folder('/x/out') == '/x/out.previous'


def test_the_last_results_move_to_previous_and_the_ones_before_go(tmp_path):
    latest, previous = tmp_path / 'runs' / 'latest', tmp_path / 'runs' / 'previous'
    write(str(previous / 'report.md'), 'the run before last')
    write(str(latest / 'report.md'), 'the last run')
    claim = isolation.claim_folder(str(latest))
    claim, line = isolation.keep_previous(claim, str(latest))
    try:
        assert line == (f'{latest}: the previous results there were moved to {previous} '
                        '(replacing the ones kept before)')
        assert (previous / 'report.md').read_text() == 'the last run'
        assert sorted(os.listdir(latest)) == [isolation.FOLDER_LOCK]
        # The new claim holds the new folder: a second run into it is refused.
        with pytest.raises(isolation.Refused, match='is in use by another run'):
            isolation.claim_folder(str(latest))
        # Nothing there but the lock: nothing moves, nothing is said.
        again, said = isolation.keep_previous(claim, str(latest))
        assert again is claim and said == ''
        assert (previous / 'report.md').read_text() == 'the last run'
    finally:
        claim.release()


def test_the_first_move_replaces_nothing(tmp_path):
    latest = tmp_path / 'latest'
    write(str(latest / 'report.md'), 'the last run')
    claim, line = isolation.keep_previous(isolation.claim_folder(str(latest)), str(latest))
    claim.release()
    assert line == f'{latest}: the previous results there were moved to {tmp_path / "previous"}'


def test_a_previous_folder_in_use_is_refused_and_nothing_moves(tmp_path):
    latest, previous = tmp_path / 'latest', tmp_path / 'previous'
    write(str(latest / 'report.md'), 'the last run')
    busy = isolation.claim_folder(str(previous))
    claim = isolation.claim_folder(str(latest))
    try:
        with pytest.raises(isolation.Refused, match=f'output folder {previous} is in use'):
            isolation.keep_previous(claim, str(latest))
        assert (latest / 'report.md').read_text() == 'the last run'
    finally:
        claim.release()
        busy.release()


def test_the_runner_says_it_replaces_a_run(tmp_path):
    run_dir = tmp_path / 'method1'
    assert isolation.replacing_note(str(run_dir)) == ''
    write(str(run_dir / 'scenario.yaml'), 'runner: {}')
    assert isolation.replacing_note(str(run_dir)) == (
        f'{run_dir}: replacing the previous run there (with --name NAME a run goes to '
        'runs/NAME/ instead)')


def test_paper_run_refused_moves_nothing(tmp_path):
    """`make run`'s module refused on its arguments leaves runs/latest as it was."""
    out = tmp_path / 'runs' / 'latest'
    write(str(out / 'report.md'), 'the last run')
    refused = subprocess.run([sys.executable, '-m', 'auv_bringup.paper_run', '--out',
                              str(out), '--domain-range', 'x'], capture_output=True,
                             text=True, timeout=60)
    assert refused.returncode == 2 and 'error: --domain-range' in refused.stderr
    assert (out / 'report.md').exists() and not (tmp_path / 'runs' / 'previous').exists()
