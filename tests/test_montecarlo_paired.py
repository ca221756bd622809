"""The paired comparison of the Monte Carlo report: wins, ties and missing values per seed,
the median paired difference with a reproducible percentile bootstrap interval, the
failure thresholds printed with the rates; on synthetic rows with known answers and on
the report of a small real sweep."""

import math
import os
import sys

import numpy as np
import pytest
import yaml

from auv_batch.montecarlo import main
from auv_batch.paired import (better_of, bootstrap_median_ci, failure_overlap,
                              paired_comparison, paired_stats)
from auv_batch.runs_csv import read_rows
from auv_batch.sweep import (BOOTSTRAP_CONFIDENCE, BOOTSTRAP_RESAMPLES, BOOTSTRAP_SEED,
                             REPORT_METRICS, Sweep, load_sweep)
from auv_batch.sweep_report import failure_rates_at
from auv_common.params import ConfigError

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from test_montecarlo_sweep import write_sweep  # noqa: E402

METRIC = 'rms_y_e_conv_m'          # lower is better


def rows_of(method, values, metric=METRIC, status='complete', failure='', seed0=100):
    """Synthetic runs.csv rows: one per value, seeds seed0, seed0 + 1, ..."""
    return [{'method': method, 'seed': float(seed0 + i), 'status': status,
             'failure': failure, 'error': '', metric: float(v),
             't_converge_s': 50.0, 'rms_cross_track_conv_m': float(v)}
            for i, v in enumerate(values)]


def test_a_method_better_on_every_seed_wins_them_all():
    rng = np.random.default_rng(3)
    reference = 0.5 + 0.3 * rng.random(40)
    better = reference - 0.1 - 0.05 * rng.random(40)    # 0.10 .. 0.15 m lower on each seed
    rows = rows_of('new', better) + rows_of('old', reference)
    p = paired_stats(rows, METRIC, 'new', 'old')
    assert (p.n, p.method_better, p.reference_better, p.ties) == (40, 40, 0, 0)
    assert (p.missing_method, p.missing_reference, p.missing_both) == (0, 0, 0)
    assert p.median == pytest.approx(np.median(better - reference))
    assert -0.15 <= p.ci_low <= p.median <= p.ci_high < 0.0     # the interval excludes 0
    assert p.verdict() == 'new'
    # seen from the other side: the reference loses every seed, the interval is above 0
    q = paired_stats(rows, METRIC, 'old', 'new')
    assert (q.method_better, q.reference_better) == (0, 40)
    assert q.ci_low > 0.0 and q.verdict() == 'new'


def test_identical_methods_tie_on_every_seed():
    values = np.linspace(0.2, 1.4, 25)
    rows = rows_of('a', values) + rows_of('b', values)
    p = paired_stats(rows, METRIC, 'a', 'b')
    assert (p.n, p.method_better, p.reference_better, p.ties) == (25, 0, 0, 25)
    assert p.median == 0.0 and p.ci_low <= 0.0 <= p.ci_high
    assert p.verdict() == ''
    # a difference below the tie tolerance is a tie, one above it is not
    nudged = rows_of('a', values * (1 + 1e-12)) + rows_of('b', values)
    assert paired_stats(nudged, METRIC, 'a', 'b').ties == 25
    shifted = rows_of('a', values + 1e-6) + rows_of('b', values)
    assert paired_stats(shifted, METRIC, 'a', 'b').reference_better == 25


def test_the_direction_of_each_metric_decides_the_winner():
    assert better_of('rms_cross_track_conv_m') == 'lower'
    assert better_of('path_fraction') == 'higher'
    assert better_of('speed_error_mean_mps') == 'abs'
    assert better_of('duration_s') is None and better_of('no_such_metric') is None
    up = rows_of('a', [1.0, 1.0, 0.9], 'path_fraction') + \
        rows_of('b', [0.8, 0.7, 0.95], 'path_fraction')
    p = paired_stats(up, 'path_fraction', 'a', 'b')
    assert (p.method_better, p.reference_better) == (2, 1)
    # 'abs': the smaller magnitude wins, d = |a| - |b|
    signed = rows_of('a', [-0.1, 0.05, -0.3], 'speed_error_mean_mps') + \
        rows_of('b', [0.3, -0.2, 0.1], 'speed_error_mean_mps')
    p = paired_stats(signed, 'speed_error_mean_mps', 'a', 'b')
    assert (p.method_better, p.reference_better) == (2, 1)
    assert p.median == pytest.approx(-0.15)       # median of -0.2, -0.15, +0.2
    # a metric that is not ranked gets differences but no wins
    flat = rows_of('a', [300.0, 310.0], 'duration_s') + rows_of('b', [300.0, 300.0],
                                                                   'duration_s')
    p = paired_stats(flat, 'duration_s', 'a', 'b')
    assert p.method_better is None and p.ties is None and p.median == pytest.approx(5.0)


def test_nan_and_broken_runs_are_missing_failed_thresholds_are_not():
    a = rows_of('a', [0.3, math.nan, 0.4, math.nan, 0.5, 0.6])
    b = rows_of('b', [0.5, 0.5, math.nan, math.nan, 0.2, 0.7])
    a[4]['failure'] = 'cross_track'        # fails a threshold: its value still counts
    b[5].update(status='error', failure='AttitudeSingularityError')  # stopped: no value
    a.append(rows_of('a', [0.1], seed0=200)[0])          # a seed that only `a` ran
    p = paired_stats(a + b, METRIC, 'a', 'b')
    assert p.n == 2                                        # seeds 100 and 104
    assert (p.method_better, p.reference_better, p.ties) == (1, 1, 0)
    assert (p.missing_method, p.missing_reference, p.missing_both) == (1, 3, 1)
    assert p.n + p.missing_method + p.missing_reference + p.missing_both == 7
    assert p.median == pytest.approx(0.05)                # (-0.2 + 0.3) / 2
    overlap = failure_overlap(a + b, 'a', 'b')
    assert overlap == {'both': 0, 'method_only': 1, 'reference_only': 1, 'neither': 4,
                       'unpaired': 1}
    nothing = paired_stats(rows_of('a', [math.nan]) + rows_of('b', [1.0]), METRIC,
                           'a', 'b')
    assert nothing.n == 0 and math.isnan(nothing.median) and math.isnan(nothing.ci_low)
    with pytest.raises(ValueError, match='two rows'):
        paired_stats(rows_of('a', [1.0]) * 2 + rows_of('b', [1.0]), METRIC, 'a', 'b')


def test_bootstrap_interval_is_reproducible_and_has_its_level():
    d = np.random.default_rng(5).normal(0.2, 1.0, 60)
    first = bootstrap_median_ci(d, 2000, 0.95, seed=11)
    assert bootstrap_median_ci(d, 2000, 0.95, seed=11) == first
    assert bootstrap_median_ci(d, 2000, 0.95, seed=12) != first
    low, high = first
    assert low < np.median(d) < high
    narrow = bootstrap_median_ci(d, 2000, 0.5, seed=11)
    assert low < narrow[0] < narrow[1] < high
    # three values: a resample's median is 1 with probability 7/27 (> 2.5 %), so the
    # 95 % interval is the whole range
    assert bootstrap_median_ci([1.0, 2.0, 3.0], 4000, 0.95, seed=0) == (1.0, 3.0)
    # one block or many: 30,000 values need two blocks of at most 2e6 draws (66 + 34
    # resamples); the interval is the one of all 100 resamples drawn at once, here
    big = np.random.default_rng(1).random(30_000)
    rng = np.random.default_rng(2)
    medians = np.median(big[rng.integers(0, big.size, size=(100, big.size))], axis=1)
    at_once = tuple(float(q) for q in np.quantile(medians, [0.05, 0.95]))
    assert 2_000_000 // big.size < 100
    assert bootstrap_median_ci(big, 100, 0.9, seed=2) == at_once


def test_failure_rates_at_other_thresholds():
    sweep = Sweep(name='x', methods={'a': 'a.yaml'}, runs=4, seed=0, overrides={},
                  current={}, coefficients={}, max_rms_cross_track_m=1.0,
                  require_complete=True)
    rows = rows_of('a', [0.3, 0.8, 1.5, 0.2])
    rows[3]['status'] = 'duration'                  # incomplete whatever the threshold
    assert failure_rates_at(rows, sweep, 'a', [0.1, 0.5, 1.0, 2.0]) == \
        [1.0, 0.75, 0.5, 0.25]


def test_sweep_compare_keys(tmp_path):
    sweep = write_sweep(tmp_path)
    assert sweep.comparisons() == [('m2', 'm1')]              # against the first method
    assert (sweep.resamples, sweep.confidence, sweep.bootstrap_seed) == \
        (BOOTSTRAP_RESAMPLES, BOOTSTRAP_CONFIDENCE, BOOTSTRAP_SEED)
    path = tmp_path / 'sweep.yaml'
    tree = yaml.safe_load(path.read_text())
    tree['sweep']['methods']['m3'] = 'm1.yaml'

    def with_compare(compare):
        tree['sweep']['compare'] = compare
        path.write_text(yaml.safe_dump(tree))
        return load_sweep(path)
    chosen = with_compare({'reference': 'm2', 'resamples': 500, 'confidence': 0.9,
                           'seed': 4})
    assert chosen.comparisons() == [('m1', 'm2'), ('m3', 'm2')]
    assert (chosen.resamples, chosen.confidence, chosen.bootstrap_seed) == (500, 0.9, 4)
    assert with_compare({'all_pairs': True}).comparisons() == \
        [('m2', 'm1'), ('m3', 'm1'), ('m3', 'm2')]
    for bad, message in (({'reference': 'm9'}, 'm9'), ({'confidence': 1.5}, 'confidence'),
                         ({'resamples': 10}, 'resamples'), ({'level': 0.9}, 'unknown'),
                         ({'reference': 'm1', 'all_pairs': True}, 'not both')):
        with pytest.raises(ConfigError, match=message):
            with_compare(bad)


def test_report_of_a_small_sweep_has_the_paired_table_and_the_thresholds(tmp_path):
    sweep = write_sweep(tmp_path, runs=3, duration=100.0, threshold=0.3)
    out = tmp_path / 'out'
    assert main([sweep.source, '--out', str(out), '--workers', '1', '--quiet']) == 0
    report = (out / 'report.md').read_text()
    assert '### m2 vs m1' in report
    assert '| metric | better | n | m2 better | m1 better | ties |' in report
    assert '95 % CI' in report and f'{BOOTSTRAP_RESAMPLES} resamples' in report
    assert '| sweep.failure.require_complete | false |' in report
    assert '| sweep.failure.max_rms_cross_track_m | 0.3 m |' in report
    assert '| 0.075 m | 0.15 m | 0.3 m | 0.6 m | 1.2 m |' in report
    # the report's numbers are those of a function of runs.csv's rows
    rows = read_rows(out / 'runs.csv')
    stats = {p.metric: p for p in paired_comparison(rows, 'm2', 'm1')}
    p = stats['rms_y_e_conv_m']
    assert p.n + p.missing_method + p.missing_reference + p.missing_both == 3
    assert p.n >= 1 and p.better == 'lower'
    assert f'| rms_y_e_conv_m | lower | {p.n} | {p.method_better} | {p.reference_better} |' \
        f' {p.ties} | {p.missing_method} / {p.missing_reference} / {p.missing_both} | ' \
        f'{p.median:.4g} |' in report
    paired = (out / 'paired.csv').read_text().splitlines()
    assert paired[0].startswith('method,reference,metric,better,n,')
    assert len(paired) == 1 + len(REPORT_METRICS)
    # the failure rate per method matches the rows, at the sweep's threshold
    for method in ('m1', 'm2'):
        failed = sum(bool(r['failure']) for r in rows if r['method'] == method)
        assert failure_rates_at(rows, sweep, method, [0.3]) == [failed / 3]
    # offline: the report again from runs.csv alone is the same page
    (out / 'report.md').unlink()
    assert main([sweep.source, '--report', str(out)]) == 0
    assert (out / 'report.md').read_text() == report
