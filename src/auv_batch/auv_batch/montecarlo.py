"""Monte Carlo robustness from a sweep file: N sampled scenarios per method, run with the
batch runner (no ROS), one row of metrics per run streamed to a CSV file, then a report
(failure rates beside their thresholds, the methods compared seed by seed: wins and the
median paired difference with a bootstrap interval, quantile tables, box plots, the
failures with their seeds).

    python -m auv_batch.montecarlo config/sweeps/robustness.yaml --out runs/mc
    python -m auv_batch.montecarlo SWEEP --out DIR --workers 2          # local processes
    python -m auv_batch.montecarlo SWEEP --out DIR --scheduler tcp://host:8786   # Dask
    python -m auv_batch.montecarlo SWEEP --rerun 1007 --method method1  # one run again
    python -m auv_batch.montecarlo SWEEP --report DIR   # the report again from runs.csv

The sweep file and its samples are auv_batch.sweep's, the runs auv_batch.sweep_run's, the
paired statistics auv_batch.paired's and the report auv_batch.sweep_report's; this module
is the command. The sweep file format is in docs/batch.md.
"""

import argparse
import json
import os
import sys
import time

from auv_batch.sweep import load_sweep
from auv_batch.sweep_report import write_report
from auv_batch.sweep_run import SweepInterrupted, run_one, run_sweep
from auv_common.cli import description, did_you_mean
from auv_common.params import ConfigError


def argument_parser():
    """The command line's options."""
    parser = argparse.ArgumentParser(prog='python -m auv_batch.montecarlo',
                                     description=description(__doc__))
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
    parser.add_argument('--report', metavar='DIR',
                        help='no runs: write DIR/report.md again from DIR/runs.csv')
    return parser


def sweep_of(args):
    """The sweep file with the options that change it (--runs, --plain-python) applied
    and --method checked: ConfigError."""
    sweep = load_sweep(args.sweep)
    if args.runs is not None:
        if args.runs < 1:
            raise ConfigError(f'--runs must be >= 1, got {args.runs}')
        sweep.runs = args.runs
    sweep.fast = not args.plain_python
    if args.method is not None and args.method not in sweep.methods:
        raise ConfigError(f'--method {args.method!r}: the sweep has {list(sweep.methods)}'
                          f'{did_you_mean(args.method, sweep.methods)}')
    return sweep


def main(argv=None):
    args = argument_parser().parse_args(argv)
    try:
        sweep = sweep_of(args)
    except ConfigError as error:
        print(f'error: {error}', file=sys.stderr)
        return 2
    if args.report is not None:
        csv_path = os.path.join(args.report, 'runs.csv')
        if not os.path.isfile(csv_path):
            print(f'error: --report {args.report}: no runs.csv there', file=sys.stderr)
            return 2
        print(write_report(sweep, csv_path, args.report))
        return 0
    if args.rerun is not None:
        for method in [args.method] if args.method else list(sweep.methods):
            print(json.dumps(run_one(sweep, method, args.rerun), default=str))
        return 0
    if not args.out:
        print('error: --out is required (or --rerun SEED)', file=sys.stderr)
        return 2
    start = time.perf_counter()
    try:
        csv_path = run_sweep(sweep, args.out, args.workers, args.scheduler,
                             progress=not args.quiet)
    except SweepInterrupted as stop:
        return interrupted_report(sweep, stop, args)
    except KeyboardInterrupt:  # a second Ctrl-C while the runs under way finished
        print('\ninterrupted: nothing reported', file=sys.stderr)
        return 130
    wall = time.perf_counter() - start
    n = sweep.runs * len(sweep.methods)
    print(f'{n} runs in {wall:.1f} s ({n / wall * 60:.0f} runs/min): {csv_path}, '
          f'{os.path.join(args.out, "report.md")}')
    return 0


def interrupted_report(sweep, stop, args):
    """After Ctrl-C: say what finished, write the report of those runs (when there are
    any) and how to write it again; exit code 130 (as an interrupted shell command)."""
    out = os.path.dirname(stop.csv_path)
    print(f'\ninterrupted: {stop.done} of {stop.total} runs finished, in {stop.csv_path}',
          file=sys.stderr)
    if stop.done:
        try:
            report = write_report(sweep, stop.csv_path, out)
            with open(report, encoding='utf-8') as stream:
                title, rest = stream.read().split('\n', 1)
            with open(report, 'w', encoding='utf-8') as stream:
                stream.write(f'{title}\n\n**Interrupted (Ctrl-C): {stop.done} of {stop.total} '
                             f'runs finished; this report is of those.**\n{rest}')
            print(f'report of those runs: {os.path.join(out, "report.md")} (again: '
                  f'python -m auv_batch.montecarlo {args.sweep} --report {out})',
                  file=sys.stderr)
        except KeyboardInterrupt:
            print(f'no report written; write it with: python -m auv_batch.montecarlo '
                  f'{args.sweep} --report {out}', file=sys.stderr)
    return 130


if __name__ == '__main__':
    sys.exit(main())
