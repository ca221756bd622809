"""Is each input of a node alive? (pure Python, no ROS; docs/faults.md, "The driver's graph")

A node on a vehicle's driver (``sync_mode: latest``, the wall clock) must know, input by
input, whether its data still comes and still moves. `InputWatch` keeps, for each input,
when its last *fresh* message came (a newer stamp; repeats do not count) and when its
value last changed, and says of each input at a given time:

- MISSING: nothing received within its bound of the first message of any input (the
  driver's start: before it the graph waits, and nothing is missing but the driver);
- STALE: no fresh message within its bound (`inputs.timeout.<input>` s);
- FROZEN: fresh stamps, but the value (everything but the stamp) bitwise the same for
  more than `inputs.frozen_time` s: a driver re-stamping a held sample is treated as an
  input that has stopped;
- ALIVE otherwise.

`poll(now)` returns the changes since the last poll, so that a node names each episode
once (when it starts, and when it ends) instead of once per message. Times are seconds
of one clock (the node's steady clock); values are compared by `fingerprint`.
"""

from typing import NamedTuple

ALIVE = 'alive'
MISSING = 'missing'
STALE = 'stale'
FROZEN = 'frozen'


class InputChange(NamedTuple):
    """An input entering (`state` MISSING, STALE or FROZEN) or leaving (ALIVE) an
    episode, with the sentence that names it."""
    name: str
    state: str
    text: str


def fingerprint(value):
    """A hashable image of a reader's value (arrays, tuples of arrays, numbers): equal
    exactly when every number is bitwise equal."""
    if hasattr(value, 'tobytes'):
        return value.tobytes()
    if isinstance(value, (tuple, list)):
        return tuple(fingerprint(v) for v in value)
    return value


class InputWatch:
    """The liveness of named inputs, each with its own bound (s), and one frozen-value
    bound (s, 0: never frozen)."""

    def __init__(self, timeouts, frozen_time, labels=None):
        """`timeouts`: {input name: s}; `labels`: {name: what to call it in the
        sentences} (the topic, say; default the name)."""
        self.timeouts = dict(timeouts)
        self.frozen_time = float(frozen_time)
        self.start = None         # time of the first fresh message of any input
        self.labels = {name: (labels or {}).get(name, name) for name in self.timeouts}
        self.last_fresh = {}      # name -> time of the last fresh message
        self.changed_at = {}      # name -> time its value last changed
        self.value = {}           # name -> fingerprint of its last value
        self.states = {name: ALIVE for name in self.timeouts}

    def set_bounds(self, timeouts, frozen_time):
        """New bounds from the next poll on."""
        self.timeouts.update(timeouts)
        self.frozen_time = float(frozen_time)

    def fresh(self, name, now, value):
        """A message of input `name` with a newer stamp came at `now`, its value
        `value` (a fingerprint)."""
        if self.start is None:
            self.start = now
        self.last_fresh[name] = now
        if name not in self.value or self.value[name] != value:
            self.value[name] = value
            self.changed_at[name] = now

    def state(self, name, now):
        """MISSING, STALE, FROZEN or ALIVE for input `name` at `now`."""
        bound = self.timeouts[name]
        last = self.last_fresh.get(name)
        if last is None:
            return MISSING if self.start is not None and now - self.start > bound else ALIVE
        if now - last > bound:
            return STALE
        if self.frozen_time > 0.0 and now - self.changed_at[name] > self.frozen_time:
            return FROZEN
        return ALIVE

    def describe(self, name, state, now):
        """The sentence for input `name` in `state` at `now`."""
        label = self.labels[name]
        if state == MISSING:
            return f'{label}: none received in {self.timeouts[name]:g} s'
        if state == STALE:
            return (f'{label}: none received for {now - self.last_fresh[name]:.1f} s (bound '
                    f'{self.timeouts[name]:g} s)')
        if state == FROZEN:
            return (f'{label}: frozen, the same value for {now - self.changed_at[name]:.1f} '
                    f's (bound {self.frozen_time:g} s): treated as missing')
        return f'{label}: receiving again'

    def poll(self, now):
        """The InputChanges since the last poll, in the inputs' order."""
        changes = []
        for name in self.timeouts:
            state = self.state(name, now)
            if state != self.states[name]:
                self.states[name] = state
                changes.append(InputChange(name, state, self.describe(name, state, now)))
        return changes

    def dead(self):
        """The inputs not ALIVE at the last poll."""
        return [name for name, state in self.states.items() if state != ALIVE]

    def fresh_since(self, name, since):
        """Whether input `name` had a fresh message after time `since`."""
        last = self.last_fresh.get(name)
        return last is not None and last > since
