"""Where one batch run's CPU time goes, per control instant (no ROS).

    python -m auv_batch.loop_profile [SCENARIO ...] [--plain]

One auv_batch.batch.BatchRun of the scenario (default: the paper, method 1), with the
compiled plant unless --plain, its step objects timed one call at a time with
time.process_time_ns (CPU time of this process: the machine may be shared): the plant's
step (of which the RK4 substeps, `integrate`), the path step (navigation filter and
virtual target), the guidance step, the autopilot step and the two message round trips
(odometry, target). What is left of the loop is its storage of the rows and the
conversions between the steps. Before the loop: the numba import and cache load (the
compiled plant's module, imported here first) and the run's construction; after it,
the metrics of the result (auv_eval.compute_metrics). The first call of each step is
counted apart (numba loads a compiled function's cache at its first call). The timers
cost a few us a call, which this measures on an empty call and leaves in the figures
(the table says how much).
"""

import argparse
import sys
import time

from auv_batch import batch
from auv_bringup.scenario import load_scenario
from auv_common.cli import description
from auv_common.params import ConfigError


class Timer:
    """Wraps a callable; adds its CPU time (ns) and calls."""

    def __init__(self, function):
        self.function = function
        self.ns = 0
        self.calls = 0
        self.first_ns = 0     # the first call's (a compiled function's cache load)

    def __call__(self, *args, **kwargs):
        start = time.process_time_ns()
        try:
            return self.function(*args, **kwargs)
        finally:
            elapsed = time.process_time_ns() - start
            if self.calls == 0:
                self.first_ns = elapsed
            self.ns += elapsed
            self.calls += 1


def timer_cost_ns(calls=20000):
    """The CPU cost of one Timer call around an empty function, ns."""
    empty = Timer(lambda: None)
    start = time.process_time_ns()
    for _ in range(calls):
        empty()
    return (time.process_time_ns() - start) / calls


def profile(scenario, fast=True):
    """{part: (CPU s, calls)} of one run of `scenario`, and the run's BatchResult."""
    parts = {}
    start = time.process_time_ns()
    if fast:
        # imported here, where it is timed: numba's import and the plant's cache load
        import auv_batch.fast_plant  # noqa: F401, PLC0415 (timed: numba and the cache)
    parts['numba import and cache load'] = (time.process_time_ns() - start, 1)
    start = time.process_time_ns()
    run = batch.BatchRun(scenario, fast=fast)
    parts['construction (path, laws, plant)'] = (time.process_time_ns() - start, 1)
    timers = {
        'plant step (whole)': (run.plant, 'step'),
        '  of which RK4 (integrate)': (run.plant, 'integrate'),
        'path step (virtual target)': (run.path_step, 'step'),
        'guidance step': (run.guidance_step, 'step'),
        'autopilot step': (run.autopilot_step, 'step'),
        'odometry round trip': (batch, 'odometry_round_trip'),
        'target round trip': (batch, 'target_round_trip'),
    }
    saved = {name: getattr(owner, attr) for name, (owner, attr) in timers.items()}
    for name, (owner, attr) in list(timers.items()):
        timers[name] = Timer(saved[name])
        setattr(owner, attr, timers[name])
    try:
        start = time.process_time_ns()
        result = run.run(bool(scenario.runner['stop_at_path_end']))
        loop = time.process_time_ns() - start
    finally:   # the module's functions back (the run's own objects are dropped)
        batch.odometry_round_trip = saved['odometry round trip']
        batch.target_round_trip = saved['target round trip']
    firsts = sum(t.first_ns for name, t in timers.items() if not name.startswith('  '))
    parts['first calls of the steps (compiled code\'s cache load)'] = (firsts, 1)
    inner = sum(t.ns for name, t in timers.items() if not name.startswith('  '))
    parts.update({name: (t.ns - t.first_ns, t.calls - 1) for name, t in timers.items()})
    parts['loop: storage and conversions (the rest)'] = (loop - inner, len(result.t))
    parts['loop total, first calls apart'] = (loop - firsts, len(result.t))
    start = time.process_time_ns()
    batch.batch_metrics(result, scenario.name)
    parts['metrics of the result'] = (time.process_time_ns() - start, 1)
    return {k: (ns * 1e-9, calls) for k, (ns, calls) in parts.items()}, result


def table(parts, instants, timer_ns):
    """The markdown lines of `parts` (profile's)."""
    loop = parts['loop total, first calls apart'][0]
    lines = ['| part | CPU s | calls | us per instant | share of the loop |',
             '|---|---|---|---|---|']
    for name, (seconds, calls) in parts.items():
        per = f'{seconds / instants * 1e6:.1f}' if calls > 1 else ''
        share = f'{100.0 * seconds / loop:.0f} %' if calls > 1 else ''
        lines.append(f'| {name} | {seconds:.3f} | {calls} | {per} | {share} |')
    lines.append(f'\n{instants} control instants; each timed call includes the timer\'s own '
                 f'{timer_ns / 1000:.1f} us.')
    return lines


def main(argv=None):
    parser = argparse.ArgumentParser(prog='python -m auv_batch.loop_profile',
                                     description=description(__doc__))
    parser.add_argument('scenario', nargs='*', help='scenario parameter file(s) (default: '
                        'the paper, method 1)')
    parser.add_argument('--plain', action='store_true', help='the plain-Python plant')
    args = parser.parse_args(argv)
    try:
        scenario = load_scenario(args.scenario or None)
    except ConfigError as error:
        print(f'error: {error}', file=sys.stderr)
        return 2
    parts, result = profile(scenario, fast=not args.plain)
    plant = 'plain-Python plant' if args.plain else 'compiled plant (--fast)'
    print(f'{scenario.name}, {plant}: {result.status} at t = {result.t[-1]:.1f} s\n')
    for line in table(parts, len(result.t), timer_cost_ns()):
        print(line)
    return 0


if __name__ == '__main__':
    sys.exit(main())
