"""What every command line of the workspace shares: its description taken whole from a
module docstring, and a node executable's `--help` (answered before ROS starts).

A node executable (`plant`, `path`, ... or `python -m auv_path.path_node`) takes ROS 2's
arguments (`--ros-args --params-file FILE -p name:=value`). Without this, rclpy ignored
`--help` and the node started. `node_help` prints the usage, the node's first docstring
paragraph and its parameters with their defaults (config/), and the process exits 0.
"""

import difflib
import os
import sys
import textwrap

# The docs page of each node executable.
NODE_DOCS = {'plant': 'docs/plant.md', 'path': 'docs/path.md', 'guidance': 'docs/guidance.md',
             'autopilot': 'docs/autopilot.md', 'recorder': 'docs/recording.md',
             'replay': 'docs/recording.md', 'enu_view': 'docs/graph.md',
             'live_view': 'docs/graph.md'}
HELP_FLAGS = ('-h', '--help')


def description(doc):
    """The first paragraph of a docstring as one line: a description argparse may
    reflow, whole (never cut at the docstring's first line break)."""
    return ' '.join((doc or '').strip().split('\n\n')[0].split())


def wants_help(args=None):
    """True when -h or --help comes before ROS 2's own arguments (`--ros-args`)."""
    args = sys.argv[1:] if args is None else list(args)[1:]
    if '--ros-args' in args:
        args = args[:args.index('--ros-args')]
    return any(a in HELP_FLAGS for a in args)


def node_help_text(name, doc, module, defaults=None):
    """The help of node executable `name` (docstring `doc`, Python module `module`);
    `defaults`: a function of the node name giving its defaults (params.node_defaults;
    passed in, so that this module imports none of ours)."""
    package = module.split('.')[0]
    lines = [f'usage: {name} [--ros-args [--params-file FILE] [-p NAME:=VALUE ...] '
             f'[-r __ns:=/auv]]',
             f'  also: python -m {module} ...; ros2 run {package} {name} ...', '',
             textwrap.fill(description(doc), 88), '',
             f'Docs: {NODE_DOCS.get(name, "docs/graph.md")}.']
    if name not in NODE_DOCS or defaults is None:  # a helper of the benchmark or tests
        return '\n'.join(lines)
    lines += ['A parameter file may be any shipped scenario, resolved first:',
              '  python -m auv_bringup.scenario --resolve FILE -o out.yaml', '',
              'parameters (defaults from config/):']
    values = defaults(name)
    vehicle = [k for k in values if k.startswith('vehicle.')]
    for key, value in values.items():
        if not key.startswith('vehicle.'):
            lines.append(f'  {key} = {value!r}')
    if vehicle:
        lines.append(f'  vehicle.* ({len(vehicle)} parameters: the vehicle, '
                     'config/remus100.yaml, docs/vehicle.md)')
    return '\n'.join(lines)


def node_help(name, doc, module, args=None, defaults=None):
    """Print the node's help and exit 0 when asked for (see `wants_help`); else return."""
    if wants_help(args):
        print(node_help_text(name, doc, module, defaults), flush=True)
        raise SystemExit(0)


def bag_hint(path):
    """' (did you mean PATH/bag? ...)' when `path` is a run folder (the runner's output:
    its bag is in bag/), else ''. For the errors of every command that wants a bag."""
    inner = os.path.join(str(path), 'bag')
    if os.path.isdir(inner):
        return f' (did you mean {inner}? {path} is a run folder; its bag is in bag/)'
    return ''


def did_you_mean(word, choices):
    """' (did you mean X?)' for the closest of `choices` to a mistyped `word`, else ''.
    Dotted names (parameters) are matched whole, else by their last part
    ('delta_psy' -> 'improved.delta_psi or projected.delta_psi')."""
    choices = sorted(str(c) for c in choices)
    close = difflib.get_close_matches(str(word), choices, n=1, cutoff=0.6)
    if close:
        return f' (did you mean {close[0]}?)'
    leaves = {}
    for choice in choices:
        leaves.setdefault(choice.rsplit('.', 1)[-1], []).append(choice)
    close = difflib.get_close_matches(str(word).rsplit('.', 1)[-1], list(leaves), n=1,
                                      cutoff=0.75)
    return f' (did you mean {" or ".join(leaves[close[0]][:3])}?)' if close else ''
