"""The paired comparison of the methods of a sweep (run i of every method has the sample
of seed i): per metric, the seeds each method wins, the median paired difference with a
percentile bootstrap interval over seeds (Paired, paired_stats), the failures on the same
seeds (failure_overlap), as a markdown table and a CSV file."""

import csv
import math
from dataclasses import dataclass

import numpy as np

from auv_batch.sweep import (BOOTSTRAP_CONFIDENCE, BOOTSTRAP_RESAMPLES, BOOTSTRAP_SEED,
                             DERIVED_METRICS, REPORT_METRICS)
from auv_eval.metrics import METRIC_TABLE

TIE_TOLERANCE = 1e-9             # a tie: |difference| <= this x max(1, |a|, |b|)
# Statuses whose metrics are not those of a whole run (an exception ended it, or it never
# started): left out of the paired differences, counted as missing.
BROKEN_STATUSES = ('error', 'config_error')
BETTER_TEXT = {'lower': 'lower', 'higher': 'higher', 'abs': 'smaller |x|', None: 'not ranked'}


def better_of(metric):
    """Which way `metric` is better: 'lower', 'higher', 'abs' (smaller magnitude) or None
    (not ranked); metrics.METRIC_TABLE's last column, sweep.DERIVED_METRICS' for the
    sweep's own (a metric in neither is not ranked)."""
    if metric in DERIVED_METRICS:
        return DERIVED_METRICS[metric][3]
    return next((entry[4] for entry in METRIC_TABLE if entry[0] == metric), None)


def usable_value(row, metric):
    """The value of `metric` in `row` for a paired difference, or None when the run has
    none: not a finite number, or the run did not run to its end (status in
    BROKEN_STATUSES: an exception stopped it or its configuration was refused). Failures
    by the sweep's thresholds (incomplete, not_converged, cross_track) keep their values:
    they are what is compared."""
    value = row.get(metric)
    if row.get('status') in BROKEN_STATUSES or isinstance(value, bool) \
            or not isinstance(value, (int, float)) or not math.isfinite(value):
        return None
    return float(value)


def bootstrap_median_ci(d, resamples=BOOTSTRAP_RESAMPLES, confidence=BOOTSTRAP_CONFIDENCE,
                        seed=BOOTSTRAP_SEED):
    """Percentile bootstrap interval (low, high) of the median of `d`: `resamples` samples
    of len(d) values drawn from d with replacement (numpy default_rng(seed), drawn in
    blocks of at most 2e6 values), the (1 - confidence)/2 and (1 + confidence)/2
    quantiles of their medians. A function of (d, resamples, confidence, seed) only;
    (NaN, NaN) for no values."""
    d = np.asarray(d, dtype=float)
    if d.size == 0:
        return math.nan, math.nan
    rng = np.random.default_rng(seed)
    medians = np.empty(resamples)
    block = max(1, 2_000_000 // d.size)
    for start in range(0, resamples, block):
        k = min(block, resamples - start)
        medians[start:start + k] = np.median(d[rng.integers(0, d.size, size=(k, d.size))],
                                             axis=1)
    tail = (1.0 - confidence) / 2.0
    low, high = np.quantile(medians, [tail, 1.0 - tail])
    return float(low), float(high)


@dataclass(frozen=True)
class Paired:
    """The paired comparison of `method` with `reference` on one metric over the seeds.
    d = value(method) - value(reference) per seed (|value| for 'abs' metrics); the counts
    add up to the seeds of either method: n + missing_*."""

    metric: str
    better: object                 # 'lower' | 'higher' | 'abs' | None (see better_of)
    method: str
    reference: str
    n: int                         # seeds with a usable value for both
    method_better: object          # seeds where `method` is better (None: not ranked)
    reference_better: object
    ties: object                   # |d| <= TIE_TOLERANCE x max(1, |a|, |b|)
    missing_method: int            # seeds without a usable value for `method` only
    missing_reference: int
    missing_both: int
    median: float                  # median of d over the n seeds
    ci_low: float                  # bootstrap interval of that median
    ci_high: float
    confidence: float
    resamples: int
    seed: int

    def verdict(self):
        """Whose side the whole interval lies on ('' when it holds 0 or is not ranked)."""
        if self.better is None or not self.n or not self.ci_low <= self.ci_high:
            return ''
        sign = -1.0 if self.better in ('lower', 'abs') else 1.0   # sign of d when method wins
        if sign * self.ci_low > 0 and sign * self.ci_high > 0:
            return self.method
        if sign * self.ci_low < 0 and sign * self.ci_high < 0:
            return self.reference
        return ''


def _by_seed(rows, method):
    """{seed: row} of one method's rows; ValueError for two rows of one seed."""
    out = {}
    for row in rows:
        if row['method'] != method:
            continue
        seed = int(row['seed'])
        if seed in out:
            raise ValueError(f'two rows of method {method!r} for seed {seed}')
        out[seed] = row
    return out


def paired_stats(rows, metric, method, reference, resamples=BOOTSTRAP_RESAMPLES,
                 confidence=BOOTSTRAP_CONFIDENCE, seed=BOOTSTRAP_SEED):
    """The Paired comparison of `method` with `reference` on `metric` from the rows of a
    sweep (run_one's rows or read_rows of runs.csv): rows are paired by seed; a seed
    without a usable value (usable_value) on a side counts as missing on that side."""
    mine, theirs = _by_seed(rows, method), _by_seed(rows, reference)
    better = better_of(metric)
    d, wins, losses, ties = [], 0, 0, 0
    missing = {'method': 0, 'reference': 0, 'both': 0}
    for s in sorted(set(mine) | set(theirs)):
        a = usable_value(mine[s], metric) if s in mine else None
        b = usable_value(theirs[s], metric) if s in theirs else None
        if a is None or b is None:
            missing['both' if a is None and b is None else
                    'method' if a is None else 'reference'] += 1
            continue
        diff = abs(a) - abs(b) if better == 'abs' else a - b
        d.append(diff)
        if abs(diff) <= TIE_TOLERANCE * max(1.0, abs(a), abs(b)):
            ties += 1
        elif (diff < 0) == (better in ('lower', 'abs')):
            wins += 1
        else:
            losses += 1
    low, high = bootstrap_median_ci(d, resamples, confidence, seed)
    ranked = better is not None
    return Paired(metric=metric, better=better, method=method, reference=reference,
                  n=len(d), method_better=wins if ranked else None,
                  reference_better=losses if ranked else None,
                  ties=ties if ranked else None, missing_method=missing['method'],
                  missing_reference=missing['reference'], missing_both=missing['both'],
                  median=float(np.median(d)) if d else math.nan, ci_low=low, ci_high=high,
                  confidence=confidence, resamples=resamples, seed=seed)


def paired_comparison(rows, method, reference, metrics=REPORT_METRICS,
                      resamples=BOOTSTRAP_RESAMPLES, confidence=BOOTSTRAP_CONFIDENCE,
                      seed=BOOTSTRAP_SEED):
    """[Paired] of `method` against `reference` for each metric (every bootstrap with the
    same seed, so each is reproducible on its own)."""
    return [paired_stats(rows, m, method, reference, resamples, confidence, seed)
            for m in metrics]


def failure_overlap(rows, method, reference):
    """Seeds by who failed (the rows' failure column): {'both', 'method_only',
    'reference_only', 'neither', 'unpaired'} (unpaired: a seed with one method's row)."""
    mine, theirs = _by_seed(rows, method), _by_seed(rows, reference)
    out = {'both': 0, 'method_only': 0, 'reference_only': 0, 'neither': 0,
           'unpaired': len(set(mine) ^ set(theirs))}
    for s in set(mine) & set(theirs):
        a, b = bool(mine[s]['failure']), bool(theirs[s]['failure'])
        out['both' if a and b else 'method_only' if a else
            'reference_only' if b else 'neither'] += 1
    return out


def _number(value):
    return 'n/a' if value is None or (isinstance(value, float) and math.isnan(value)) \
        else f'{value:.4g}'


def paired_table(stats):
    """Markdown table of a list of Paired of one (method, reference) pair."""
    if not stats:
        return ''
    m, r = stats[0].method, stats[0].reference
    level = f'{100 * stats[0].confidence:.0f} %'
    lines = [f'| metric | better | n | {m} better | {r} better | ties | no value '
             f'{m} / {r} / both | median {m} - {r} | {level} CI | CI on the side of |',
             '|---|---|---|---|---|---|---|---|---|---|']
    for p in stats:
        counts = ['n/a'] * 3 if p.better is None else \
            [str(p.method_better), str(p.reference_better), str(p.ties)]
        side = p.verdict() or ('neither (holds 0)' if p.better is not None and p.n else '')
        lines.append(f'| {p.metric} | {BETTER_TEXT[p.better]} | {p.n} | ' + ' | '.join(counts)
                     + f' | {p.missing_method} / {p.missing_reference} / {p.missing_both} | '
                     f'{_number(p.median)} | [{_number(p.ci_low)}, {_number(p.ci_high)}] | '
                     f'{side} |')
    return '\n'.join(lines)


PAIRED_COLUMNS = ('method', 'reference', 'metric', 'better', 'n', 'method_better',
                  'reference_better', 'ties', 'missing_method', 'missing_reference',
                  'missing_both', 'median', 'ci_low', 'ci_high', 'confidence', 'resamples',
                  'seed', 'verdict')


def write_paired_csv(stats, path):
    """The Paired results as a CSV (PAIRED_COLUMNS; verdict: the method the interval
    favours, empty when it holds 0)."""
    with open(path, 'w', newline='', encoding='utf-8') as stream:
        writer = csv.writer(stream)
        writer.writerow(PAIRED_COLUMNS)
        for p in stats:
            writer.writerow([getattr(p, c) for c in PAIRED_COLUMNS[:-1]] + [p.verdict()])
    return path
