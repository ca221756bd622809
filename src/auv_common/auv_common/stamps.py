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
"""

NEW = 'new'              # to be used
REPEAT = 'repeat'        # the stamp of the last one again (a re-send): not used, no fault
BACKWARDS = 'backwards'  # older than the last one: refused
AHEAD = 'ahead'          # further ahead of the node's time than the bound: refused

REFUSED = (BACKWARDS, AHEAD)


def classify_stamp(stamp_ns, last_ns, reference_ns, max_jump_ns):
    """NEW, REPEAT, BACKWARDS or AHEAD for a message stamped `stamp_ns` (int ns)."""
    if last_ns is not None:
        if stamp_ns == last_ns:
            return REPEAT
        if stamp_ns < last_ns:
            return BACKWARDS
    if reference_ns is not None and stamp_ns - reference_ns > max_jump_ns:
        return AHEAD
    return NEW


def refusal_text(kind, stamp_ns, last_ns, reference_ns, max_jump_ns):
    """The reason of a refusal (kind BACKWARDS or AHEAD), with the stamps in s."""
    if kind == BACKWARDS:
        return (f'stale: stamped {stamp_ns * 1e-9:.3f} s, older than {last_ns * 1e-9:.3f} s '
                f'already processed')
    return (f'refused: stamp ahead, {(stamp_ns - reference_ns) * 1e-9:.3f} s after the '
            f'node\'s time {reference_ns * 1e-9:.3f} s (bound max_stamp_jump '
            f'{max_jump_ns * 1e-9:g} s)')
