"""The one check of an input's stamp (pure Python, no ROS): is a message stamped
`stamp_ns` new, a repeat, going backwards, or ahead of the time the node knows by more
than the stated bound? Used by every node's input handling (auv_common.lockstep for
path, guidance and autopilot; the plant's commands) so that a spoofed or broken stamp is
refused, never used (docs/faults.md, "Stamps").

- `last_ns`: the stamp a new message must be after (the last instant computed; for a
  non-trigger input in ``latest`` mode the newest message of that input), None before
  the first.
- `reference_ns`: the newest time the node knows (its last instant, its clock), None
  when it knows none; a stamp more than `max_jump_ns` after it is AHEAD.
- `max_behind_ns`: where the reference is a clock (``latest`` mode: a vehicle's driver), a
  stamp more than this before it is BEHIND (a driver clock far behind the node's, or data
  that waited seconds in a queue); None: no such bound (lockstep, whose reference is the
  last instant).
"""

NEW = 'new'              # to be used
REPEAT = 'repeat'        # the stamp of the last one again (a re-send): not used, no fault
BACKWARDS = 'backwards'  # older than the last one: refused
AHEAD = 'ahead'          # further ahead of the node's time than the bound: refused
BEHIND = 'behind'        # further behind the node's clock than the bound: refused

REFUSED = (BACKWARDS, AHEAD, BEHIND)


def classify_stamp(stamp_ns, last_ns, reference_ns, max_jump_ns, max_behind_ns=None):
    """NEW, REPEAT, BACKWARDS, AHEAD or BEHIND for a message stamped `stamp_ns` (int ns)."""
    if last_ns is not None and stamp_ns == last_ns:
        return REPEAT
    # The clock's bounds first: a driver clock that jumped 30 s back is named as such,
    # not only as older than the last message.
    if reference_ns is not None:
        if stamp_ns - reference_ns > max_jump_ns:
            return AHEAD
        if max_behind_ns is not None and reference_ns - stamp_ns > max_behind_ns:
            return BEHIND
    if last_ns is not None and stamp_ns < last_ns:
        return BACKWARDS
    return NEW


def refusal_text(kind, stamp_ns, last_ns, reference_ns, max_jump_ns):
    """The reason of a refusal (kind BACKWARDS, AHEAD or BEHIND), with the stamps in s."""
    if kind == BACKWARDS:
        return (f'stale: stamped {stamp_ns * 1e-9:.3f} s, older than {last_ns * 1e-9:.3f} s '
                f'already processed')
    if kind == BEHIND:
        return (f'refused: stamp behind, {(reference_ns - stamp_ns) * 1e-9:.3f} s before the '
                f'node\'s clock {reference_ns * 1e-9:.3f} s (bound max_stamp_jump '
                f'{max_jump_ns * 1e-9:g} s: the driver\'s clock or a queue)')
    return (f'refused: stamp ahead, {(stamp_ns - reference_ns) * 1e-9:.3f} s after the '
            f'node\'s time {reference_ns * 1e-9:.3f} s (bound max_stamp_jump '
            f'{max_jump_ns * 1e-9:g} s)')
