"""The report of a sweep, from its runs.csv alone: report.md (failure rates beside the
thresholds they hinge on, the paired comparison, quantile tables, the failures with their
seeds), paired.csv and figures/boxplots.png."""

import collections
import math
import os
import textwrap
from dataclasses import replace

import numpy as np

from auv_batch.paired import (TIE_TOLERANCE, failure_overlap, paired_comparison,
                              paired_table, write_paired_csv)
from auv_batch.runs_csv import read_rows
from auv_batch.sweep import DERIVED_METRICS, REPORT_METRICS, classify, metric_settings
from auv_eval.metrics import METRIC_TABLE

QUANTILES = (0.05, 0.25, 0.5, 0.75, 0.95)
THRESHOLD_FACTORS = (0.25, 0.5, 1.0, 2.0, 4.0)   # x max_rms_cross_track_m in the report


# --- Distributions ---
def _finite_values(rows, method, metric):
    """The finite values of `metric` in the rows of `method`."""
    x = np.array([r[metric] for r in rows if r['method'] == method
                  and isinstance(r[metric], float)], dtype=float)
    return x[np.isfinite(x)]


def quantile_table(rows, methods, metrics=REPORT_METRICS):
    """Markdown table: per metric and method, n (finite values) and the QUANTILES."""
    head = ('| metric | method | n | ' + ' | '.join(f'q{int(q * 100):02d}' for q in QUANTILES)
            + ' | max |')
    lines = [head, '|' + '---|' * (len(QUANTILES) + 4)]
    for metric in metrics:
        for method in methods:
            x = _finite_values(rows, method, metric)
            qs = np.quantile(x, QUANTILES).tolist() + [float(x.max())] if x.size else \
                [math.nan] * (len(QUANTILES) + 1)
            lines.append(f'| {metric} | {method} | {x.size} | '
                         + ' | '.join(f'{v:.4g}' for v in qs) + ' |')
    return '\n'.join(lines)


def metric_axis(metric):
    """(title, unit, scale) of a metric for a plot: metrics.METRIC_TABLE's text, unit and
    scale (rad and rad/s shown in deg and deg/s, as everywhere), else from its suffix."""
    for name, title, unit, scale, _better in METRIC_TABLE:
        if name == metric:
            return title, unit, scale
    if metric in DERIVED_METRICS:
        return DERIVED_METRICS[metric][:3]
    for suffix, unit, scale in (('_m', 'm', 1.0), ('_s', 's', 1.0),
                                ('_radps', 'deg/s', 180.0 / math.pi),
                                ('_rad', 'deg', 180.0 / math.pi)):
        if metric.endswith(suffix):
            return metric, unit, scale
    return metric, '', 1.0


def box_plots(rows, methods, path, metrics=REPORT_METRICS):
    """One box plot per metric, the methods side by side; saved to `path` (PNG). Each
    panel has the metric's words as title and its unit on the y axis (angles in deg);
    the method names are slanted so that long ones do not overlap."""
    # matplotlib is imported here, not with the module: the runs and the paired
    # statistics need none of its import time
    import matplotlib  # noqa: PLC0415 (slow import, only for the plots)
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt  # noqa: PLC0415 (as above)
    cols = 4
    nrows = math.ceil(len(metrics) / cols)
    height = 3.2 + 0.12 * max(len(m) for m in methods)
    fig, axes = plt.subplots(nrows, cols, figsize=(4.2 * cols, height * nrows), squeeze=False)
    for ax, metric in zip(axes.flat, metrics):
        title, unit, scale = metric_axis(metric)
        data = [_finite_values(rows, method, metric) * scale for method in methods]
        ax.boxplot([d if d.size else [math.nan] for d in data], tick_labels=methods)
        ax.set_title('\n'.join(textwrap.wrap(title, 34)), fontsize=8.5)
        ax.set_ylabel(unit or metric, fontsize=8)
        ax.tick_params(axis='x', labelrotation=30, labelsize=8)
        for label in ax.get_xticklabels():
            label.set_horizontalalignment('right')
        ax.grid(alpha=0.3)
    for ax in list(axes.flat)[len(metrics):]:
        ax.axis('off')
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


# --- The failure thresholds ---
def failure_rates_at(rows, sweep, method, thresholds):
    """The failure rate of `method` if max_rms_cross_track_m were each of `thresholds`:
    classify() of every row with that threshold (the other rules unchanged)."""
    mine = [r for r in rows if r['method'] == method]
    if not mine:
        return [math.nan for _ in thresholds]
    return [sum(bool(classify(r, replace(sweep, max_rms_cross_track_m=float(t)),
                              r['status'], r['error'])) for r in mine) / len(mine)
            for t in thresholds]


def thresholds_text(sweep):
    """Markdown lines: the sweep's failure thresholds and the metric settings they use."""
    settings = metric_settings(sweep.metric_settings)
    return [
        '| threshold | value | a run fails when |', '|---|---|---|',
        f'| sweep.failure.require_complete | {str(sweep.require_complete).lower()} | '
        'true: the path\'s end is not reached within runner.duration (`incomplete`) |',
        f'| sweep.failure.max_rms_cross_track_m | {sweep.max_rms_cross_track_m:g} m | '
        'sqrt(RMS y_e^2 + RMS z_e^2) after convergence is above it (`cross_track`) or NaN '
        '(`nan`) |',
        f'| metrics.converge_band_m, converge_hold_s | {settings.converge_band_m:g} m, '
        f'{settings.converge_hold_s:g} s | \\|P_e1\\| never stays in the band for the hold '
        'time (`not_converged`) |',
        '| (always) | | an exception ended the run (its name) or the scenario was refused '
        '(`config_error`) |']


def _rate(x):
    return 'n/a' if math.isnan(x) else f'{100 * x:.1f} %'


# --- report.md ---
def engine_lines(rows):
    """How the runs ran: 'N of M runs compiled (auv_batch.compiled_loop)' and, for the
    others, each reason the Python steps ran them, with its count."""
    engines = collections.Counter(r['engine'] or 'not run' for r in rows)
    compiled = engines.pop('compiled', 0)
    lines = [f'{compiled} of {len(rows)} runs ran compiled (auv_batch.compiled_loop).']
    lines += [f'- {count} {"run" if count == 1 else "runs"}: {why}'
              for why, count in sorted(engines.items())]
    return lines + ['']


def write_report(sweep, csv_path, out_dir):
    """out_dir/report.md (failure rates and thresholds, the paired comparison, quantiles,
    the failures with their seeds), out_dir/paired.csv and figures/boxplots.png, from
    runs.csv alone."""
    rows = read_rows(csv_path)
    methods = list(sweep.methods)
    fig_dir = os.path.join(out_dir, 'figures')
    os.makedirs(fig_dir, exist_ok=True)
    box_plots(rows, methods, os.path.join(fig_dir, 'boxplots.png'))
    seeds = sorted({int(r['seed']) for r in rows})
    lines = [f'# Monte Carlo: {sweep.name}', '',
             f'Sweep file: `{sweep.source}`; {len(rows)} runs of {len(methods)} methods, '
             f'{len(seeds)} seeds ' + (f'{seeds[0]}..{seeds[-1]}' if seeds else '')
             + '; run i of every method has the sample of seed i (paired).', '']
    lines += engine_lines(rows)
    lines += _failure_rate_lines(rows, sweep, methods)
    paired_lines, stats = _paired_lines(rows, sweep)
    lines += paired_lines
    write_paired_csv(stats, os.path.join(out_dir, 'paired.csv'))
    lines += ['## Distributions', '', quantile_table(rows, methods), '',
              '![box plots](figures/boxplots.png)', '', '## Failures', '']
    lines += _failure_list_lines(rows, sweep)
    path = os.path.join(out_dir, 'report.md')
    with open(path, 'w', encoding='utf-8') as stream:
        stream.write('\n'.join(lines) + '\n')
    return path


def _failure_rate_lines(rows, sweep, methods):
    """The report's section of failure rates, the thresholds and the rates at others."""
    lines = ['## Failure rates and the thresholds they hinge on', '',
             '| method | runs | failures | failure rate | by reason | mean wall s |',
             '|---|---|---|---|---|---|']
    for method in methods:
        mine = [r for r in rows if r['method'] == method]
        failed = [r for r in mine if r['failure']]
        wall = np.mean([r['wall_s'] for r in mine]) if mine else math.nan
        rate = len(failed) / len(mine) if mine else math.nan
        reasons = {}
        for r in failed:
            reasons[r['failure']] = reasons.get(r['failure'], 0) + 1
        by_reason = ', '.join(f'{k} {v}' for k, v in sorted(reasons.items())) or '-'
        lines.append(f'| {method} | {len(mine)} | {len(failed)} | {_rate(rate)} | '
                     f'{by_reason} | {wall:.2f} |')
    lines += ['', 'A run fails with the first of these that holds:', '']
    lines += thresholds_text(sweep)
    thresholds = [f * sweep.max_rms_cross_track_m for f in THRESHOLD_FACTORS]
    lines += ['', 'The failure rate if `max_rms_cross_track_m` were another value (the other '
              'rules unchanged):', '',
              '| method | ' + ' | '.join(f'{t:.3g} m' for t in thresholds) + ' |',
              '|---|' + '---|' * len(thresholds)]
    for method in methods:
        lines.append(f'| {method} | ' + ' | '.join(
            _rate(x) for x in failure_rates_at(rows, sweep, method, thresholds)) + ' |')
    return lines


def _paired_lines(rows, sweep):
    """(the report's section of the paired comparison, every Paired of it)."""
    all_stats = []
    lines = ['', '## Paired comparison', '',
             'Per seed, d = value(method) - value(reference) (for "smaller |x|" metrics: '
             '|value(method)| - |value(reference)|). "better" is the way each metric is '
             'better; the method with the better value wins the seed; a tie is |d| <= '
             f'{TIE_TOLERANCE:g} x max(1, |values|). A seed gives no value for a method '
             'when its metric is NaN or the run ended in an exception or a configuration '
             'error (status error / config_error); such seeds are counted under "no value" '
             'and left out of the wins and the median. Runs that fail a threshold above '
             'keep their values. The median of d over the seeds with both values has a '
             f'{100 * sweep.confidence:.0f} % percentile bootstrap interval over seeds '
             f'({sweep.resamples} resamples, numpy default_rng({sweep.bootstrap_seed})); '
             '"CI on the side of" names the method the whole interval favours.', '']
    for method, reference in sweep.comparisons():
        stats = paired_comparison(rows, method, reference, REPORT_METRICS, sweep.resamples,
                                  sweep.confidence, sweep.bootstrap_seed)
        all_stats += stats
        overlap = failure_overlap(rows, method, reference)
        lines += [f'### {method} vs {reference}', '', paired_table(stats), '',
                  f'Failures on the same seeds: both {overlap["both"]}, {method} only '
                  f'{overlap["method_only"]}, {reference} only {overlap["reference_only"]}, '
                  f'neither {overlap["neither"]}'
                  + (f', seeds with one method only {overlap["unpaired"]}'
                     if overlap['unpaired'] else '') + '.', '']
    return lines, all_stats


def _failure_list_lines(rows, sweep):
    """The report's list of the failed runs with their seeds and how to rerun one."""
    failures = sorted((r for r in rows if r['failure']), key=lambda r: (r['method'], r['seed']))
    if not failures:
        return ['None.']
    lines = ['| method | seed | failure | status | RMS cross-track after conv. m | error |',
             '|---|---|---|---|---|---|']
    for r in failures:
        lines.append(f"| {r['method']} | {int(r['seed'])} | {r['failure']} | {r['status']} | "
                     f"{r['rms_cross_track_conv_m']:.3g} | {r['error']} |")
    lines += ['', 'Rerun one: `python -m auv_batch.montecarlo '
              f'{sweep.source} --rerun SEED --method METHOD`']
    return lines
