"""Match the inputs of a node by stamp (pure Python, no ROS).

A node that needs several inputs of one instant (odometry and water velocity, say)
keeps the latest of each and computes when they agree. In ``exact`` mode (simulation,
where every input of a step carries the plant's stamp) it waits until all inputs carry
the same stamp; in ``latest`` mode (a real vehicle whose sensors are not co-stamped) it
computes on the trigger input with the latest of the others.
"""

MODES = ('exact', 'latest')


class StampSync:
    """Collects the latest message of each named input; `ready()` says when to compute."""

    def __init__(self, inputs, trigger, mode='exact'):
        if mode not in MODES:
            raise ValueError(f'sync mode must be one of {MODES}, got {mode!r}')
        if trigger not in inputs:
            raise ValueError(f'trigger {trigger!r} is not one of the inputs {inputs}')
        self.inputs = tuple(inputs)
        self.trigger = trigger
        self.mode = mode
        self.latest = {}  # name -> (stamp_ns, value)
        self.last_done_ns = None

    def put(self, name, stamp_ns, value):
        """Store an input; returns the matched {name: value} and stamp if ready, else None."""
        self.latest[name] = (stamp_ns, value)
        return self.ready()

    def ready(self):
        """(stamp_ns, {name: value}) when a new instant is complete, else None."""
        if len(self.latest) < len(self.inputs):
            return None
        stamp = self.latest[self.trigger][0]
        if self.last_done_ns is not None and stamp <= self.last_done_ns:
            return None
        if self.mode == 'exact' and any(s != stamp for s, _ in self.latest.values()):
            return None
        self.last_done_ns = stamp
        return stamp, {name: value for name, (_, value) in self.latest.items()}
