"""Speed and memory of batch runs and Monte Carlo sweeps (printed, never asserted).

    python -m auv_batch.bench_batch [--runs N] [--sweep FILE]

1. numba compile time of the plant's RK4 kernel (a fresh cache folder, a subprocess);
2. one batch run of the paper scenario (method 1), best and median of 5: plain-Python
   plant vs compiled plant, simulated over wall time, and their ratio;
3. a sweep of N runs per method (config/sweeps/robustness.yaml) on all cores: runs per
   minute, compiled vs plain Python (the plain sweep with N // 4 runs per method), and
   the peak RSS of the parent and of the largest worker.
"""

import argparse
import os
import resource
import subprocess
import sys
import tempfile
import threading
import time

import psutil

from auv_batch.batch import run_batch
from auv_batch.sweep import load_sweep
from auv_batch.sweep_run import run_sweep
from auv_bringup.scenario import load_scenario
from auv_common.cli import description
from auv_common.params import config_dir

COMPILE = ('import time; t = time.perf_counter(); '
           'from auv_batch.fast_plant import rk4_substeps; import numpy as np; '
           'from auv_common.vehicle_model import coupled_coefficients; '
           'from auv_common.params import vehicle_from_parameters; '
           'from auv_bringup.scenario import load_scenario; '
           'c = coupled_coefficients(vehicle_from_parameters(load_scenario().node("plant"))); '
           'rk4_substeps(np.zeros(12), c, np.zeros((11, 12)), 0.02, 5); '
           'print(time.perf_counter() - t)')


def compile_time():
    """Seconds to import and compile the kernel with an empty cache, then with the cache."""
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        cold = float(subprocess.check_output([sys.executable, '-c', COMPILE], env=env))
        warm = float(subprocess.check_output([sys.executable, '-c', COMPILE], env=env))
    return cold, warm


def one_run(fast, repeats=5):
    """(simulated s, best wall s, median wall s) of `repeats` paper runs (method 1)."""
    scenario = load_scenario(os.path.join(config_dir(), 'scenarios', 'paper_method1.yaml'))
    run_batch(load_scenario(overrides={'runner': {'duration': 1.0}}), fast=fast)  # warm up
    walls = []
    for _ in range(repeats):
        start = time.perf_counter()
        result = run_batch(scenario, fast=fast)
        walls.append(time.perf_counter() - start)
    walls.sort()
    return result.t[-1], walls[0], walls[len(walls) // 2]


class PeakRSS:
    """Samples the RSS of this process and its children every 0.2 s in a thread."""

    def __init__(self):
        self.parent = self.child = self.total = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def _run(self):
        me = psutil.Process()
        while not self._stop.is_set():
            try:
                parent = me.memory_info().rss
                children = [c.memory_info().rss for c in me.children(recursive=True)]
            except psutil.Error:
                continue
            self.parent = max(self.parent, parent)
            self.child = max([self.child] + children)
            self.total = max(self.total, parent + sum(children))
            self._stop.wait(0.2)

    def __enter__(self):
        self._thread.start()
        return self

    def __exit__(self, *exc):
        self._stop.set()
        self._thread.join()


def sweep_rate(path, runs, fast, out):
    sweep = load_sweep(path)
    sweep.runs, sweep.fast = runs, fast
    with PeakRSS() as peak:
        start = time.perf_counter()
        run_sweep(sweep, out, progress=False)
        wall = time.perf_counter() - start
    n = runs * len(sweep.methods)
    return n, wall, peak


def main(argv=None):
    parser = argparse.ArgumentParser(prog='python -m auv_batch.bench_batch',
                                     description=description(__doc__))
    parser.add_argument('--runs', type=int, default=20, help='sweep runs per method')
    parser.add_argument('--sweep', default=os.path.join(config_dir(), 'sweeps',
                                                        'robustness.yaml'))
    parser.add_argument('--skip-plain', action='store_true',
                        help='no plain-Python sweep (for a long memory run)')
    args = parser.parse_args(argv)
    cold, warm = compile_time()
    print(f'numba RK4 kernel: {cold:.2f} s to compile (empty cache), {warm:.2f} s with the '
          f'cache (import + load + first call)')
    sim, plain, plain_median = one_run(False)
    _sim, fast, fast_median = one_run(True)
    print(f'one batch run, paper scenario ({sim:.0f} s simulated), best (median) of 5: plain '
          f'Python {plain:.3f} s (x{sim / plain:.0f} real time; median {plain_median:.3f} s), '
          f'compiled plant {fast:.3f} s (x{sim / fast:.0f}; median {fast_median:.3f} s '
          f'x{sim / fast_median:.0f}); ratio {plain / fast:.2f}')
    with tempfile.TemporaryDirectory() as out:
        n, wall, peak = sweep_rate(args.sweep, args.runs, True, os.path.join(out, 'fast'))
        print(f'sweep, compiled RK4: {n} runs on {os.cpu_count()} cores in {wall:.1f} s = '
              f'{n / wall * 60:.0f} runs/min; peak RSS parent {peak.parent / 2**20:.0f} MiB, '
              f'largest worker {peak.child / 2**20:.0f} MiB, all {peak.total / 2**20:.0f} MiB')
        if not args.skip_plain:
            runs = max(1, args.runs // 4)
            n2, wall2, _ = sweep_rate(args.sweep, runs, False, os.path.join(out, 'plain'))
            print(f'sweep, plain Python: {n2} runs in {wall2:.1f} s = {n2 / wall2 * 60:.0f} '
                  f'runs/min; ratio {(n / wall) / (n2 / wall2):.2f}')
    own = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    kids = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    print(f'max RSS (getrusage): this process {own:.0f} MiB, largest child {kids:.0f} MiB')
    return 0


if __name__ == '__main__':
    sys.exit(main())
