"""The runs of a sweep: one run of a method on the sample of a seed (run_one, batch_row),
every (method, seed) on local processes or a Dask cluster, streamed to runs.csv
(run_sweep), with a one-line progress bar (Progress)."""

import math
import os
import signal
import sys
import time
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

from auv_batch.batch import BatchRun, batch_metrics
from auv_batch.compiled_loop import run_compiled
from auv_batch.runs_csv import write_rows
from auv_batch.sweep import (DERIVED_METRICS, as_sweep, classify, cross_track_of,
                             metric_settings, plant_vehicle, sample)
from auv_batch.sweep_report import write_report
from auv_bringup.scenario import load_scenario
from auv_common.params import ConfigError
from auv_common.vehicle_model import AttitudeSingularityError
from auv_eval.metrics import RunMetrics

FIXED_COLUMNS = ('method', 'seed', 'status', 'failure', 'error', 'engine', 'wall_s',
                 'sim_s')


# exceptions that end a batch run as a row (status 'error'), not as a crash of the sweep
RUN_EXCEPTIONS = (AttitudeSingularityError, FloatingPointError, OverflowError,
                  ZeroDivisionError)


def batch_row(scenario, name, vehicle=None, fast=True, settings=None):
    """One batch run of a loaded `scenario` (to the path's end when runner.stop_at_path_end,
    else runner.duration) and its metrics: {'status', 'error', 'engine', 'sim_s',
    'wall_s'}, every
    scalar of RunMetrics (auv_eval.metrics: the one definition; NaN where a run gives
    none) and rms_cross_track_conv_m. `vehicle`: the plant's VehicleParams (None: the
    scenario's); `settings`: a dict of MetricSettings fields. A run that raises one of
    RUN_EXCEPTIONS has status 'error' and the metrics of what it ran; a ConfigError or
    ValueError status 'config_error'. `fast`: the closed loop compiled where it can be
    (auv_batch.compiled_loop; 'engine' says 'compiled', or why the Python steps ran it),
    else the Python steps ('engine' 'python')."""
    row = {'status': '', 'error': '', 'engine': '', 'sim_s': 0.0}
    start = time.perf_counter()
    metrics = RunMetrics(name=name).scalars()
    try:
        stop = bool(scenario.runner['stop_at_path_end'])
        if fast:
            result, note = run_compiled(scenario, vehicle, stop, catch=RUN_EXCEPTIONS)
            row['engine'] = note or 'compiled'
        else:
            result = BatchRun(scenario, vehicle).run(stop, catch=RUN_EXCEPTIONS)
            row['engine'] = 'python'
        row['status'], row['error'] = result.status, result.error
        row['sim_s'] = float(result.t[-1]) if len(result.t) else 0.0
        if len(result.t) >= 2:
            metrics = batch_metrics(result, name, metric_settings(settings or {})).scalars()
    except (ConfigError, ValueError) as error:
        row['status'], row['error'] = 'config_error', f'{type(error).__name__}: {error}'
    row['wall_s'] = time.perf_counter() - start
    metrics['rms_cross_track_conv_m'] = cross_track_of(metrics)
    row.update({k: float(v) for k, v in metrics.items()})
    return row


def run_one(sweep, method, seed):
    """Run `method` on the sample of `seed`; returns the CSV row (a flat dict).
    Deterministic: the same (sweep, method, seed) gives the same row (but wall_s)."""
    sw = as_sweep(sweep)
    smp = sample(sw, seed)
    row = {'method': method, 'seed': int(seed), 'status': '', 'failure': '', 'error': ''}
    start = time.perf_counter()
    try:
        scenario = load_scenario(sw.methods[method], overrides=smp.overrides)
        vehicle = plant_vehicle(scenario, smp.factors)
    except (ConfigError, ValueError) as error:
        metrics = RunMetrics(name=method).scalars()
        metrics['rms_cross_track_conv_m'] = math.nan
        row.update({k: float(v) for k, v in metrics.items()})
        row.update(status='config_error', error=f'{type(error).__name__}: {error}', sim_s=0.0)
    else:
        row.update(batch_row(scenario, method, vehicle, sw.fast, sw.metric_settings))
    row['wall_s'] = time.perf_counter() - start
    row['failure'] = classify(row, sw, row['status'], row['error'])
    row.update({f'p.{k}': v for k, v in smp.values.items()})
    return row


def _run_chunk(function, payload, tasks):
    """function(payload, *task) over a list of tasks: one worker call for several runs."""
    return [function(payload, *task) for task in tasks]


# --- Many runs ---
class Progress:
    """A one-line progress bar on a stream (no dependency)."""

    def __init__(self, total, stream=sys.stderr, enabled=True):
        self.total, self.done, self.failed = total, 0, 0
        self.stream, self.enabled, self.start = stream, enabled, time.perf_counter()

    def update(self, row):
        self.done += 1
        self.failed += bool(row.get('failure'))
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


def iter_results_local(function, payload, tasks, workers, chunk=4):
    """function(payload, *task) of every task, yielded as they complete, on `workers` local
    processes (1: in this process, in order). `function` is a module-level function (it
    is pickled to the workers), `payload` plain data sent with each chunk of `chunk`
    tasks; at most 2 chunks per worker are in flight, so results stream out and memory
    stays bounded."""
    if workers <= 1:
        for task in tasks:
            yield function(payload, *task)
        return
    chunks = _chunks(tasks, chunk)
    # The workers ignore SIGINT: Ctrl-C reaches the whole process group, and only this
    # process acts on it (no worker traceback). Then the queued chunks are cancelled and
    # the workers ended at once: a chunk under way would finish only to be dropped.
    with ProcessPoolExecutor(max_workers=workers, initializer=_ignore_sigint) as pool:
        pending, queue = set(), list(reversed(chunks))
        try:
            while queue or pending:
                while queue and len(pending) < 2 * workers:   # bounded: rows stream out
                    pending.add(pool.submit(_run_chunk, function, payload, queue.pop()))
                done, pending = wait(pending, return_when=FIRST_COMPLETED)
                for future in done:
                    yield from future.result()
        except BaseException:
            # ProcessPoolExecutor has no public terminate; its worker processes are in
            # _processes (CPython 3.8-3.13), which shutdown() clears.
            workers_now = list((getattr(pool, '_processes', None) or {}).values())
            for process in workers_now:
                process.terminate()
            pool.shutdown(wait=False, cancel_futures=True)
            raise


def _ignore_sigint():
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def iter_results_dask(function, payload, tasks, scheduler, chunk=4):
    """As iter_results_local, on the Dask cluster at `scheduler` (an address or a
    distributed.Client / LocalCluster); `payload` is scattered once to every worker."""
    # distributed is imported here, not with the module: it is needed only with a Dask
    # scheduler, and an installation without it runs on local processes
    from distributed import Client, as_completed  # noqa: PLC0415 (only with --scheduler)
    client = scheduler if isinstance(scheduler, Client) else Client(scheduler)
    try:
        shared = client.scatter(payload, broadcast=True)
        futures = [client.submit(_run_chunk, function, shared, part, pure=False)
                   for part in _chunks(tasks, chunk)]
        for future in as_completed(futures):
            yield from future.result()
            future.release()
    finally:
        if client is not scheduler:
            client.close()


def iter_rows_local(sweep, tasks, workers):
    """Rows of run_one as they complete, on `workers` local processes (1: in this one)."""
    yield from iter_results_local(run_one, sweep.to_dict(), tasks, workers)


def iter_rows_dask(sweep, tasks, scheduler):
    """Rows of run_one as they complete on the Dask cluster at `scheduler`."""
    yield from iter_results_dask(run_one, sweep.to_dict(), tasks, scheduler)


def columns_of(sweep):
    """The CSV header: fixed columns, every scalar metric, then the drawn values."""
    metrics = list(RunMetrics(name='').scalars()) + list(DERIVED_METRICS)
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
    try:
        for _ in write_rows(csv_path, header, rows, bar):
            pass
    except KeyboardInterrupt:
        raise SweepInterrupted(csv_path, bar.done, len(tasks)) from None
    write_report(sweep, csv_path, out_dir)
    return csv_path


class SweepInterrupted(Exception):
    """Ctrl-C during a sweep: runs.csv holds the `done` runs of `total` that finished."""

    def __init__(self, csv_path, done, total):
        super().__init__(f'interrupted after {done} of {total} runs')
        self.csv_path, self.done, self.total = csv_path, done, total
