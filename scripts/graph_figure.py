"""Draw the node graph and its data flow for the README: docs/images/graph.png.

    python scripts/graph_figure.py [--out OUT.png]

The picture is made here (matplotlib, no graphviz) and committed; run this again when the
graph changes. The topics are those of auv_common.interfaces (namespace /auv): each node
computes on the message of the previous one with the stamp of the plant's instant t_k.
"""

import argparse
import os
import sys

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.patches import FancyArrowPatch, FancyBboxPatch  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, '..', 'docs', 'images', 'graph.png')

# name: (x, y, width, height, title, subtitle, colour)
BOXES = {
    'plant': (0.4, 3.2, 2.6, 1.3, 'plant', 'auv_dynamics\nREMUS-100 6-DOF, current,\n'
              'uncertainty; owns /clock', '#dbe9f6'),
    'path': (4.4, 3.2, 2.6, 1.3, 'path', 'auv_path\nthe path, the virtual\ntarget (7)',
             '#e3f1dd'),
    'guidance': (8.4, 3.2, 2.6, 1.3, 'guidance', 'auv_guidance\nimproved ILOS (8)\n'
                 '(or classic ILOS)', '#e3f1dd'),
    'autopilot': (8.4, 0.4, 2.6, 1.3, 'autopilot', 'auv_controller\nBASMC (10)-(12)\n'
                  '(or PID); actuators', '#e3f1dd'),
    'recorder': (0.4, 0.4, 2.6, 1.3, 'recorder', 'auv_bag\nevery topic to a\nrosbag2 (MCAP) bag',
                 '#f4e6d2'),
    'eval': (4.4, 0.4, 2.6, 1.3, 'compare', 'auv_eval (offline)\nbags to report.md,\n'
             'metrics, figures', '#eeeeee'),
}


def box(ax, name):
    x, y, w, h, title, sub, colour = BOXES[name]
    ax.add_patch(FancyBboxPatch((x, y), w, h, boxstyle='round,pad=0.05,rounding_size=0.15',
                                fc=colour, ec='#555555', lw=1.2))
    ax.text(x + w / 2, y + h - 0.22, title, ha='center', va='center', fontsize=11,
            weight='bold')
    ax.text(x + w / 2, y + h / 2 - 0.17, sub, ha='center', va='center', fontsize=7.5,
            linespacing=1.25)


def arrow(ax, start, end, label, offset=(0.0, 0.12), style='-|>', colour='#333333',
          rad=0.0, ls='-'):
    ax.add_patch(FancyArrowPatch(start, end, arrowstyle=style, mutation_scale=14, lw=1.3,
                                 color=colour, connectionstyle=f'arc3,rad={rad}', ls=ls))
    mx, my = (start[0] + end[0]) / 2 + offset[0], (start[1] + end[1]) / 2 + offset[1]
    ax.text(mx, my, label, ha='center', va='bottom', fontsize=7.5, color=colour,
            family='monospace')


def draw(out=OUT):
    fig, ax = plt.subplots(figsize=(11, 5.6))
    ax.set_xlim(0, 11.4)
    ax.set_ylim(-0.55, 5.2)
    ax.axis('off')
    for name in BOXES:
        box(ax, name)
    arrow(ax, (3.05, 4.05), (4.35, 4.05), 'odometry\nwater_velocity')
    arrow(ax, (7.05, 4.05), (8.35, 4.05), 'target\npath/errors')
    arrow(ax, (9.7, 3.15), (9.7, 1.75), 'guidance/\nreference', offset=(-0.75, -0.2))
    arrow(ax, (8.35, 1.05), (3.05, 3.35), 'actuator_cmd (rpm, fin angles)\n'
          'or wrench_cmd', offset=(0.9, 0.15), colour='#1f5fa8')
    arrow(ax, (1.7, 3.15), (1.7, 1.75), 'every topic\n(lockstep: all\nanswers of t_k)',
          offset=(-0.85, -0.35), colour='#8a5a1f')
    arrow(ax, (3.05, 1.05), (4.35, 1.05), 'bag/', colour='#8a5a1f', ls='--')
    ax.text(5.7, 5.0, 'one process per node, namespace /auv; the plant publishes /clock and '
            'the state at t_k, the others answer stamped t_k, then the plant steps',
            ha='center', fontsize=8, style='italic')
    ax.text(5.7, -0.4, 'also: odometry and water_velocity reach guidance and autopilot; '
            'enu_view (optional) republishes in ENU for RViz / Foxglove',
            ha='center', fontsize=7.5, color='#555555')
    os.makedirs(os.path.dirname(os.path.abspath(out)), exist_ok=True)
    fig.savefig(out, dpi=110, bbox_inches='tight')
    plt.close(fig)
    return out


def main(argv=None):
    parser = argparse.ArgumentParser(prog='python scripts/graph_figure.py',
                                     description=' '.join(__doc__.split('\n\n')[0].split()))
    parser.add_argument('--out', default=OUT, help='the PNG to write (default '
                        'docs/images/graph.png)')
    args = parser.parse_args(argv)
    print(draw(args.out))
    return 0


if __name__ == '__main__':
    sys.exit(main())
