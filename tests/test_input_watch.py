"""The life of a node's inputs (auv_common.input_watch) and the stamp bound behind the
clock (auv_common.stamps): pure functions, no ROS."""

import numpy as np

from auv_common.input_watch import (ALIVE, FROZEN, MISSING, STALE, InputWatch,
                                    fingerprint)
from auv_common.lockstep import Episodes, input_bounds
from auv_common.stamps import AHEAD, BEHIND, NEW, classify_stamp, refusal_text

S = 1_000_000_000


def watch():
    return InputWatch({'odometry': 1.0, 'water_velocity': 2.0}, 3.0,
                      {'odometry': '/auv/odometry', 'water_velocity': '/auv/water_velocity'})


def test_nothing_is_missing_before_the_driver_speaks():
    w = watch()
    assert w.poll(100.0) == []                       # nodes up, no driver: waiting
    assert w.state('odometry', 100.0) == ALIVE


def test_an_input_that_never_comes_is_named_missing_after_its_own_bound():
    w = watch()
    w.fresh('odometry', 10.0, fingerprint(np.array([1.0])))
    w.fresh('odometry', 10.9, fingerprint(np.array([2.0])))
    assert w.poll(11.5) == []                        # water's bound is 2 s
    w.fresh('odometry', 11.9, fingerprint(np.array([3.0])))
    changes = w.poll(12.1)
    assert [(c.name, c.state) for c in changes] == [('water_velocity', MISSING)]
    assert changes[0].text == '/auv/water_velocity: none received in 2 s'
    assert w.poll(12.2) == []                        # once per episode
    assert w.dead() == ['water_velocity']


def test_stale_then_back_is_two_changes():
    w = watch()
    w.fresh('odometry', 0.0, b'a')
    w.fresh('water_velocity', 0.0, b'w')
    w.fresh('water_velocity', 1.5, b'w2')
    changes = w.poll(1.6)
    assert [(c.name, c.state) for c in changes] == [('odometry', STALE)]
    assert changes[0].text == '/auv/odometry: none received for 1.6 s (bound 1 s)'
    w.fresh('odometry', 1.7, b'b')
    changes = w.poll(1.8)
    assert [(c.name, c.state, c.text) for c in changes] == [
        ('odometry', ALIVE, '/auv/odometry: receiving again')]


def test_the_same_value_with_fresh_stamps_is_frozen_after_frozen_time():
    w = watch()
    held = fingerprint((np.array([1.0, 2.0]), np.array([0.5])))
    for k in range(40):                              # 10 Hz, the same value, 3.9 s
        t = 0.1 * k
        w.fresh('odometry', t, held)
        w.fresh('water_velocity', t, fingerprint(np.array([t])))
        if t <= 3.0:
            assert w.state('odometry', t) == ALIVE, t
    assert w.state('odometry', 3.9) == FROZEN
    assert w.state('water_velocity', 3.9) == ALIVE
    text = w.poll(3.9)[0].text
    assert text.startswith('/auv/odometry: frozen, the same value for 3.9 s (bound 3 s)')
    w.fresh('odometry', 4.0, fingerprint((np.array([1.0, 2.0 + 1e-12]), np.array([0.5]))))
    assert w.state('odometry', 4.0) == ALIVE         # one bit moved: alive again


def test_fresh_since_says_whether_data_came_after_a_time():
    w = watch()
    w.fresh('odometry', 5.0, b'x')
    assert w.fresh_since('odometry', 4.9) and not w.fresh_since('odometry', 5.0)
    assert not w.fresh_since('water_velocity', 0.0)


def test_stamps_far_behind_the_clock_are_refused_like_stamps_ahead():
    clock = 1000 * S
    assert classify_stamp(clock - 30 * S, None, clock, S, S) == BEHIND
    assert classify_stamp(clock - S // 2, None, clock, S, S) == NEW
    assert classify_stamp(clock + 2 * S, None, clock, S, S) == AHEAD
    assert classify_stamp(clock - 30 * S, None, clock, S) == NEW   # no bound: lockstep
    text = refusal_text(BEHIND, clock - 30 * S, None, clock, S)
    assert text.startswith('refused: stamp behind, 30.000 s before the node\'s clock 1000.000 s')


def test_episodes_tell_the_first_and_summarise_the_run():
    runs = Episodes()
    assert runs.note(('odometry', 'rejected'), 1 * S, 'rejected: NaN')
    assert not any(runs.note(('odometry', 'rejected'), k * S, 'rejected: NaN')
                   for k in range(2, 153))
    assert runs.end(('odometry', 'rejected')) == (152, S, 152 * S, 0.0, 'rejected: NaN')
    assert runs.end(('odometry', 'rejected')) is None


def test_input_bounds_read_every_timeout_of_a_node():
    timeouts, frozen = input_bounds({'inputs.timeout.odometry': 2, 'inputs.frozen_time': 0.0,
                                     'inputs.timeout.reference': 1.5, 'health_period': 1.0})
    assert timeouts == {'odometry': 2.0, 'reference': 1.5} and frozen == 0.0
