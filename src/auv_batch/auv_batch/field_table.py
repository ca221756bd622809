"""Fin travel, propeller steps and tracking of method files on noisy data (docs/field.md).

    python -m auv_batch.field_table [--scenario FILE] [--methods FILE ...] [--sensors FILE ...]

For each sensor preset and method file (layered after the scenario: scenario, method,
sensors): commanded fin travel after 60 s (stern plane / rudder, deg/s), propeller command
steps >= 500 rpm after 60 s, the mean distance to the path after 150 s (the true pose),
and whether the path was completed; a markdown table. The metrics are auv_eval.metrics'
(judged on the truth when the sensor model is on).
"""

import argparse
import math
import os
import sys
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from auv_batch.batch import batch_metrics, run_batch, run_data
from auv_bringup.scenario import load_scenario
from auv_common.heartbeat import Heartbeat
from auv_common.params import ConfigError, config_dir
from auv_eval.compute import truth_view

DISTANCE_AFTER_S = 150.0
METHODS = ('scenarios/paper_method1.yaml', 'methods/method2.yaml', 'methods/field.yaml')
SENSORS = ('sensors/off.yaml', 'sensors/white_0.1m.yaml', 'sensors/white_0.5m.yaml')


def mean_distance_after(run, after_s=DISTANCE_AFTER_S):
    """Mean of sqrt(y_e^2 + z_e^2), m, over the instants t >= after_s of a RunData's
    path/errors (truth_view first for a run with a sensor model); NaN if none."""
    errors = run.get('path/errors')
    keep = errors.t >= after_s
    if not np.any(keep):
        return math.nan
    return float(np.mean(np.hypot(errors['y_e'][keep], errors['z_e'][keep])))


def field_figures(files, fast=True):
    """{stern_deg_s, rudder_deg_s, prop_steps, distance_m, complete, t_end} of one batch
    run of the scenario files (applied in order)."""
    scenario = load_scenario(list(files))
    result = run_batch(scenario, fast=fast)
    return figures_of(result, scenario.name, batch_metrics(result, scenario.name))


def figures_of(result, name, m):
    """field_figures of a BatchResult `result` (run `name`) and its metrics `m`."""
    return {'stern_deg_s': math.degrees(m.stern_plane_cmd_tv_after_radps),
            'rudder_deg_s': math.degrees(m.rudder_cmd_tv_after_radps),
            'prop_steps': int(m.propeller_steps_after),
            'distance_m': mean_distance_after(truth_view(run_data(result, name))),
            'complete': bool(result.complete), 't_end': float(result.t[-1])}


def figure_cells(f):
    """The table's cells of one run's field_figures `f`: fin travel 'stern / rudder'
    (deg/s, 2 decimals), propeller steps, mean distance ('0.277 m')."""
    return (f'{f["stern_deg_s"]:.2f} / {f["rudder_deg_s"]:.2f}', f'{f["prop_steps"]}',
            f'{f["distance_m"]:.3f} m')


def _row(job):
    scenario, method, sensors = job
    files = [scenario] if os.path.abspath(method) == os.path.abspath(scenario) \
        else [scenario, method]
    return job, field_figures(files + [sensors])


def _status(jobs, futures):
    """The progress line's text: runs done of all, and the first one not yet done."""
    done = sum(f.done() for f in futures)
    left = [f'{os.path.basename(m)} with {os.path.basename(s)}'
            for (_, m, s), f in zip(jobs, futures) if not f.done()]
    text = f'{done} of {len(jobs)} batch runs done'
    if left:
        text += f'; not yet done: {left[0]}' + (f' and {len(left) - 1} more'
                                                 if len(left) > 1 else '')
    return text


def _config(name):
    """A file as given, else under the repository's config/ (cwd), else the installed one."""
    for path in (name, os.path.join('config', name), os.path.join(config_dir(), name)):
        if os.path.exists(path):
            return path
    return name


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--scenario', default='scenarios/paper_method1.yaml',
                        help='scenario file (default: the paper, method 1)')
    parser.add_argument('--methods', nargs='+', default=list(METHODS),
                        help='method files (paper_method1.yaml itself: method 1 alone)')
    parser.add_argument('--sensors', nargs='+', default=list(SENSORS), help='sensor presets')
    parser.add_argument('--workers', type=int, default=2)
    args = parser.parse_args(argv)
    scenario = _config(args.scenario)
    jobs = [(scenario, _config(m), _config(s)) for s in args.sensors for m in args.methods]
    for path in {p for job in jobs for p in job}:
        if not os.path.exists(path):
            print(f'error: no such file: {path}', file=sys.stderr)
            return 2
    print('| sensors | method | fin travel stern / rudder, deg/s | propeller steps >= 500 rpm '
          '| mean distance to the path after 150 s | path |')
    print('|---|---|---|---|---|---|')
    try:
        with ProcessPoolExecutor(max(1, args.workers)) as pool:
            futures = [pool.submit(_row, job) for job in jobs]
            with Heartbeat('field_table', lambda: _status(jobs, futures), announce=False):
                for future in futures:
                    (_, method, sensors), f = future.result()
                    print(f'| {os.path.basename(sensors)} | {os.path.basename(method)} | '
                          + ' | '.join(figure_cells(f)) + ' | '
                          f'{"complete" if f["complete"] else "NOT complete"} at '
                          f'{f["t_end"]:.1f} s |', flush=True)
    except ConfigError as error:
        print(f'error: {error}', file=sys.stderr)
        return 2
    return 0


if __name__ == '__main__':
    sys.exit(main())
