"""Runs a minute of the robustness sweep's runs with the compiled loop, against BatchRun's
Python steps measured in the same process (no ROS, one core).

    python -m auv_batch.compiled_rate [--sweep FILE] [--seeds N]

For each seed (the sweep's seed, seed + 1, ...) and each method of the sweep
(config/sweeps/robustness.yaml: the paper's methods 1 and 2 on sampled currents, plant
coefficients and initial poses), a run as auv_batch.sweep_run.run_one makes it: the
sample, the scenario, the plant's vehicle, the run, its metrics (auv_eval). Each run is
made three ways in turn, in this process: compiled (auv_batch.compiled_loop.run_compiled),
BatchRun with the compiled plant (--fast) and BatchRun in plain Python. Times are CPU
time of this process (time.process_time: the machine may be shared), split into the
sweep's own work (sample, scenario, vehicle), the run and the metrics. Runs a minute are
per core (60 s over the CPU of a run); on 2 cores a sweep gets at most twice that.
The first compiled run of each method (numba's cache load, or the compile) is counted
apart.
"""

import argparse
import os
import resource
import sys
import time
from concurrent.futures import ProcessPoolExecutor

from auv_batch.batch import BatchRun, batch_metrics
from auv_batch.compiled_loop import run_compiled
from auv_batch.sweep import load_sweep, metric_settings, plant_vehicle, sample
from auv_bringup.scenario import load_scenario
from auv_common.cli import description
from auv_common.params import ConfigError, config_dir
from auv_common.vehicle_model import AttitudeSingularityError

CATCH = (AttitudeSingularityError, FloatingPointError, OverflowError, ZeroDivisionError)
WAYS = ('compiled loop', 'BatchRun --fast', 'BatchRun plain Python')


def one_run(sweep, method, seed, way):
    """CPU s of (setup, run, metrics) of one run of the sweep made `way`, and a note
    (the compiled loop's: '' when it ran compiled)."""
    start = time.process_time()
    drawn = sample(sweep, seed)
    scenario = load_scenario(sweep.methods[method], overrides=drawn.overrides)
    vehicle = plant_vehicle(scenario, drawn.factors)
    setup = time.process_time()
    stop = bool(scenario.runner['stop_at_path_end'])
    note = ''
    if way == WAYS[0]:
        result, note = run_compiled(scenario, vehicle, stop, catch=CATCH)
    else:
        result = BatchRun(scenario, vehicle, fast=way == WAYS[1]).run(stop, catch=CATCH)
    ran = time.process_time()
    if len(result.t) >= 2:
        batch_metrics(result, method, metric_settings(sweep.metric_settings or {}))
    return (setup - start, ran - setup, time.process_time() - ran), note


def measure(sweep, seeds):
    """{way: [(setup, run, metrics) per run]}, the first compiled run's CPU s, the notes
    of runs that did not run compiled."""
    times = {way: [] for way in WAYS}
    start = time.process_time()
    for method in sweep.methods:   # each method's loop: numba's cache load
        one_run(sweep, method, sweep.seed, WAYS[0])
    first = time.process_time() - start
    notes = []
    for seed in range(sweep.seed, sweep.seed + seeds):
        for method in sweep.methods:
            for way in WAYS:
                parts, note = one_run(sweep, method, seed, way)
                times[way].append(parts)
                if note:
                    notes.append(f'{method} seed {seed}: {note}')
    return times, first, notes


def _pool_task(task):
    """One run in a worker of `pool_rate`: (sweep, method, seed, way) -> its note."""
    sweep, method, seed, way = task
    return one_run(sweep, method, seed, way)[1]


def pool_rate(sweep, seeds, way, workers):
    """(runs, wall s, the workers' CPU s) of seeds x methods runs made `way` by a pool
    of `workers` fresh processes (each loads numba's cache once, as a sweep's would)."""
    tasks = [(sweep, method, seed, way) for seed in range(sweep.seed, sweep.seed + seeds)
             for method in sweep.methods]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    with ProcessPoolExecutor(workers) as pool:
        list(pool.map(_pool_task, tasks, chunksize=max(1, len(tasks) // (4 * workers))))
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return len(tasks), wall, cpu


def pool_lines(sweep, seeds, workers):
    """The lines of pool_rate for the compiled loop and BatchRun --fast."""
    lines = [f'\nWith {workers} worker processes ({seeds} seeds x {len(sweep.methods)} '
             'methods each; wall time on this machine as loaded, CPU of the workers):',
             '| way | runs | wall s | runs/min (wall) | workers\' CPU per run (ms) |',
             '|---|---|---|---|---|']
    for way in WAYS[:2]:
        runs, wall, cpu = pool_rate(sweep, seeds, way, workers)
        lines.append(f'| {way} | {runs} | {wall:.1f} | {60.0 * runs / wall:.0f} | '
                     f'{1e3 * cpu / runs:.0f} |')
    return lines


def report(times, first, notes):
    """The markdown lines of `measure`'s figures."""
    lines = ['| way | runs | CPU per run: setup, run, metrics (ms) | runs/min per core | '
             'ratio |', '|---|---|---|---|---|']
    base = None
    for way in reversed(WAYS):
        rows = times[way]
        setup, run, metrics = (sum(r[i] for r in rows) / len(rows) for i in range(3))
        total = setup + run + metrics
        base = base or total
        lines.append(f'| {way} | {len(rows)} | {1e3 * total:.1f}: {1e3 * setup:.1f}, '
                     f'{1e3 * run:.1f}, {1e3 * metrics:.1f} | {60.0 / total:.0f} | '
                     f'{base / total:.1f}x |')
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    lines.append(f'\nThe first compiled run of each method (numba\'s cache load or compile) '
                 f'took {first:.2f} s of CPU together, apart; peak memory of the process '
                 f'{peak:.0f} MiB.')
    lines.extend(f'not compiled: {note}' for note in notes)
    return lines


def main(argv=None):
    parser = argparse.ArgumentParser(prog='python -m auv_batch.compiled_rate',
                                     description=description(__doc__))
    parser.add_argument('--sweep', default=os.path.join(config_dir(), 'sweeps',
                                                        'robustness.yaml'))
    parser.add_argument('--seeds', type=int, default=5, help='seeds (runs per method and '
                        'way; default 5)')
    parser.add_argument('--workers', type=int, default=0, help='also run the compiled loop '
                        'and BatchRun --fast on a pool of this many processes (default 0: '
                        'not)')
    parser.add_argument('--pool-seeds', type=int, default=50, help='seeds of the pool runs '
                        '(default 50)')
    args = parser.parse_args(argv)
    try:
        sweep = load_sweep(args.sweep)
    except ConfigError as error:
        print(f'error: {error}', file=sys.stderr)
        return 2
    times, first, notes = measure(sweep, args.seeds)
    print(f'{sweep.name}: {args.seeds} seeds x {len(sweep.methods)} methods, each made '
          f'three ways in turn in this process\n')
    for line in report(times, first, notes):
        print(line)
    if args.workers > 0:
        for line in pool_lines(sweep, args.pool_seeds, args.workers):
            print(line)
    return 0


if __name__ == '__main__':
    # as the imported module (the compiled functions' cache holds their classes by module)
    from auv_batch.compiled_rate import main as module_main
    sys.exit(module_main())
