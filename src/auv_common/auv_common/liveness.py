"""Who holds up a lockstep instant (docs/faults.md, "A node that hangs"). Pure: no ROS.

In lockstep the plant publishes t_k and waits for the command stamped t_k; simulated time
stands still meanwhile, so a slow node costs wall time and nothing else. Only a node that
died or hangs is a fault. When the plant has waited `step_timeout` wall seconds (or the
runner has seen no step for `runner.stall_timeout`), `who_holds` names the culprit from
what is known of each node of the chain (path, guidance, autopilot, in the order they
answer an instant):

- gone: the node's process ended, or the node is no longer in the ROS graph;
- its process state (the runner sees it): stopped (SIGSTOP, a debugger), a zombie;
- its last `/diagnostics` status: the instant it last computed (`last_instant_s`) and how
  long ago that status came (a live node sends one every `health_period` wall seconds,
  also while it waits for an input; one that hangs sends none).

The first node of the chain that has not computed t_k holds the instant up: the nodes
after it wait for its output.
"""

from dataclasses import dataclass

from auv_common.params import node_defaults

CHAIN = ('path', 'guidance', 'autopilot')
STATUS_NAMES = {'path': 'auv_path/path', 'guidance': 'auv_guidance/guidance',
                'autopilot': 'auv_controller/autopilot'}
SILENT_PERIODS = 3.0   # health periods without a status after which a node is silent


def silence_bound():
    """Wall s without a /diagnostics status after which a node counts as silent:
    SILENT_PERIODS of the default `health_period` (config/run.yaml)."""
    return SILENT_PERIODS * float(node_defaults('path')['health_period'])


@dataclass
class NodeView:
    """What is known of one node when an instant is held up (None: not known)."""

    last_instant_ns: int = None   # the last instant it computed (its last status)
    status_age_s: float = None    # wall s since its last /diagnostics status
    gone: str = ''                # why it is gone ('' : it is there)
    process: str = ''             # its process state when not running normally


def last_instant_ns(values):
    """The `last_instant_s` of a node's status values as ns (None: none or not a number)."""
    try:
        return int(round(float(values.get('last_instant_s', '')) * 1e9))
    except ValueError:
        return None


def describe_node(name, view, instant_ns, silence_s):
    """One clause on node `name` (a NodeView) at held-up instant `instant_ns`, or '' when
    it has computed that instant and is heard from."""
    if view.gone:
        return f'{name} {view.gone}'
    if view.process:
        return f'{name} is {view.process}'
    silent = view.status_age_s is None or view.status_age_s > silence_s
    behind = view.last_instant_ns is None or view.last_instant_ns < instant_ns
    if not (silent or behind):
        return ''
    last = ('no instant yet' if view.last_instant_ns is None
            else f'its last instant {view.last_instant_ns * 1e-9:.3f} s')
    heard = ('no status from it' if view.status_age_s is None
             else f'no status from it for {view.status_age_s:.1f} s' if silent
             else 'it reports, waiting for its inputs')
    return f'{name} has not answered t = {instant_ns * 1e-9:.3f} s ({last}; {heard})'


def who_holds(instant_ns, views, silence_s, others=None):
    """Why the instant `instant_ns` (ns) is held up: one line naming the node(s).

    `views`: {node of CHAIN: NodeView}; `silence_s`: wall s without a status after which a
    node counts as silent (SILENT_PERIODS health periods); `others`: {name: clause} of
    further processes known not to run (the plant, the recorder: the runner sees them).
    Stopped or gone nodes are named first, then the first node of the chain behind."""
    clauses = [f'{name} is {state}' for name, state in sorted((others or {}).items())]
    broken = [describe_node(n, views.get(n, NodeView()), instant_ns, silence_s)
              for n in CHAIN if views.get(n, NodeView()).gone or views.get(n, NodeView()).process]
    clauses += broken
    if not broken:
        for name in CHAIN:
            clause = describe_node(name, views.get(name, NodeView()), instant_ns, silence_s)
            if clause:
                clauses.append(clause)
                break
    return '; '.join(clauses) or (f'every node has answered t = {instant_ns * 1e-9:.3f} s: '
                                  'the command was lost or the plant is slow')
