"""Every scenario (conditions file) x every method (method file) in batch mode (no ROS):
one table with a row per scenario and the methods side by side, and a CSV of every metric.

    python -m auv_batch.scenario_matrix --out runs/matrix              # the defaults
    python -m auv_batch.scenario_matrix --out DIR \\
        --scenarios defaults config/scenarios/lawnmower.yaml \\
        --methods defaults config/methods/method2.yaml --workers 2 \\
        --metrics rms_y_e_conv_m,steady_y_max_m

A cell is load_scenario([conditions file, method file]) run to the path's end (or
runner.duration) by sweep_run.batch_row, the one batch run + metrics of the Monte Carlo
(auv_eval.metrics: the one definition of every metric). `defaults` stands for no file:
as a scenario the paper's conditions (config/ as it is, named `paper`), as a method the
paper's method 1 (named `method1`). Default scenarios: `defaults` and every
config/scenarios/*.yaml but the paper_* files (the paper's method files: their conditions
are `defaults`); default methods: `defaults` and every config/methods/*.yaml. The runs go
to sweep_run's worker pool (local processes, or a Dask cluster). docs/batch.md.
"""

import argparse
import glob
import math
import os
import sys
import time
from dataclasses import dataclass

from auv_batch.paired import BETTER_TEXT, better_of
from auv_batch.runs_csv import read_rows, write_rows
from auv_batch.sweep import DERIVED_METRICS
from auv_batch.sweep_run import Progress, batch_row, iter_results_dask, iter_results_local
from auv_bringup.scenario import load_scenario
from auv_common.cli import description, did_you_mean
from auv_common.params import ConfigError, config_dir
from auv_eval.metrics import METRIC_TABLE, RunMetrics

DEFAULTS = 'defaults'
DEFAULT_SCENARIO_NAME = 'paper'      # the paper's conditions: config/ as it is
DEFAULT_METHOD_NAME = 'method1'      # the paper's method 1: config/ as it is
# The table's metrics (RunMetrics names; any scalar of RunMetrics or the sweep's derived
# ones can be chosen with --metrics). Completion is always shown.
MATRIX_METRICS = ('rms_y_e_conv_m', 'rms_z_e_conv_m', 'steady_y_max_m', 'max_overshoot_y_m',
                  'max_overshoot_z_m', 'stern_plane_tv_radps', 'rudder_tv_radps')
FIXED_COLUMNS = ('scenario', 'method', 'files', 'status', 'failure', 'error', 'engine',
                 'wall_s', 'sim_s')


@dataclass(frozen=True)
class Entry:
    """A row (scenario) or column (method) of the matrix: its name and file (None: none)."""

    name: str
    path: object = None


def entry_of(text, default_name):
    """The Entry of a command-line word: `defaults` or a parameter file (its name is the
    file's name without .yaml); ConfigError for a file that does not exist."""
    if text == DEFAULTS:
        return Entry(default_name)
    if not os.path.isfile(text):
        raise ConfigError(f'{text}: no such scenario file (or "{DEFAULTS}" for none)')
    return Entry(os.path.splitext(os.path.basename(text))[0], os.path.abspath(text))


def default_scenarios(config=None):
    """`defaults` (the paper's conditions) and config/scenarios/*.yaml but paper_*."""
    folder = os.path.join(config or config_dir(), 'scenarios')
    files = sorted(f for f in glob.glob(os.path.join(folder, '*.yaml'))
                   if not os.path.basename(f).startswith('paper_'))
    return [Entry(DEFAULT_SCENARIO_NAME)] + [entry_of(f, '') for f in files]


def default_methods(config=None):
    """`defaults` (method 1) and config/methods/*.yaml."""
    files = sorted(glob.glob(os.path.join(config or config_dir(), 'methods', '*.yaml')))
    return [Entry(DEFAULT_METHOD_NAME)] + [entry_of(f, '') for f in files]


def _check_names(entries, what):
    names = [e.name for e in entries]
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise ConfigError(f'{what}: two entries named {twice} (file names must differ)')


def cell_files(scenario, method):
    """The files of a cell, applied in order: the conditions, then the method."""
    return [e.path for e in (scenario, method) if e.path is not None]


def check_cells(scenarios, methods):
    """load_scenario of every cell before anything runs: ConfigError naming the file and
    the key of the first one that is wrong."""
    _check_names(scenarios, 'scenarios')
    _check_names(methods, 'methods')
    for s in scenarios:
        for m in methods:
            load_scenario(cell_files(s, m) or None)


def run_cell(payload, scenario, method, files):
    """The CSV row of one cell: scenario, method, files and sweep_run.batch_row's fields
    (status, error, sim_s, wall_s, every scalar metric); failure is the exception's name
    (or config_error) when the run did not run to its end, else empty."""
    row = {'scenario': scenario, 'method': method, 'files': ' + '.join(files)}
    try:
        loaded = load_scenario(files or None)
    except (ConfigError, ValueError) as error:
        row.update({k: float(v) for k, v in RunMetrics(name=method).scalars().items()})
        row.update(status='config_error', error=f'{type(error).__name__}: {error}',
                   sim_s=0.0, wall_s=0.0, rms_cross_track_conv_m=math.nan)
    else:
        row.update(batch_row(loaded, f'{scenario}/{method}', None, payload['fast'],
                             payload.get('settings')))
    row['failure'] = 'config_error' if row['status'] == 'config_error' else \
        row['error'].split(':', 1)[0]
    return row


def columns():
    """The CSV header: the fixed columns, then every scalar metric (RunMetrics' and
    the sweep's derived ones), so a metric added to metrics.py appears by itself."""
    return list(FIXED_COLUMNS) + list(RunMetrics(name='').scalars()) + \
        list(DERIVED_METRICS)


def known_metrics():
    return columns()[len(FIXED_COLUMNS):]


# --- The table ---
def _display(metric):
    """(label, unit, factor SI -> shown, better) from metrics.METRIC_TABLE; a metric not
    in it is shown by its name, in SI, not ranked (paired.better_of)."""
    for key, label, unit, factor, better in METRIC_TABLE:
        if key == metric:
            return label, unit, factor, better
    return metric, '', 1.0, better_of(metric)


def _best(values, better):
    """Indices of the best finite values (None: not ranked, or fewer than two values)."""
    finite = [(i, v) for i, v in enumerate(values) if isinstance(v, float) and math.isfinite(v)]
    if better is None or len(finite) < 2:
        return set()
    key = {'lower': lambda v: v, 'abs': abs, 'higher': lambda v: -v}[better]
    best = min(key(v) for _, v in finite)
    return {i for i, v in finite if key(v) == best}


def completion(row):
    """'yes' when the run completed the path, else its status and the share of the path."""
    if row is None:
        return '-'
    if row['status'] == 'complete':
        return 'yes'
    fraction = row.get('path_fraction')
    share = f' ({100 * fraction:.0f} %)' if isinstance(fraction, float) and \
        math.isfinite(fraction) else ''
    return f'{row["status"]}{share}'


def matrix_table(rows, scenarios, methods, metrics=MATRIX_METRICS):
    """Markdown: one row per scenario, a column per metric, each cell the methods' values
    in the order of `methods` separated by ' / ' (the best in bold, by METRIC_TABLE's
    better), in METRIC_TABLE's units. `rows`: run_cell's rows (or read from matrix.csv);
    `scenarios`, `methods`: names."""
    cell = {(r['scenario'], r['method']): r for r in rows}
    head = ['scenario', 'completed']
    for metric in metrics:
        label, unit, _factor, better = _display(metric)
        notes = [n for n in (unit, f'{BETTER_TEXT[better]} is better' if better else '')
                 if n]
        head.append(label.replace('|', '\\|') + (f' ({", ".join(notes)})' if notes else ''))
    lines = ['| ' + ' | '.join(head) + ' |', '|' + '---|' * len(head)]
    for s in scenarios:
        found = [cell.get((s, m)) for m in methods]
        cells = [s, ' / '.join(completion(r) for r in found)]
        for metric in metrics:
            _label, _unit, factor, better = _display(metric)
            values = [r.get(metric, math.nan) if r else math.nan for r in found]
            values = [v if isinstance(v, float) else math.nan for v in values]
            best = _best(values, better)
            texts = [('n/a' if not math.isfinite(v) else f'{v * factor:.3g}') for v in values]
            cells.append(' / '.join(f'**{t}**' if i in best else t
                                    for i, t in enumerate(texts)))
        lines.append('| ' + ' | '.join(cells) + ' |')
    return '\n'.join(lines)


def _shown(path):
    """A file as the page shows it: config/... for the installed config folder."""
    if path is None:
        return ''
    inside = os.path.relpath(path, config_dir())
    return path if inside.startswith('..') else os.path.join('config', inside)


def write_markdown(rows, scenarios, methods, path, metrics=MATRIX_METRICS, wall_s=None):
    """The matrix page: what the cells hold, the table, the runs that did not end well."""
    m_names = [m.name for m in methods]
    lines = ['# Scenario matrix', '',
             f'Each cell: {" / ".join(m_names)} (the best in bold). Batch runs (no ROS), '
             'metrics of auv_eval.metrics (docs/compare.md); "after convergence": from '
             'the first time |P_e1| stays within its band.', '',
             matrix_table(rows, [s.name for s in scenarios], m_names, metrics), '',
             '| scenario | file |', '|---|---|']
    lines += [f'| {s.name} | {_shown(s.path) or "none (config/ as it is: the paper)"} |'
              for s in scenarios]
    lines += ['', '| method | file |', '|---|---|']
    lines += [f'| {m.name} | {_shown(m.path) or "none (config/ as it is: method 1)"} |'
              for m in methods]
    broken = [r for r in rows if r['failure']]
    if broken:
        lines += ['', 'Runs that did not run to their end:', '']
        lines += [f'- {r["scenario"]} / {r["method"]}: {r["error"]}' for r in broken]
    if wall_s is not None:
        lines += ['', f'{len(rows)} runs in {wall_s:.1f} s.']
    with open(path, 'w', encoding='utf-8') as stream:
        stream.write('\n'.join(lines) + '\n')
    return path


# --- Running it ---
def tasks_of(scenarios, methods):
    """(scenario name, method name, files) of every cell, the scenario's order first."""
    return [(s.name, m.name, cell_files(s, m)) for s in scenarios for m in methods]


def run_matrix(scenarios, methods, out_dir, workers=None, scheduler=None,
               metrics=MATRIX_METRICS, fast=True, settings=None, progress=True):
    """Run every cell (checked first: ConfigError), stream the rows to out_dir/matrix.csv,
    write out_dir/matrix.md; returns (matrix.md, matrix.csv) paths."""
    check_cells(scenarios, methods)
    os.makedirs(out_dir, exist_ok=True)
    csv_path = os.path.join(out_dir, 'matrix.csv')
    md_path = os.path.join(out_dir, 'matrix.md')
    # run_cell by its module's name, also when this runs as __main__ (workers import it)
    from auv_batch.scenario_matrix import run_cell as cell  # noqa: PLC0415 (see above)
    tasks = tasks_of(scenarios, methods)
    payload = {'fast': fast, 'settings': dict(settings or {})}
    if scheduler is not None:
        results = iter_results_dask(cell, payload, tasks, scheduler, chunk=1)
    else:
        results = iter_results_local(cell, payload, tasks, workers or os.cpu_count() or 1,
                                     chunk=1)
    header = columns()
    bar = Progress(len(tasks), enabled=progress)
    start = time.perf_counter()
    rows = list(write_rows(csv_path, header, results, bar))
    write_markdown(rows, scenarios, methods, md_path, metrics, time.perf_counter() - start)
    return md_path, csv_path


def read_matrix_rows(csv_path):
    """The rows of matrix.csv (names and texts as strings, numbers as floats)."""
    return read_rows(csv_path, text=('scenario', 'method', 'files', 'status', 'failure',
                                     'error', 'engine'))


def main(argv=None):
    parser = argparse.ArgumentParser(prog='python -m auv_batch.scenario_matrix',
                                     description=description(__doc__))
    parser.add_argument('--out', required=True, help='output folder (matrix.md, matrix.csv)')
    parser.add_argument('--scenarios', nargs='+', metavar='FILE',
                        help=f'conditions files ("{DEFAULTS}": the paper\'s); default: '
                        f'{DEFAULTS} and config/scenarios/*.yaml but paper_*')
    parser.add_argument('--methods', nargs='+', metavar='FILE',
                        help=f'method files ("{DEFAULTS}": method 1); default: {DEFAULTS} '
                        'and config/methods/*.yaml')
    parser.add_argument('--metrics', help='comma-separated metrics of the table (default: '
                        + ','.join(MATRIX_METRICS) + ')')
    parser.add_argument('--workers', type=int, default=None,
                        help='local processes (default: all cores)')
    parser.add_argument('--scheduler', help='Dask scheduler address, e.g. tcp://host:8786')
    parser.add_argument('--plain-python', action='store_true',
                        help='the plain-Python plant instead of the compiled RK4')
    parser.add_argument('--quiet', action='store_true', help='no progress bar')
    args = parser.parse_args(argv)
    try:
        scenarios = [entry_of(f, DEFAULT_SCENARIO_NAME) for f in args.scenarios] \
            if args.scenarios else default_scenarios()
        methods = [entry_of(f, DEFAULT_METHOD_NAME) for f in args.methods] \
            if args.methods else default_methods()
        metrics = tuple(m.strip() for m in args.metrics.split(',') if m.strip()) \
            if args.metrics else MATRIX_METRICS
        unknown = [m for m in metrics if m not in known_metrics()]
        if unknown or not metrics:
            hints = ''.join(did_you_mean(m, known_metrics()) for m in unknown[:1])
            raise ConfigError(f'--metrics: unknown {unknown or "(none given)"}{hints}; '
                              f'known: {", ".join(known_metrics())}')
        if args.workers is not None and args.workers < 1:
            raise ConfigError(f'--workers must be >= 1, got {args.workers}')
        md_path, csv_path = run_matrix(scenarios, methods, args.out, args.workers,
                                       args.scheduler, metrics, not args.plain_python,
                                       progress=not args.quiet)
    except ConfigError as error:
        print(f'error: {error}', file=sys.stderr)
        return 2
    print(f'{len(scenarios)} scenarios x {len(methods)} methods: {md_path}, {csv_path}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
