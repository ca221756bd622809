"""`make bench`: speed figures, printed (never asserted in tests).

- the floor: the DDS round trip between two processes (ping/pong), measured before and
  after the graph runs of this invocation; a lockstep step is four hops (plant -> path ->
  guidance -> autopilot -> plant), so the four-hop floor is 4 x half a round trip;
- the recorded paper run (`python -m auv_bringup.run paper_method1.yaml`, what `make run`
  runs first: recorded, to the path's end), timed around the whole command as a user
  waits for it (interpreter start-up to exit), BENCH_REPEATS (3) times, alternating with
  the same run unrecorded (--no-record): per run the command's wall time per step and its
  ratio to the floor, the phases (start-up to the first instant, stepping, stop and bag
  finalization, as the runner prints them) and the CPU time of each node; then the
  medians;
- BENCH_BASELINE=<another checkout, built> (optional): that checkout's recorded run
  before each of ours, with its own environment (its scripts/env.sh), so that the two
  codes are compared on the same machine minutes apart (this one is shared and its
  speed moves by a factor of 3 from day to day).

The ratio is the number to compare across days; absolute times are printed beside it.
"""

import argparse
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time

import rclpy
import rclpy.executors
from std_msgs.msg import Header

from auv_bringup.launcher import Launcher, ros_environment
from auv_common.cli import description
from auv_common.params import config_dir
from auv_common.ros_io import RELIABLE, use_dds_profile


def dds_round_trip(domain_id, count=2000, log_dir=None):
    """Median and mean round-trip time (s) of a std_msgs/Header to an echo process."""
    use_dds_profile()   # the graph's profile, for the floor as for the runs
    log_dir = log_dir or tempfile.mkdtemp(prefix='bench-')
    env = ros_environment(domain_id, log_dir=os.path.join(log_dir, 'ros-log'))
    with Launcher(env, os.path.join(log_dir, 'logs')) as launcher:
        launcher.start_command('echo', [sys.executable, '-m', 'auv_bringup.echo_node'])
        context = rclpy.Context()
        rclpy.init(context=context, domain_id=domain_id)
        node = rclpy.create_node('bench_ping', context=context)
        executor = rclpy.executors.SingleThreadedExecutor(context=context)
        executor.add_node(node)
        got = []
        node.create_subscription(Header, 'pong', got.append, RELIABLE)
        pub = node.create_publisher(Header, 'ping', RELIABLE)
        deadline = time.monotonic() + 30.0
        while (pub.get_subscription_count() == 0 or node.count_publishers('pong') == 0) \
                and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        times = []
        for i in range(count + 100):
            msg = Header(frame_id=str(i))
            start = time.perf_counter()
            pub.publish(msg)
            while not got:
                executor.spin_once(timeout_sec=1.0)
            got.clear()
            if i >= 100:  # warm-up
                times.append(time.perf_counter() - start)
        executor.remove_node(node)
        node.destroy_node()
        rclpy.shutdown(context=context)
    times.sort()
    return times[len(times) // 2], sum(times) / len(times)


REPEATS = int(os.environ.get('BENCH_REPEATS', '3'))   # runs of each kind
TIMING = re.compile(r'timing: start-up (?P<startup>[\d.]+) s, stepping (?P<stepping>[\d.]+) s, '
                    r'stop and bag (?P<stop>[\d.]+) s \((?P<steps>\d+) steps.*?; '
                    r'CPU: (?P<cpu>.*)$', re.M)


def tree_environment(tree):
    """The environment of a shell that sourced <tree>/scripts/env.sh."""
    out = subprocess.run(['bash', '-c', f'source {tree}/scripts/env.sh >/dev/null && env -0'],
                         check=True, capture_output=True).stdout
    return dict(line.split('=', 1) for line in out.decode().split('\0') if '=' in line)


def timed_run(env, scenario, out_dir, domain, record=True):
    """Run `python -m auv_bringup.run scenario` in `env`, timed around the whole command.
    Returns {'wall': s, 'ok': bool, 'output': text} and, when the runner prints its
    timing line, 'startup', 'stepping', 'stop' (s), 'steps' and 'cpu' (text)."""
    cmd = [env.get('VIRTUAL_ENV', sys.prefix) + '/bin/python', '-m', 'auv_bringup.run',
           scenario, '--out', out_dir, '--domain-id', str(domain)]
    if not record:
        cmd.append('--no-record')
    start = time.perf_counter()
    proc = subprocess.run(cmd, env=env, capture_output=True, text=True)
    run = {'wall': time.perf_counter() - start, 'ok': proc.returncode == 0,
           'output': proc.stdout + proc.stderr}
    match = TIMING.search(proc.stdout)
    if match:
        run.update({k: float(match[k]) for k in ('startup', 'stepping', 'stop')},
                   steps=int(match['steps']), cpu=match['cpu'])
    return run


def print_run(kind, i, run):
    """One line (two with the CPU times) of a timed run."""
    if not run['ok']:
        print(f'{kind} run {i}: FAILED\n{run["output"][-2000:]}')
        return
    phases = (f'start-up {run["startup"]:.2f} s, stepping {run["stepping"]:.2f} s '
              f'({1e3 * run["stepping"] / run["steps"]:.2f} ms/step), stop and bag '
              f'{run["stop"]:.2f} s' if 'steps' in run else 'no phase timing printed')
    print(f'{kind} paper run {i}: {run["wall"]:.2f} s for the whole command; {phases}')
    if 'cpu' in run:
        print(f'  CPU per process: {run["cpu"]}')


def timed_runs(scenario, out, domain, baseline):
    """{'recorded', 'unrecorded', 'baseline': [run, ...]}: REPEATS of each kind,
    alternating, each printed as it ends (baseline only with BENCH_BASELINE)."""
    own_env = dict(os.environ)
    base_env = tree_environment(os.path.abspath(baseline)) if baseline else None
    runs = {'recorded': [], 'unrecorded': [], 'baseline': []}
    for i in range(REPEATS):
        kinds = ((['baseline'] if baseline else []) + ['recorded', 'unrecorded'])
        for kind in kinds:
            run = timed_run(base_env if kind == 'baseline' else own_env, scenario,
                            os.path.join(out, f'{kind}{i}'), domain, kind != 'unrecorded')
            runs[kind].append(run)
            print_run(kind, i, run)
    return runs


def summary_line(kind, good, steps, four_hops, baseline):
    """The summary of the good runs of one kind: medians per step and to the floor."""
    per_step = statistics.median(r['wall'] for r in good) / steps
    line = (f'  {kind + (" (" + baseline + ")" if kind == "baseline" else ""):>11}: '
            f'whole command {per_step * 1e3:.2f} ms/step = {per_step / four_hops:.2f}x '
            f'the floor')
    if all('steps' in r for r in good):
        med = {k: statistics.median(r[k] for r in good)
               for k in ('startup', 'stepping', 'stop')}
        line += (f'; start-up {med["startup"]:.2f} s, stepping {med["stepping"]:.2f} s '
                 f'({1e3 * med["stepping"] / steps:.2f} ms/step = '
                 f'{med["stepping"] / steps / four_hops:.2f}x), stop and bag '
                 f'{med["stop"]:.2f} s')
    return line


def main(argv=None):
    argparse.ArgumentParser(
        prog='python -m auv_bringup.bench', description=description(__doc__),
        epilog='No options; environment: BENCH_DOMAIN_ID (default 77), BENCH_BASELINE '
               '(another checkout to time beside this one). Takes a few minutes.'
    ).parse_args(argv)
    domain = int(os.environ.get('BENCH_DOMAIN_ID', '77'))
    baseline = os.environ.get('BENCH_BASELINE')
    out = tempfile.mkdtemp(prefix='bench-runs-')
    scenario = os.path.join(config_dir(), 'scenarios', 'paper_method1.yaml')
    floors = [dds_round_trip(domain)[0]]
    print(f'DDS round trip (2 processes, reliable, SingleThreadedExecutor), before the runs: '
          f'median {floors[0] * 1e3:.3f} ms')
    runs = timed_runs(scenario, out, domain, baseline)
    floors.append(dds_round_trip(domain)[0])
    floor_rtt = min(floors)
    four_hops = 2.0 * floor_rtt
    print(f'DDS round trip after the runs: median {floors[1] * 1e3:.3f} ms; the floor used: '
          f'the lower, {floor_rtt * 1e3:.3f} ms, four hops = {four_hops * 1e3:.3f} ms a step')
    # The runner's count is the last plant/status it saw: the largest of the runs.
    steps = max((r['steps'] for r in runs['recorded'] + runs['unrecorded'] if 'steps' in r),
                default=None)
    if steps is None:
        print('no run of ours printed its timing: no ratios')
        return 1
    print(f'summary (medians of {REPEATS}; {steps} steps a run; the four-hop floor of this '
          f'invocation {four_hops * 1e3:.3f} ms):')
    for kind in ('recorded', 'unrecorded', 'baseline'):
        good = [r for r in runs[kind] if r['ok']]
        if good:
            print(summary_line(kind, good, steps, four_hops, baseline))
    print(f'(runs under {out})')
    return 0


if __name__ == '__main__':
    sys.exit(main())
