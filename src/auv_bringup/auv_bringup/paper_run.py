"""`make run`: the paper's scenario, both methods, through the whole graph, then the
comparison. Leaves runs/latest/{method1,method2}/bag, runs/latest/report.md and
runs/latest/figures/, and prints where. Only runs that happened as configured are
compared; a failed run exits 1, a degraded one (auv_bringup.verdict) 3, an incomplete
one (its bag ends before the scenario's end) 4.

Each run takes the environment's ROS_DOMAIN_ID when it is set, else a free one
(--domain-id auto; `make run ROS_DOMAIN_ID=7` passes one), and the output folder
is held for the whole of `make run` (auv_bringup.isolation): a second `make run` into
the same folder is refused (exit code 2) and touches nothing of the first. What the
folder held before (the last `make run`) is moved to runs/previous, and the run says so. An
interrupted run (Ctrl-C, SIGTERM, a closed terminal) ends `make run` there."""

import argparse
import os
import sys

from auv_bringup import isolation
from auv_bringup.run import add_domain_arguments, domain_arguments, run_scenario
from auv_bringup.scenario import load_scenario
from auv_common.cli import description
from auv_common.params import ConfigError, config_dir
from auv_eval.compare import compare

SCENARIOS = ('paper_method1.yaml', 'paper_method2.yaml')


def main(argv=None):
    parser = argparse.ArgumentParser(prog='python -m auv_bringup.paper_run',
                                     description=description(__doc__))
    parser.add_argument('--out', default=os.path.join('runs', 'latest'),
                        help='output folder (default runs/latest); what it held before '
                             'is moved to runs/previous (OUT.previous for another OUT)')
    add_domain_arguments(parser)
    args = parser.parse_args(argv)
    out = os.path.abspath(args.out)
    try:
        domain_id, domain_range, domain_source = domain_arguments(args)
        lock = isolation.claim_folder(out)  # held until this process ends
        lock, moved = isolation.keep_previous(lock, out)
    except isolation.Refused as error:
        print(f'error: {error}', file=sys.stderr)
        return 2
    if moved:
        print(moved)
    bags = []
    failed = []
    for name in SCENARIOS:
        path = os.path.join(config_dir(), 'scenarios', name)
        try:
            scenario = load_scenario(path)
        except ConfigError as error:
            print(f'error: {error}', file=sys.stderr)
            return 2
        result = run_scenario(scenario, out, domain_id, domain_range=domain_range,
                              domain_source=domain_source)
        print(f'  {result.name}: {result.sim_time:.1f} s simulated in {result.wall_time:.1f} s '
              f'(x{result.real_time_factor:.1f}), {result.steps} steps, '
              f'{result.missed_deadlines} missed deadlines; bag {result.bag_dir}')
        if result.ok:
            bags.append(result.bag_dir)
        else:
            failed.append(result)
            if result.status in ('interrupted', 'refused'):
                break
    if bags:
        report, _ = compare(bags, out, progress=True)
        print(f'report:  {report}')
        print(f'figures: {os.path.join(out, "figures")}')
    for result in failed:
        label = {'degraded': 'DEGRADED', 'incomplete': 'INCOMPLETE'}.get(result.status,
                                                                         'FAILED')
        print(f'{label}: {result.name}: '
              f'{result.status}: {result.message}', file=sys.stderr)
    lock.release()
    # A degraded or incomplete run (docs/faults.md) is not the paper's: `make run`
    # fails, with the verdict's code (the worst) when every failure is one of those.
    codes = {result.exit_code for result in failed}
    return 0 if not codes else 1 if 1 in codes else max(codes)


if __name__ == '__main__':
    sys.exit(main())
