"""Play a recorded bag back onto the graph: ``python -m auv_bag.replay BAG [--rate R]
[--topics T ...] [--remap FROM:=TO ...] [--clock]`` (what ``ros2 bag play`` does).

The command line only: it checks the options and the bag (auv_bag.playback) before any
ROS, then runs the replay node (auv_bag.replay_node) in this process. See
docs/recording.md.
"""

import argparse
import os
import sys

from auv_bag.playback import BagReader, parse_rate, parse_remaps, parse_wait_for


def ros_arguments(args):
    """The --ros-args of the replay node for parsed command-line options."""
    ros = ['--ros-args', '-p', f'bag:={os.path.abspath(args.bag)}',
           '-p', f'rate:={parse_rate(args.rate)}',
           '-p', f'clock:={"true" if args.clock else "false"}']
    if args.topics:
        ros += ['-p', 'topics:=[' + ','.join(args.topics) + ']']
    if args.remap:
        parse_remaps(args.remap)
        ros += ['-p', 'remap:=[' + ','.join(f'"{r}"' for r in args.remap) + ']']
    if args.start_delay is not None:
        ros += ['-p', f'start_delay:={float(args.start_delay)}']
    if args.wait_for:
        parse_wait_for(args.wait_for)
        ros += ['-p', 'wait_for:=[' + ','.join(f'"{w}"' for w in args.wait_for) + ']']
    return ros


def main(argv=None):
    parser = argparse.ArgumentParser(
        prog='python -m auv_bag.replay',
        description='Play a rosbag2 bag (MCAP, split MCAP or SQLite3) onto the graph '
                    'with its original timing.')
    parser.add_argument('bag', help='bag folder (or its .mcap file); a damaged MCAP file is '
                        'refused (exit 2)')
    parser.add_argument('--rate', default='1.0',
                        help="speed factor; 0 or 'max': as fast as possible (default 1)")
    parser.add_argument('--topics', nargs='+', default=[], help='recorded topics to play')
    parser.add_argument('--remap', nargs='+', default=[], metavar='FROM:=TO',
                        help='publish recorded topic FROM as TO')
    parser.add_argument('--clock', action='store_true',
                        help='publish /clock from the log times (drops the recorded /clock)')
    parser.add_argument('--start-delay', type=float, default=None,
                        help='wall s to wait at most for subscribers before playing')
    parser.add_argument('--wait-for', nargs='+', default=[], metavar='TOPIC:=N',
                        help='play only once TOPIC has N matched subscribers (fails when '
                             'they do not match within the start delay)')
    args = parser.parse_args(argv)
    try:
        ros = ros_arguments(args)
    except ValueError as error:
        parser.error(str(error))
    try:
        reader = BagReader(args.bag)   # fails here, before any ROS, on a bad bag
    except ValueError as error:
        print(f'replay: error: {error}', file=sys.stderr)
        return 2
    for warning in (reader.lost, reader.unchecked):
        if warning:
            print(f'replay: warning: {warning}', file=sys.stderr)
    from auv_bag import replay_node  # noqa: PLC0415 (ROS imported only for a good bag)
    return replay_node.main(args=[sys.argv[0], *ros])


if __name__ == '__main__':
    sys.exit(main())
