"""`make bench`: speed figures, printed (never asserted in tests).

- the DDS round-trip floor between two processes (ping/pong), measured in this run;
- the paper scenario (350 s) through the four-process graph at the default control
  rate, with recording and without, alternating, BENCH_REPEATS (3) times each: wall
  time, real-time factor, CPU per process, and the medians with the recording overhead.
"""

import os
import sys
import tempfile
import time

from auv_bringup.launcher import Launcher, ros_environment
from auv_bringup.run import run_scenario
from auv_bringup.scenario import load_scenario


def dds_round_trip(domain_id, count=2000, log_dir=None):
    """Median and mean round-trip time (s) of a std_msgs/Header to an echo process."""
    import rclpy
    from std_msgs.msg import Header
    from auv_common.ros_io import RELIABLE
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


REPEATS = int(os.environ.get('BENCH_REPEATS', '3'))   # graph runs of each kind


def main():
    domain = int(os.environ.get('BENCH_DOMAIN_ID', '77'))
    out = tempfile.mkdtemp(prefix='bench-runs-')
    median, mean = dds_round_trip(domain)
    print(f'DDS round trip (2 processes, reliable, SingleThreadedExecutor): '
          f'median {median * 1e3:.3f} ms, mean {mean * 1e3:.3f} ms '
          f'({1.0 / mean:.0f} round trips/s)')
    # The whole 350 s, not only until the target reaches the end of the path.
    scenario = load_scenario(None, overrides={'runner': {'stop_at_path_end': False}})
    period = scenario.node('plant')['control_period']
    steps = int(round(scenario.runner['duration'] / period))
    # Recorded and unrecorded runs alternate, so that both see the same machine (this one
    # is shared and its speed drifts); each is printed, then the median of each kind.
    runs = {True: [], False: []}
    for i in range(REPEATS):
        for record in (True, False):
            label = 'with recording' if record else 'without recording'
            r = run_scenario(scenario, os.path.join(out, f'{"rec" if record else "norec"}{i}'),
                             domain, record=record, progress=False)
            runs[record].append(r)
            cpu = ', '.join(f'{n} {c:.1f} s' for n, c in sorted(r.cpu_seconds.items()))
            print(f'paper scenario {label}: {r.status}, {r.sim_time:.1f} s simulated in '
                  f'{r.wall_time:.2f} s wall (x{r.real_time_factor:.1f} real time), '
                  f'{r.steps} steps at {1.0 / period:.0f} Hz, {r.missed_deadlines} missed '
                  f'deadlines, {1e3 * r.wall_time / max(r.steps, 1):.2f} ms/step '
                  f'(floor: 4 hops x half a round trip = {2e3 * median:.2f} ms)')
            print(f'  CPU per process: {cpu}')
    per_step = {k: sorted(r.wall_time / max(r.steps, 1) for r in v) for k, v in runs.items()}
    med = {k: v[len(v) // 2] for k, v in per_step.items()}
    print(f'median of {REPEATS}: recorded {med[True] * steps:.2f} s for the {steps} steps '
          f'(x{period / med[True]:.1f} real time), unrecorded {med[False] * steps:.2f} s '
          f'(x{period / med[False]:.1f}); recording slows the lockstep by '
          f'{100.0 * (med[True] / med[False] - 1.0):+.1f} % (per step)')
    print(f'(full-scenario steps: {steps}; runs under {out})')


if __name__ == '__main__':
    main()
