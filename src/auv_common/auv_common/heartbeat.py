"""A progress line for a long command: what it is doing, n of N, every `period` s.

``with Heartbeat('compare', status) as beat:`` writes ``compare: <status()> (<elapsed> s)``
on the stream (stderr by default) when it starts, then from a background thread every
`period` s of the clock; `beat.say()` writes it at once, `beat.tick()` when `period` s
have passed since the last line. With `announce=False` the first line comes after
`period` s: a command that ends sooner (or fails at once with its one error line) prints
none. A command whose one step runs longer than `period` still says it is alive. The line is a
whole line (no carriage return), so a log or a pipe keeps every one. No ROS, no
dependency; the clock and the stream are arguments so a test can drive `tick` by hand.
"""

import sys
import threading
import time

PERIOD = 10.0  # s between progress lines while nothing else is said


class Heartbeat:
    """Progress lines of one command; `status` is a callable giving the current text."""

    def __init__(self, prog, status, period=PERIOD, stream=None, clock=time.monotonic,
                 announce=True):
        self.prog, self.status, self.period = prog, status, float(period)
        self.announce = announce  # a line when the with-block starts
        self.stream = stream if stream is not None else sys.stderr
        self.clock = clock
        self.start = clock()
        self.last = None if announce else self.start  # no line before `period` s
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread = None

    def line(self):
        """The progress line as written now."""
        return f'{self.prog}: {self.status()} ({self.clock() - self.start:.0f} s)'

    def say(self):
        """Write the line now."""
        with self._lock:
            self.last = self.clock()
            self.stream.write(self.line() + '\n')
            self.stream.flush()

    def tick(self):
        """Write the line if `period` s have passed since the last one; whether it did."""
        if self.last is not None and self.clock() - self.last < self.period:
            return False
        self.say()
        return True

    def _beat(self):
        while not self._stop.wait(min(1.0, self.period / 4.0)):
            self.tick()

    def __enter__(self):
        if self.announce:
            self.say()
        self._thread = threading.Thread(target=self._beat, name=f'{self.prog} progress',
                                        daemon=True)
        self._thread.start()
        return self

    def __exit__(self, *_exc):
        self._stop.set()
        self._thread.join()
        return False
