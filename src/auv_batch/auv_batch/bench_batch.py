"""Speed and memory of batch runs and of the robustness sweep, each beside a reference
measured in the same invocation (printed, never asserted); `make bench`'s batch part.

    python -m auv_batch.bench_batch [--runs N] [--repeats R] [--write-docs]

1. One closed-loop run of the paper scenario (method 1) three ways, alternated, R times
   each: compiled as a whole (auv_batch.compiled_loop.run_compiled), BatchRun with the
   compiled plant (--fast) and BatchRun in plain Python. CPU time of this process per run
   (time.process_time: the machine may be shared), x real time (simulated s over CPU s),
   and the ratios to plain Python. The first run of each way (numba's cache load, or the
   compile with an empty cache) is timed apart, and so is importing the compiled loop (a
   fresh interpreter).
2. The robustness sweep (config/sweeps/robustness.yaml, as `python -m auv_batch.montecarlo`
   runs it, with N runs per method) on 2 worker processes: runs a minute of wall time,
   the workers' CPU per run beside the plain-Python run's CPU of part 1, how many runs
   ran compiled, and the peak memory (RSS sampled every 0.2 s: the parent, the largest
   worker, all together; and getrusage's maximum).
3. The scalar compute limit: a compiled loop of the plant's right-hand side alone
   (auv_common.vehicle_model.coupled_rhs, the 6-DOF model, as the RK4 calls it) timed
   here; a run's evaluations (control instants x RK4 substeps x 4) at that cost give the
   runs a minute the model alone would allow on 2 cores, and how far the compiled run and
   the sweep are from it.

With --write-docs the figures replace the blocks between `<!-- bench: NAME -->` and
`<!-- /bench -->` in docs/speed.md (NAME: batch, sweep, limit), each headed by the date,
the cores and the load average; a page without a block's markers is refused.
"""

import argparse
import datetime
import math
import os
import resource
import subprocess
import sys
import tempfile
import threading
import time

import numba
import numpy as np
import psutil

from auv_batch.batch import BatchRun
from auv_batch.compile_source import compiled
from auv_batch.compiled_loop import run_compiled
from auv_batch.sweep import load_sweep
from auv_batch.sweep_run import run_sweep
from auv_bringup.scenario import load_scenario
from auv_common.cli import description
from auv_common import propeller
from auv_common.params import ConfigError, config_dir, vehicle_from_parameters
from auv_common.vehicle_model import coupled_coefficients, coupled_rhs
from auv_dynamics.plant import actuator_stage_input

WAYS = ('compiled loop', 'BatchRun --fast', 'BatchRun plain Python')
SIMULATOR = 214   # x real time of an outside simulator's closed loop (December 2026; not run)
END = '<!-- /bench -->'
IMPORT = ('import time; t = time.process_time(); import auv_batch.compiled_loop; '
          'print(time.process_time() - t)')
PAGE = os.path.join(os.path.dirname(os.path.realpath(__file__)), '..', '..', '..', 'docs',
                    'speed.md')   # the checkout's page (the package is symlink-installed)


# --- The docs' generated blocks --------------------------------------------------------
def start_marker(name):
    """The line that opens block `name` of a page."""
    return f'<!-- bench: {name} -->'


def write_block(text, name, lines, page='the page'):
    """`text` with the lines between block `name`'s markers replaced by `lines` (the
    markers kept); ValueError (one line) when the page lacks them or has them twice."""
    start = start_marker(name)
    if text.count(start) != 1:
        raise ValueError(f'{page}: needs exactly one "{start}" line, then "{END}" (found '
                         f'{text.count(start)}); add the markers where the figures go')
    i = text.index(start) + len(start)
    j = text.find(END, i)
    if j < 0:
        raise ValueError(f'{page}: "{start}" has no "{END}" after it')
    return text[:i] + '\n' + '\n'.join(lines) + '\n' + text[j:]


def write_docs(path, blocks):
    """Rewrite the page at `path` with every block of {name: lines}; nothing is written
    when one block's markers are missing."""
    with open(path, encoding='utf-8') as page:
        text = page.read()
    for name, lines in blocks.items():
        text = write_block(text, name, lines, page=path)
    with open(path, 'w', encoding='utf-8') as page:
        page.write(text)


def machine_line(load_start):
    """When and where the figures were measured: UTC date, cores, load, versions."""
    now = datetime.datetime.now(datetime.timezone.utc).strftime('%B %d %Y, %H:%M UTC')
    end = os.getloadavg()
    return (f'Measured {now} by `python -m auv_batch.bench_batch` on {os.cpu_count()} '
            f'cores, load average (1, 5, 15 min) {load_start[0]:.1f}, {load_start[1]:.1f}, '
            f'{load_start[2]:.1f} at the start and {end[0]:.1f}, {end[1]:.1f}, {end[2]:.1f} '
            f'at the end; Python {sys.version.split()[0]}, numba {numba.__version__}.')


# --- 1. One run three ways -------------------------------------------------------------
def timed(way, scenario, stop):
    """(CPU s, simulated s, note) of one run of `scenario` made `way`."""
    start = time.process_time()
    note = ''
    if way == WAYS[0]:
        result, note = run_compiled(scenario, stop_on_complete=stop)
    else:
        result = BatchRun(scenario, fast=way == WAYS[1]).run(stop)
    return time.process_time() - start, float(result.t[-1]), note


def import_cost():
    """CPU s of importing the compiled loop (numba and the project) in a fresh process."""
    return float(subprocess.check_output([sys.executable, '-c', IMPORT]))


def one_runs(repeats):
    """{way: sorted CPU s of `repeats` runs}, {way: the first run's CPU s}, simulated s,
    notes: the paper run (method 1) made each way in turn."""
    scenario = load_scenario(os.path.join(config_dir(), 'scenarios', 'paper_method1.yaml'))
    stop = bool(scenario.runner['stop_at_path_end'])
    first, times, notes = {}, {way: [] for way in WAYS}, set()
    for way in WAYS:
        first[way], simulated, note = timed(way, scenario, stop)
    for _ in range(repeats):
        for way in WAYS:
            cpu, simulated, note = timed(way, scenario, stop)
            times[way].append(cpu)
            notes.add(note)
    return {w: sorted(t) for w, t in times.items()}, first, simulated, notes - {''}


def run_lines(times, first, simulated, imported):
    """The markdown of part 1."""
    median = {way: t[len(t) // 2] for way, t in times.items()}
    plain = median[WAYS[2]]
    lines = [f'One closed-loop run of the paper scenario, method 1 ({simulated:.0f} s '
             f'simulated), made {len(times[WAYS[0]])} time(s) each way in turn by '
             '`python -m auv_batch.bench_batch`, CPU time of one process:', '',
             '| way | CPU per run, median (best) | x real time | first run in the process '
             '| plain Python over it |', '|---|---|---|---|---|']
    for way in WAYS:
        lines.append(f'| {way} | {1e3 * median[way]:.1f} ms ({1e3 * times[way][0]:.1f}) | '
                     f'x{simulated / median[way]:,.0f} | {first[way]:.2f} s | '
                     f'**{plain / median[way]:.1f}x** |')
    compiled_x = simulated / median[WAYS[0]]
    lines += ['', f'Importing the compiled loop (numba and the project, a fresh '
              f'interpreter) costs {imported:.2f} s of CPU, and its first run '
              f'{first[WAYS[0]]:.2f} s (the cache load of its functions; tens of seconds '
              f'with an empty cache): once per process, apart from the runs above. The '
              f'targets: about 10x plain Python (here {plain / median[WAYS[0]]:.1f}x); at '
              f'least 20x a well-known outside Python AUV simulator\'s REMUS-100 closed '
              f'loop, which is not shipped and not run here: against its x{SIMULATOR}, '
              f'measured beside this project on another day (December 2026), the compiled '
              f'run is {compiled_x / SIMULATOR:.0f}x (not a same-run ratio).']
    return lines


# --- 2. The sweep ----------------------------------------------------------------------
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


def _cpu(usage):
    return usage.ru_utime + usage.ru_stime


def engines(csv_path):
    """{engine column value: runs} of a sweep's runs.csv."""
    with open(csv_path, encoding='utf-8') as rows:
        header = rows.readline().rstrip('\n').split(',')
        column = header.index('engine')
        counts = {}
        for line in rows:
            engine = line.rstrip('\n').split(',')[column]
            counts[engine] = counts.get(engine, 0) + 1
    return counts


def sweep_rate(path, runs, workers, out):
    """(runs, wall s, workers' CPU s, this process's CPU s, PeakRSS, engines) of the sweep
    at `path` with `runs` runs per method on `workers` processes."""
    sweep = load_sweep(path)
    sweep.runs = runs
    before, own = resource.getrusage(resource.RUSAGE_CHILDREN), time.process_time()
    with PeakRSS() as peak:
        start = time.perf_counter()
        csv_path = run_sweep(sweep, out, workers=workers, progress=False)
        wall = time.perf_counter() - start
    cpu = _cpu(resource.getrusage(resource.RUSAGE_CHILDREN)) - _cpu(before)
    return (runs * len(sweep.methods), wall, cpu, time.process_time() - own, peak,
            engines(csv_path))


def sweep_lines(measured, workers, plain):
    """The markdown of part 2 (`plain`: part 1's plain-Python CPU s per run)."""
    n, wall, cpu, own, peak, counts = measured
    ran = ', '.join(f'{k}: {v}' for k, v in sorted(counts.items()))
    kids = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    rate = 60.0 * n / wall
    return [f'`python -m auv_batch.montecarlo config/sweeps/robustness.yaml` as run_sweep '
            f'makes it (runs.csv, report.md and its figures included), {n} runs on '
            f'{workers} worker processes:', '',
            '| what | figure |', '|---|---|',
            f'| runs a minute (wall) | **{rate:.0f}** ({n} runs in {wall:.1f} s; the target '
            f'1000) |',
            f'| the workers\' CPU per run | {1e3 * cpu / n:.0f} ms, against '
            f'{1e3 * plain:.0f} ms for one plain-Python run in this invocation '
            f'(**{plain / (cpu / n):.1f}x**; the target 120 ms) |',
            f'| the parent\'s CPU (tasks, CSV, report) | {own:.1f} s |',
            f'| runs a minute that CPU allows on {workers} free cores | '
            f'{60.0 * workers * n / (cpu + own):.0f} (the machine is shared: wall time '
            'moves with the load, CPU much less) |',
            f'| engine of the runs | {ran} |',
            f'| peak RSS (sampled) | parent {peak.parent / 2**20:.0f} MiB, largest worker '
            f'{peak.child / 2**20:.0f} MiB, all together {peak.total / 2**20:.0f} MiB '
            f'(getrusage\'s largest child: {kids:.0f} MiB, which counts the pages a forked '
            'worker shares with the parent) |']


# --- 3. The scalar limit ---------------------------------------------------------------
def _rhs_loop(x, c, s, n):
    """n evaluations of the plant's rhs as the RK4 makes them, the state nudged each time
    (the compiler cannot hoist them); the sum of the surge accelerations."""
    total = 0.0
    for _ in range(n):
        x[6] += 1e-12
        total += coupled_rhs(x, c, s[0], s[1], s[2], s[3], s[4], s[5], s[6], s[7], s[8],
                             s[9], s[10], s[11])[6]
    return total


def rhs_cost(simulated, evaluations=100_000, repeats=5):
    """(CPU s per evaluation of the compiled rhs, the best of `repeats` loops, and the RK4
    evaluations of a paper run of `simulated` s)."""
    scenario = load_scenario(os.path.join(config_dir(), 'scenarios', 'paper_method1.yaml'))
    plant = BatchRun(scenario, fast=True).plant
    c = coupled_coefficients(vehicle_from_parameters(scenario.node('plant')))
    stage = np.array(actuator_stage_input(0.0, plant.act, plant.act, (1.0, 1.0, 1.0),
                                          propeller.gains_rad_s(plant.vehicle), plant.vc,
                                          (0.0, 0.0, 0.0)))
    x = np.array(plant.x, dtype=float)
    loop = compiled(_rhs_loop)
    loop(x.copy(), c, stage, 10)   # compile or load the cache
    best = math.inf
    for _ in range(repeats):
        start = time.process_time()
        loop(x.copy(), c, stage, evaluations)
        best = min(best, time.process_time() - start)
    per = best / evaluations
    instants = int(round(simulated / plant.config.control_period))
    return per, instants * plant.n_sub * 4


def limit_lines(per, evaluations, compiled_cpu, sweep, cores=2):
    """The markdown of part 3 (`sweep`: (runs a minute of wall time, runs a minute its
    CPU allows on `cores` free cores))."""
    model = per * evaluations
    limit = cores * 60.0 / model
    return [f'The plant\'s 6-DOF right-hand side alone, compiled and timed in a loop here '
            f'(the best of 5): {1e9 * per:.0f} ns an evaluation; a paper run makes '
            f'{evaluations:,} of them (control instants x RK4 substeps x 4), '
            f'{1e3 * model:.1f} ms of CPU, so the model alone would allow '
            f'**{limit:,.0f} runs a minute** on {cores} cores. The compiled run above takes '
            f'{1e3 * compiled_cpu:.1f} ms, {compiled_cpu / model:.1f}x the model\'s own '
            'evaluations (the rest: the laws, the target, the round trips, the rows). The '
            f'sweep\'s CPU (workers and parent) allows {sweep[1]:.0f} runs a minute on '
            f'{cores} free cores, **{limit / sweep[1]:.1f}x** below that limit (its setup, '
            'metrics and report per run come on top of the loop); its wall rate today, '
            f'{sweep[0]:.0f} a minute, is also the load\'s.']


def main(argv=None):
    parser = argparse.ArgumentParser(prog='python -m auv_batch.bench_batch',
                                     description=description(__doc__))
    parser.add_argument('--runs', type=int, default=150, help='sweep runs per method '
                        '(default 150: 300 runs, 10-20 s on 2 cores)')
    parser.add_argument('--repeats', type=int, default=3, help='runs of each way in part 1')
    parser.add_argument('--workers', type=int, default=2, help='sweep worker processes')
    parser.add_argument('--sweep', default=os.path.join(config_dir(), 'sweeps',
                                                        'robustness.yaml'))
    parser.add_argument('--write-docs', action='store_true', help='write the figures into '
                        'docs/speed.md\'s bench blocks')
    args = parser.parse_args(argv)
    load = os.getloadavg()
    try:
        times, first, simulated, notes = one_runs(args.repeats)
        with tempfile.TemporaryDirectory() as out:
            measured = sweep_rate(args.sweep, args.runs, args.workers, out)
        per, evaluations = rhs_cost(simulated)
    except ConfigError as error:
        print(f'error: {error}', file=sys.stderr)
        return 2
    median = {way: t[len(t) // 2] for way, t in times.items()}
    n, wall, cpu, own = measured[:4]
    rates = (60.0 * n / wall, 60.0 * args.workers * n / (cpu + own))
    head = [machine_line(load), '']
    blocks = {'batch': head + run_lines(times, first, simulated, import_cost())
              + [f'not compiled: {note}' for note in sorted(notes)],
              'sweep': head + sweep_lines(measured, args.workers, median[WAYS[2]]),
              'limit': head + limit_lines(per, evaluations, median[WAYS[0]], rates, args.workers)}
    for lines in blocks.values():
        print('\n'.join(lines[2:]) + '\n')
    print(head[0])
    if args.write_docs:
        try:
            write_docs(PAGE, blocks)
        except (OSError, ValueError) as error:
            print(f'error: {error}', file=sys.stderr)
            return 1
        print(f'written: {os.path.normpath(PAGE)}')
    return 0


if __name__ == '__main__':
    # as the imported module (the compiled functions' cache holds them by module)
    from auv_batch.bench_batch import main as module_main
    sys.exit(module_main())
