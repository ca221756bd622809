"""The scenario matrix: every conditions file x every method file in batch mode, a row per
scenario with the methods side by side; the cells are the batch runs' metrics, the files
are checked before anything runs."""

import math
import os

import pytest
import yaml

from auv_batch import scenario_matrix as sm
from auv_eval.metrics import RunMetrics
from auv_common.params import ConfigError

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
METHOD2 = os.path.join(REPO, 'config', 'methods', 'method2.yaml')


def small_scenarios(tmp_path):
    """Two short conditions files: the paper's for 80 s, and a 40 m leg and a 90 deg turn
    in a cross current."""
    paper = tmp_path / 'short_paper.yaml'
    paper.write_text(yaml.safe_dump({'runner': {'ros__parameters': {'duration': 80.0}}}))
    turn = tmp_path / 'short_turn.yaml'
    turn.write_text(yaml.safe_dump({
        'runner': {'ros__parameters': {'duration': 90.0}},
        'path': {'ros__parameters': {'path': {
            'waypoints': [0.0, 0.0, 10.0, 40.0, 0.0, 10.0, 40.0, 40.0, 10.0],
            'segment_types': ['line', 'line']}}},
        'plant': {'ros__parameters': {'initial': {'eta': [0.0, 1.0, 10.0, 0.0, 0.0, 0.0]},
                                      'current': {'velocity': [0.0, 0.2, 0.0]}}}}))
    return [sm.entry_of(str(paper), ''), sm.entry_of(str(turn), '')]


def test_defaults_are_the_paper_and_the_other_scenarios_by_every_method():
    scenarios = [e.name for e in sm.default_scenarios()]
    methods = [e.name for e in sm.default_methods()]
    assert scenarios[0] == 'paper' and sm.default_scenarios()[0].path is None
    assert {'lawnmower', 'turn120_climb', 'harsh_model_error'} <= set(scenarios)
    assert not [n for n in scenarios if n.startswith('paper_')]
    assert methods[0] == 'method1' and 'method2' in methods
    assert sm.entry_of('defaults', 'method1') == sm.Entry('method1')


def test_matrix_of_two_small_scenarios(tmp_path):
    scenarios = small_scenarios(tmp_path)
    methods = [sm.entry_of('defaults', 'method1'), sm.entry_of(METHOD2, '')]
    md, csv_path = sm.run_matrix(scenarios, methods, tmp_path / 'out', workers=2,
                                 progress=False)
    rows = sm.read_matrix_rows(csv_path)
    assert sorted((r['scenario'], r['method']) for r in rows) == [
        ('short_paper', 'method1'), ('short_paper', 'method2'),
        ('short_turn', 'method1'), ('short_turn', 'method2')]
    # every scalar metric is a column, so a metric added to metrics.py appears by itself
    assert set(RunMetrics(name='').scalars()) <= set(rows[0])
    cell = {(r['scenario'], r['method']): r for r in rows}
    # a cell is the batch run of its two files: run again in this process, equal numbers
    again = sm.run_cell({'fast': True}, 'short_turn', 'method2',
                        [scenarios[1].path, METHOD2])
    first = cell[('short_turn', 'method2')]
    for key in ('rms_y_e_conv_m', 'max_overshoot_y_m', 'rudder_tv_radps', 'sim_s'):
        assert first[key] == pytest.approx(again[key], rel=1e-12)
    assert again['status'] == 'complete' and again['failure'] == ''
    # method 2 really ran with its own laws: another trajectory than method 1's
    assert abs(cell[('short_turn', 'method1')]['rms_y_e_m'] - first['rms_y_e_m']) > 1e-3
    # line, fillet arc, line: two switches
    assert first['switches_count'] == 2.0 and math.isfinite(first['max_overshoot_y_m'])

    with open(md, encoding='utf-8') as stream:
        page = stream.read()
    lines = page.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith('| scenario | completed'))
    header = lines[start]
    table = lines[start + 2:lines.index('', start)]
    assert [line.split(' |')[0] for line in table] == ['| short_paper', '| short_turn']
    assert header.count(' | ') == 1 + len(sm.MATRIX_METRICS)
    assert 'RMS y_e after convergence (m, lower is better)' in header
    assert 'steady \\|y_e\\| on lines, max' in header     # a | in a label is escaped
    rows_of = {line.split(' |')[0][2:]: [c.strip() for c in line.strip('|').split('|')]
               for line in table}
    assert all(len(cells) == 2 + len(sm.MATRIX_METRICS) for cells in rows_of.values())
    # 80 s of the paper: not complete, the share of the path is shown; method 2 has not
    # converged yet: n/a after convergence, and nothing is bold beside n/a
    paper = [cell[('short_paper', m)] for m in ('method1', 'method2')]
    assert rows_of['short_paper'][1] == ' / '.join(
        f'duration ({100 * r["path_fraction"]:.0f} %)' for r in paper)
    expected = ['n/a' if math.isnan(r['rms_y_e_conv_m']) else f'{r["rms_y_e_conv_m"]:.3g}'
                for r in paper]
    assert rows_of['short_paper'][2] == ' / '.join(expected)
    # the turn: complete; the methods' RMS y_e after convergence, the lower in bold
    assert rows_of['short_turn'][1] == 'yes / yes'
    y1, y2 = (cell[('short_turn', m)]['rms_y_e_conv_m'] for m in ('method1', 'method2'))
    texts = [f'{y1:.3g}', f'{y2:.3g}']
    best = 0 if y1 < y2 else 1
    texts[best] = f'**{texts[best]}**'
    assert rows_of['short_turn'][2] == ' / '.join(texts)
    # fin total variation shown in deg/s
    tv = cell[('short_turn', 'method1')]['rudder_tv_radps'] * 180.0 / math.pi
    assert f'{tv:.3g}' in rows_of['short_turn'][-1]


def test_bad_files_stop_it_before_any_run(tmp_path, capsys):
    bad = tmp_path / 'bad.yaml'
    bad.write_text(yaml.safe_dump({'plant': {'ros__parameters': {'no_such_key': 1.0}}}))
    out = tmp_path / 'out'
    with pytest.raises(ConfigError, match='no_such_key'):
        sm.run_matrix([sm.entry_of(str(bad), '')], [sm.Entry('method1')], out,
                      workers=1, progress=False)
    assert not out.exists()
    assert sm.main(['--out', str(out), '--scenarios', str(tmp_path / 'missing.yaml')]) == 2
    assert 'missing.yaml' in capsys.readouterr().err
    assert sm.main(['--out', str(out), '--metrics', 'rms_y_e_conv_m,nope']) == 2
    assert "unknown ['nope']" in capsys.readouterr().err
    twice = [sm.Entry('a', str(bad)), sm.Entry('a', str(bad))]
    with pytest.raises(ConfigError, match='two entries'):
        sm.check_cells(twice, [sm.Entry('method1')])
