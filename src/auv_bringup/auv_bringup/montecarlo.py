"""Monte Carlo robustness from a sweep file: N sampled scenarios per method, run with the
batch runner (no ROS), one row of metrics per run streamed to a CSV file, then a report
(quantile tables, box plots, the failures with their seeds).

    python -m auv_bringup.montecarlo config/sweeps/robustness.yaml --out runs/mc
    python -m auv_bringup.montecarlo SWEEP --out DIR --workers 2          # local processes
    python -m auv_bringup.montecarlo SWEEP --out DIR --scheduler tcp://host:8786   # Dask
    python -m auv_bringup.montecarlo SWEEP --rerun 1007 --method method1  # one run again

A sample is a pure function of its seed (numpy default_rng(seed)): scenario overrides
(currents, initial state, any parameter) plus per-coefficient factors on the PLANT's
hydrodynamic coefficients (the autopilot keeps the nominal ones). Run i of a sweep has
seed = sweep.seed + i, the same for every method, so the methods meet the same samples.
The sweep file format is in docs/batch.md.
"""

import argparse
import csv
import json
import math
import os
import sys
import time
from dataclasses import dataclass, field

import numpy as np

from auv_common.params import ConfigError, config_dir, read_yaml

DISTRIBUTIONS = ('uniform', 'normal', 'lognormal', 'choice')
# The metrics of the report (RunMetrics names); every scalar metric goes to the CSV.
REPORT_METRICS = ('path_fraction', 't_converge_s', 'rms_cross_track_conv_m',
                  'rms_y_e_conv_m', 'rms_z_e_conv_m', 'max_y_e_conv_m', 'max_z_e_conv_m',
                  'max_overshoot_y_m', 'max_overshoot_z_m', 'steady_y_mean_m',
                  'steady_z_mean_m', 'stern_plane_tv_radps', 'rudder_tv_radps',
                  'x_tau_abs_integral_ns')
FIXED_COLUMNS = ('method', 'seed', 'status', 'failure', 'error', 'wall_s', 'sim_s')


# --- The sweep file ---
@dataclass
class Sweep:
    """A parsed, checked sweep file (see docs/batch.md)."""

    name: str
    methods: dict                 # method name -> scenario file path (or list of paths)
    runs: int                     # runs per method
    seed: int                     # seed of run 0
    overrides: dict               # {section: {dotted: distribution or value}}
    current: dict                 # {'speed'|'direction'|'vertical': distribution}
    coefficients: dict            # {'all' | coefficient name: distribution}
    max_rms_cross_track_m: float  # failure threshold after convergence
    require_complete: bool        # failure when the path is not completed
    source: str = ''
    metric_settings: dict = field(default_factory=dict)
    fast: bool = True             # compiled plant RK4 (False: the plain-Python Plant)

    def seeds(self):
        return [self.seed + i for i in range(self.runs)]

    def to_dict(self):
        """A plain dict (sent to worker processes / Dask workers)."""
        return dict(self.__dict__)


def _check_distribution(where, spec):
    """Raise ConfigError unless `spec` is a value, a list of specs or {kind: args}."""
    if isinstance(spec, list):
        for i, item in enumerate(spec):
            _check_distribution(f'{where}[{i}]', item)
        return
    if not isinstance(spec, dict):
        if not isinstance(spec, (int, float, str, bool)):
            raise ConfigError(f'{where}: expected a value or a distribution, got {spec!r}')
        return
    if len(spec) != 1 or next(iter(spec)) not in DISTRIBUTIONS:
        raise ConfigError(f'{where}: a distribution is one of {DISTRIBUTIONS} with its '
                          f'arguments, e.g. {{uniform: [0.0, 1.0]}}; got {spec!r}')
    kind, args = next(iter(spec.items()))
    if kind == 'choice':
        if not isinstance(args, list) or not args:
            raise ConfigError(f'{where}: choice needs a non-empty list, got {args!r}')
        return
    if (not isinstance(args, list) or len(args) != 2
            or not all(isinstance(a, (int, float)) and math.isfinite(a) for a in args)):
        raise ConfigError(f'{where}: {kind} needs two finite numbers, got {args!r}')
    if kind == 'uniform' and not args[0] <= args[1]:
        raise ConfigError(f'{where}: uniform needs low <= high, got {args}')
    if kind in ('normal', 'lognormal') and not args[1] >= 0:
        raise ConfigError(f'{where}: {kind} needs sigma >= 0, got {args}')


def load_sweep(path):
    """The Sweep of a YAML file; ConfigError naming the file and the key that is wrong."""
    from auv_common.vehicle import HYDRODYNAMIC_COEFFICIENTS
    tree = read_yaml(path)
    if not isinstance(tree, dict) or not isinstance(tree.get('sweep'), dict):
        raise ConfigError(f'{path}: expected a top-level mapping "sweep:"')
    sw = dict(tree['sweep'])
    known = {'name', 'methods', 'runs', 'seed', 'sample', 'failure', 'metrics'}
    unknown = set(sw) - known
    if unknown:
        raise ConfigError(f'{path}: sweep: unknown keys {sorted(unknown)} (known {sorted(known)})')
    base = os.path.dirname(os.path.abspath(path))
    methods = sw.get('methods')
    if not isinstance(methods, dict) or not methods:
        raise ConfigError(f'{path}: sweep.methods: expected {{name: scenario file}}')
    resolved = {}
    for name, files in methods.items():
        if isinstance(files, str):
            files = [files]
        if not isinstance(files, list) or not files or \
                not all(isinstance(f, str) for f in files):
            raise ConfigError(f'{path}: sweep.methods.{name}: expected a scenario file or a '
                              f'list of them, got {files!r}')
        found_files = []
        for scenario in files:
            candidates = [os.path.join(base, scenario), os.path.join(config_dir(), scenario)]
            found = [c for c in candidates if os.path.isfile(c)]
            if not found:
                raise ConfigError(f'{path}: sweep.methods.{name}: no scenario file '
                                  f'{scenario!r} (looked in {base} and {config_dir()})')
            found_files.append(os.path.abspath(found[0]))
        resolved[str(name)] = found_files[0] if len(found_files) == 1 else found_files
    runs, seed = sw.get('runs'), sw.get('seed', 0)
    if not isinstance(runs, int) or isinstance(runs, bool) or runs < 1:
        raise ConfigError(f'{path}: sweep.runs: expected an integer >= 1, got {runs!r}')
    if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
        raise ConfigError(f'{path}: sweep.seed: expected an integer >= 0, got {seed!r}')
    sample = sw.get('sample') or {}
    if not isinstance(sample, dict) or set(sample) - {'overrides', 'current', 'coefficients'}:
        raise ConfigError(f'{path}: sweep.sample: expected overrides, current, coefficients')
    overrides = sample.get('overrides') or {}
    for section, values in overrides.items():
        if not isinstance(values, dict):
            raise ConfigError(f'{path}: sweep.sample.overrides.{section}: expected a mapping')
        for key, spec in values.items():
            _check_distribution(f'{path}: sweep.sample.overrides.{section}.{key}', spec)
    current = sample.get('current') or {}
    if set(current) - {'speed', 'direction', 'vertical'}:
        raise ConfigError(f'{path}: sweep.sample.current: keys are speed (m/s), direction '
                          f'(rad), vertical (m/s); got {sorted(current)}')
    if current and set(current) != {'speed', 'direction', 'vertical'}:
        raise ConfigError(f'{path}: sweep.sample.current: give all of speed, direction, '
                          f'vertical (got {sorted(current)})')
    coefficients = sample.get('coefficients') or {}
    for name, spec in coefficients.items():
        if name != 'all' and name not in HYDRODYNAMIC_COEFFICIENTS:
            raise ConfigError(f'{path}: sweep.sample.coefficients.{name}: not a hydrodynamic '
                              f'coefficient of auv_common.vehicle (nor "all")')
        _check_distribution(f'{path}: sweep.sample.coefficients.{name}', spec)
    for name, spec in current.items():
        _check_distribution(f'{path}: sweep.sample.current.{name}', spec)
    failure = sw.get('failure') or {}
    if set(failure) - {'max_rms_cross_track_m', 'require_complete'}:
        raise ConfigError(f'{path}: sweep.failure: keys are max_rms_cross_track_m, '
                          f'require_complete; got {sorted(failure)}')
    threshold = failure.get('max_rms_cross_track_m', 1.0)
    if not (isinstance(threshold, (int, float)) and threshold > 0):
        raise ConfigError(f'{path}: sweep.failure.max_rms_cross_track_m: expected > 0 m')
    settings = sw.get('metrics') or {}
    try:
        _metric_settings(settings)
    except (TypeError, ValueError) as error:
        raise ConfigError(f'{path}: sweep.metrics: {error}') from None
    return Sweep(name=str(sw.get('name', os.path.splitext(os.path.basename(path))[0])),
                 methods=resolved, runs=runs, seed=seed, overrides=overrides,
                 current=current, coefficients=coefficients,
                 max_rms_cross_track_m=float(threshold),
                 require_complete=bool(failure.get('require_complete', True)),
                 source=os.path.abspath(path), metric_settings=dict(settings))


def _metric_settings(values):
    from auv_bringup.metrics import MetricSettings
    return MetricSettings(**values)


# --- Sampling ---
def draw(rng, spec):
    """One value of a distribution spec (a plain value is itself; lists element-wise)."""
    if isinstance(spec, list):
        return [draw(rng, item) for item in spec]
    if not isinstance(spec, dict):
        return spec
    kind, args = next(iter(spec.items()))
    if kind == 'uniform':
        return float(rng.uniform(args[0], args[1]))
    if kind == 'normal':
        return float(rng.normal(args[0], args[1]))
    if kind == 'lognormal':
        return float(rng.lognormal(args[0], args[1]))
    return args[int(rng.integers(len(args)))]


@dataclass
class Sample:
    """What one seed gives: scenario overrides and the plant's coefficient factors."""

    seed: int
    overrides: dict               # {section: {dotted: value}} for load_scenario
    factors: dict                 # {coefficient: factor} on the plant's vehicle
    values: dict                  # flat {name: value} of what was drawn (CSV columns)


def sample(sweep, seed):
    """The Sample of `seed`: draws in a fixed order (overrides sorted by section and key,
    then current speed, direction, vertical, then coefficients in the order of
    auv_common.vehicle.HYDRODYNAMIC_COEFFICIENTS), so it depends on the seed only."""
    from auv_common.vehicle import HYDRODYNAMIC_COEFFICIENTS
    sw = sweep if isinstance(sweep, Sweep) else Sweep(**sweep)
    rng = np.random.default_rng(seed)
    overrides, values = {}, {}
    for section in sorted(sw.overrides):
        for key in sorted(sw.overrides[section]):
            value = draw(rng, sw.overrides[section][key])
            overrides.setdefault(section, {})[key] = value
            if isinstance(value, list):
                for i, v in enumerate(value):
                    values[f'{section}.{key}[{i}]'] = v
            else:
                values[f'{section}.{key}'] = value
    plant = overrides.setdefault('plant', {})
    plant.setdefault('current.seed', int(seed))
    if sw.current:
        speed, direction, vertical = (float(draw(rng, sw.current[k]))
                                      for k in ('speed', 'direction', 'vertical'))
        plant['current.velocity'] = [speed * math.cos(direction),
                                     speed * math.sin(direction), vertical]
        # the Gauss-Markov current wanders around the same mean (its bounds are the
        # scenario's current.gauss_markov.*.min/max)
        plant['current.gauss_markov.speed.mean'] = math.hypot(speed, vertical)
        plant['current.gauss_markov.direction.mean'] = direction
        plant['current.gauss_markov.elevation.mean'] = math.atan2(vertical, speed) \
            if speed or vertical else 0.0
        values.update({'current.speed': speed, 'current.direction': direction,
                       'current.vertical': vertical})
    factors = {}
    if sw.coefficients:
        for name in HYDRODYNAMIC_COEFFICIENTS:
            spec = sw.coefficients.get(name, sw.coefficients.get('all'))
            if spec is None:
                continue
            factors[name] = float(draw(rng, spec))
            values[f'factor.{name}'] = factors[name]
    return Sample(seed=int(seed), overrides=overrides, factors=factors, values=values)


def plant_vehicle(scenario, factors):
    """The plant's VehicleParams of `scenario` with each coefficient times its factor."""
    from auv_common.params import vehicle_from_parameters
    vehicle = vehicle_from_parameters(scenario.node('plant'), 'plant')
    if not factors:
        return vehicle
    return vehicle.replace(**{k: getattr(vehicle, k) * f for k, f in factors.items()})


# --- One run ---
def classify(metrics, sweep, status, error):
    """The failure reason of a run ('' when it is not a failure); see docs/batch.md."""
    if status == 'config_error':
        return 'config_error'
    if error:
        return error.split(':', 1)[0]                  # e.g. AttitudeSingularityError
    if sweep.require_complete and status != 'complete':
        return 'incomplete'
    if math.isnan(metrics['t_converge_s']):
        return 'not_converged'
    cross = metrics['rms_cross_track_conv_m']
    if not math.isfinite(cross):
        return 'nan'
    if cross > sweep.max_rms_cross_track_m:
        return 'cross_track'
    return ''


def run_one(sweep, method, seed):
    """Run `method` on the sample of `seed`; returns the CSV row (a flat dict).
    Deterministic: the same (sweep, method, seed) gives the same row (but wall_s)."""
    from auv_bringup.batch import BatchRun, batch_metrics
    from auv_bringup.metrics import RunMetrics
    from auv_bringup.scenario import load_scenario
    from auv_dynamics.model import AttitudeSingularityError
    sw = sweep if isinstance(sweep, Sweep) else Sweep(**sweep)
    smp = sample(sw, seed)
    row = {'method': method, 'seed': int(seed), 'status': '', 'failure': '', 'error': ''}
    start = time.perf_counter()
    metrics = RunMetrics(name=method).scalars()
    try:
        scenario = load_scenario(sw.methods[method], overrides=smp.overrides)
        run = BatchRun(scenario, plant_vehicle(scenario, smp.factors), fast=sw.fast)
        result = run.run(bool(scenario.runner['stop_at_path_end']),
                         catch=(AttitudeSingularityError, FloatingPointError,
                                OverflowError, ZeroDivisionError))
        row['status'], row['error'] = result.status, result.error
        row['sim_s'] = float(result.t[-1]) if len(result.t) else 0.0
        if len(result.t) >= 2:
            metrics = batch_metrics(result, method,
                                    _metric_settings(sw.metric_settings)).scalars()
    except (ConfigError, ValueError) as error:
        row['status'], row['error'] = 'config_error', f'{type(error).__name__}: {error}'
        row['sim_s'] = 0.0
    row['wall_s'] = time.perf_counter() - start
    metrics['rms_cross_track_conv_m'] = math.hypot(metrics['rms_y_e_conv_m'],
                                                   metrics['rms_z_e_conv_m'])
    row['failure'] = classify(metrics, sw, row['status'], row['error'])
    row.update({k: float(v) for k, v in metrics.items()})
    row.update({f'p.{k}': v for k, v in smp.values.items()})
    return row


def _run_chunk(sweep, tasks):
    """run_one over a list of (method, seed): one worker call for several runs."""
    return [run_one(sweep, method, seed) for method, seed in tasks]


# --- Many runs ---
class Progress:
    """A one-line progress bar on a stream (no dependency)."""

    def __init__(self, total, stream=sys.stderr, enabled=True):
        self.total, self.done, self.failed = total, 0, 0
        self.stream, self.enabled, self.start = stream, enabled, time.perf_counter()

    def update(self, row):
        self.done += 1
        self.failed += bool(row['failure'])
        if not self.enabled:
            return
        elapsed = time.perf_counter() - self.start
        rate = self.done / elapsed * 60.0 if elapsed > 0 else 0.0
        width = 30
        filled = int(width * self.done / self.total)
        eta = (self.total - self.done) / (rate / 60.0) if rate > 0 else math.inf
        self.stream.write(f'\r[{"#" * filled}{"." * (width - filled)}] {self.done}/{self.total}'
                          f' {rate:.0f} runs/min, {self.failed} failed, eta {eta:.0f} s ')
        if self.done == self.total:
            self.stream.write('\n')
        self.stream.flush()


def tasks_of(sweep):
    return [(method, seed) for seed in sweep.seeds() for method in sweep.methods]


def _chunks(items, size):
    return [items[i:i + size] for i in range(0, len(items), size)]


def iter_rows_local(sweep, tasks, workers):
    """Rows as they complete, on `workers` local processes (1: in this process)."""
    if workers <= 1:
        for method, seed in tasks:
            yield run_one(sweep, method, seed)
        return
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
    payload = sweep.to_dict()
    chunks = _chunks(tasks, 4)
    with ProcessPoolExecutor(max_workers=workers) as pool:
        pending, queue = set(), list(reversed(chunks))
        while queue or pending:
            while queue and len(pending) < 2 * workers:   # bounded: rows stream out
                pending.add(pool.submit(_run_chunk, payload, queue.pop()))
            done, pending = wait(pending, return_when=FIRST_COMPLETED)
            for future in done:
                yield from future.result()


def iter_rows_dask(sweep, tasks, scheduler):
    """Rows as they complete on the Dask cluster at `scheduler` (an address or a
    distributed.Client / LocalCluster)."""
    from distributed import Client, as_completed
    client = scheduler if isinstance(scheduler, Client) else Client(scheduler)
    try:
        payload = client.scatter(sweep.to_dict(), broadcast=True)
        futures = [client.submit(_run_chunk, payload, chunk, pure=False)
                   for chunk in _chunks(tasks, 4)]
        for future in as_completed(futures):
            yield from future.result()
            future.release()
    finally:
        if client is not scheduler:
            client.close()


def columns_of(sweep):
    """The CSV header: fixed columns, every scalar metric, then the drawn values."""
    from auv_bringup.metrics import RunMetrics
    metrics = list(RunMetrics(name='').scalars()) + ['rms_cross_track_conv_m']
    drawn = list(sample(sweep, sweep.seed).values)
    return list(FIXED_COLUMNS) + metrics + [f'p.{k}' for k in drawn]


def run_sweep(sweep, out_dir, workers=None, scheduler=None, progress=True):
    """Run every (method, seed) of `sweep`, streaming rows to out_dir/runs.csv; then the
    report (report.md, figures/). Returns the path of runs.csv."""
    os.makedirs(out_dir, exist_ok=True)
    csv_path = os.path.join(out_dir, 'runs.csv')
    tasks = tasks_of(sweep)
    header = columns_of(sweep)
    bar = Progress(len(tasks), enabled=progress)
    if scheduler is not None:
        rows = iter_rows_dask(sweep, tasks, scheduler)
    else:
        rows = iter_rows_local(sweep, tasks, workers or os.cpu_count() or 1)
    with open(csv_path, 'w', newline='', encoding='utf-8') as stream:
        writer = csv.DictWriter(stream, fieldnames=header, extrasaction='raise')
        writer.writeheader()
        for row in rows:
            writer.writerow({k: row.get(k, '') for k in header})
            stream.flush()
            bar.update(row)
    write_report(sweep, csv_path, out_dir)
    return csv_path


# --- The report ---
def read_rows(csv_path):
    """The rows of runs.csv: numbers as floats, the rest as strings."""
    def value(text):
        try:
            return float(text)
        except ValueError:
            return text
    with open(csv_path, newline='', encoding='utf-8') as stream:
        return [{k: (v if k in ('method', 'status', 'failure', 'error') else value(v))
                 for k, v in row.items()} for row in csv.DictReader(stream)]


QUANTILES = (0.05, 0.25, 0.5, 0.75, 0.95)


def quantile_table(rows, methods, metrics=REPORT_METRICS):
    """Markdown table: per metric and method, n (finite values) and the QUANTILES."""
    head = ('| metric | method | n | ' + ' | '.join(f'q{int(q * 100):02d}' for q in QUANTILES)
            + ' | max |')
    lines = [head, '|' + '---|' * (len(QUANTILES) + 4)]
    for metric in metrics:
        for method in methods:
            x = np.array([r[metric] for r in rows if r['method'] == method
                          and isinstance(r[metric], float)], dtype=float)
            x = x[np.isfinite(x)]
            qs = np.quantile(x, QUANTILES).tolist() + [float(x.max())] if x.size else \
                [math.nan] * (len(QUANTILES) + 1)
            lines.append(f'| {metric} | {method} | {x.size} | '
                         + ' | '.join(f'{v:.4g}' for v in qs) + ' |')
    return '\n'.join(lines)


def box_plots(rows, methods, path, metrics=REPORT_METRICS):
    """One box plot per metric, the methods side by side; saved to `path` (PNG)."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    cols = 4
    nrows = math.ceil(len(metrics) / cols)
    fig, axes = plt.subplots(nrows, cols, figsize=(4 * cols, 3 * nrows), squeeze=False)
    for ax, metric in zip(axes.flat, metrics):
        data = []
        for method in methods:
            x = np.array([r[metric] for r in rows if r['method'] == method
                          and isinstance(r[metric], float)], dtype=float)
            data.append(x[np.isfinite(x)])
        ax.boxplot([d if d.size else [math.nan] for d in data], tick_labels=methods)
        ax.set_title(metric, fontsize=9)
        ax.grid(alpha=0.3)
    for ax in list(axes.flat)[len(metrics):]:
        ax.axis('off')
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def write_report(sweep, csv_path, out_dir):
    """out_dir/report.md (counts, failures with seeds, quantiles) and figures/boxplots.png."""
    rows = read_rows(csv_path)
    methods = list(sweep.methods)
    fig_dir = os.path.join(out_dir, 'figures')
    os.makedirs(fig_dir, exist_ok=True)
    box_plots(rows, methods, os.path.join(fig_dir, 'boxplots.png'))
    lines = [f'# Monte Carlo: {sweep.name}', '',
             f'Sweep file: `{sweep.source}`; {sweep.runs} runs per method, seeds '
             f'{sweep.seed}..{sweep.seed + sweep.runs - 1}. Failure: {_failure_text(sweep)}.',
             '', '| method | runs | failures | failure rate | mean wall s |',
             '|---|---|---|---|---|']
    for method in methods:
        mine = [r for r in rows if r['method'] == method]
        failed = [r for r in mine if r['failure']]
        wall = np.mean([r['wall_s'] for r in mine]) if mine else math.nan
        rate = len(failed) / len(mine) if mine else math.nan
        lines.append(f'| {method} | {len(mine)} | {len(failed)} | {100 * rate:.1f} % | '
                     f'{wall:.2f} |')
    lines += ['', '## Distributions', '', quantile_table(rows, methods), '',
              '![box plots](figures/boxplots.png)', '', '## Failures', '']
    failures = sorted((r for r in rows if r['failure']), key=lambda r: (r['method'], r['seed']))
    if not failures:
        lines.append('None.')
    else:
        lines += ['| method | seed | failure | status | RMS cross-track after conv. m | error |',
                  '|---|---|---|---|---|---|']
        for r in failures:
            lines.append(f"| {r['method']} | {int(r['seed'])} | {r['failure']} | {r['status']} | "
                         f"{r['rms_cross_track_conv_m']:.3g} | {r['error']} |")
        lines += ['', 'Rerun one: `python -m auv_bringup.montecarlo '
                  f'{sweep.source} --rerun SEED --method METHOD`']
    path = os.path.join(out_dir, 'report.md')
    with open(path, 'w', encoding='utf-8') as stream:
        stream.write('\n'.join(lines) + '\n')
    return path


def _failure_text(sweep):
    parts = ['an exception (e.g. AttitudeSingularityError) or a configuration error',
             'no convergence (|P_e1| never stays in its band)',
             f'RMS cross-track after convergence > {sweep.max_rms_cross_track_m} m or NaN']
    if sweep.require_complete:
        parts.insert(1, 'the path not completed within the duration')
    return '; '.join(parts)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('sweep', help='sweep file (YAML)')
    parser.add_argument('--out', help='output folder (runs.csv, report.md, figures/)')
    parser.add_argument('--workers', type=int, default=None,
                        help='local processes (default: all cores)')
    parser.add_argument('--scheduler', help='Dask scheduler address, e.g. tcp://host:8786')
    parser.add_argument('--runs', type=int, help='override sweep.runs')
    parser.add_argument('--rerun', type=int, metavar='SEED', help='run one seed, print its row')
    parser.add_argument('--method', help='with --rerun: the method (default: every method)')
    parser.add_argument('--quiet', action='store_true', help='no progress bar')
    parser.add_argument('--plain-python', action='store_true',
                        help='the plain-Python plant instead of the compiled RK4')
    args = parser.parse_args(argv)
    try:
        sweep = load_sweep(args.sweep)
        if args.runs is not None:
            if args.runs < 1:
                raise ConfigError(f'--runs must be >= 1, got {args.runs}')
            sweep.runs = args.runs
        sweep.fast = not args.plain_python
        if args.method is not None and args.method not in sweep.methods:
            raise ConfigError(f'--method {args.method!r}: the sweep has {list(sweep.methods)}')
    except ConfigError as error:
        print(f'error: {error}', file=sys.stderr)
        return 2
    if args.rerun is not None:
        for method in [args.method] if args.method else list(sweep.methods):
            print(json.dumps(run_one(sweep, method, args.rerun), default=str))
        return 0
    if not args.out:
        print('error: --out is required (or --rerun SEED)', file=sys.stderr)
        return 2
    start = time.perf_counter()
    csv_path = run_sweep(sweep, args.out, args.workers, args.scheduler,
                         progress=not args.quiet)
    wall = time.perf_counter() - start
    n = sweep.runs * len(sweep.methods)
    print(f'{n} runs in {wall:.1f} s ({n / wall * 60:.0f} runs/min): {csv_path}, '
          f'{os.path.join(args.out, "report.md")}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
