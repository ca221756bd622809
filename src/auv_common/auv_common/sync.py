"""Match the inputs of a node by stamp (pure Python, no ROS).

A node that needs several inputs of one instant (odometry and water velocity, say)
keeps the latest of each and computes when they agree. In ``exact`` mode (simulation,
where every input of a step carries the plant's stamp) it waits until all inputs carry
the same stamp; in ``latest`` mode (a real vehicle whose sensors are not co-stamped) it
computes on the trigger input with the latest of the others.

In ``exact`` mode the last `DEPTH` stamps of each input are kept, so that inputs of
consecutive instants that arrive interleaved (a replay played faster than a node keeps
up: odometry of t_{k+1} before the target of t_k) still meet; an instant older than the
last one computed is dropped.
"""

DEPTH = 32  # stamps kept per input in exact mode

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
        self.pending = {name: {} for name in self.inputs}  # exact mode: stamp -> value
        self.last_done_ns = None

    def put(self, name, stamp_ns, value):
        """Store an input; returns the matched {name: value} and stamp if ready, else None."""
        self.latest[name] = (stamp_ns, value)
        if self.mode == 'exact':
            return self._ready_exact(name, stamp_ns, value)
        return self.ready()

    def _ready_exact(self, name, stamp_ns, value):
        """The instant `stamp_ns` if this message completed it (only it can have)."""
        if self.last_done_ns is not None and stamp_ns <= self.last_done_ns:
            return None
        buffer = self.pending[name]
        buffer[stamp_ns] = value
        if len(buffer) > DEPTH:
            del buffer[min(buffer)]
        if not all(stamp_ns in self.pending[n] for n in self.inputs):
            return None
        values = {n: self.pending[n][stamp_ns] for n in self.inputs}
        self.last_done_ns = stamp_ns
        for n in self.inputs:
            self.pending[n] = {s: v for s, v in self.pending[n].items() if s > stamp_ns}
        return stamp_ns, values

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
