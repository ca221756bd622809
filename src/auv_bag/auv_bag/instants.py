"""Sets of a run's instants t_k = k control_period of bounded size, for a check that
streams a bag (pure Python, no ROS).

- `InstantGrid`: the instants a run should have, k = 0 .. steps (a Set computed, never
  stored: a 24-hour run at 10 Hz is 864,001 instants).
- `InstantBitmap`: the instants a bag holds on one topic, one bit per instant, in pages
  of PAGE_INSTANTS bits allocated as stamps come (a 24-hour run at 10 Hz: 108 kB per
  topic). A stamp off the grid (not a multiple of the period, negative) is counted, not
  kept; so is one that would need a page beyond `max_pages` (a stamp spoofed far ahead
  takes one page; MAX_PAGES pages are 31 days at 10 Hz). Until the period is known
  (the scenario may come after the first instants) the stamps wait in a bounded array.
"""

from array import array
from collections.abc import Set

PAGE_BITS = 16
PAGE_INSTANTS = 1 << PAGE_BITS          # instants per page (8 kB of bits)
MAX_PAGES = 4096                        # 268 million instants, 32 MB of bits at most
PENDING_MAX = 200_000                   # stamps kept before the period is known (1.6 MB)


class InstantGrid(Set):
    """The stamps (ns) k period_ns, k = 0 .. steps, as a Set (compares equal to the
    set of the same stamps) that holds only its two numbers."""

    def __init__(self, period_ns, steps):
        self.period_ns, self.steps = int(period_ns), int(steps)

    def __len__(self):
        return self.steps + 1 if self.steps >= 0 else 0

    def __iter__(self):
        return iter(range(0, len(self) * self.period_ns, self.period_ns))

    def __contains__(self, stamp):
        try:
            k, rest = divmod(int(stamp), self.period_ns)
        except (TypeError, ValueError):
            return False
        return rest == 0 and 0 <= k <= self.steps

    def __repr__(self):
        return f'InstantGrid(period_ns={self.period_ns}, steps={self.steps})'


class InstantBitmap:
    """The instants recorded on one topic: `add` each message's stamp (ns), in any
    order; `missing(grid)` counts the instants of an InstantGrid it lacks."""

    def __init__(self, period_ns=None, max_pages=MAX_PAGES, pending_max=PENDING_MAX):
        self.period_ns = None
        self.max_pages = int(max_pages)
        self.pending_max = int(pending_max)
        self.pages = {}             # page number -> bytearray of PAGE_INSTANTS bits
        self.pending = array('q')   # stamps before the period is known
        self.off_grid = 0           # stamps that are no instant (off the grid, negative)
        self.dropped = 0            # stamps not kept (pages or pending array full)
        self.last_k = None          # the largest instant kept
        if period_ns:
            self.set_period(period_ns)

    def set_period(self, period_ns):
        """The control period (ns); the stamps that waited for it are placed."""
        if self.period_ns is not None:
            return
        self.period_ns = int(period_ns)
        pending, self.pending = self.pending, array('q')
        for stamp in pending:
            self.add(stamp)

    def add(self, stamp_ns):
        if self.period_ns is None:
            if len(self.pending) < self.pending_max:
                self.pending.append(stamp_ns)
            else:
                self.dropped += 1
            return
        k, rest = divmod(stamp_ns, self.period_ns)
        if rest or k < 0:
            self.off_grid += 1
            return
        page = self.pages.get(k >> PAGE_BITS)
        if page is None:
            if len(self.pages) >= self.max_pages:
                self.dropped += 1
                return
            page = self.pages[k >> PAGE_BITS] = bytearray(PAGE_INSTANTS // 8)
        bit = k & (PAGE_INSTANTS - 1)
        page[bit >> 3] |= 1 << (bit & 7)
        if self.last_k is None or k > self.last_k:
            self.last_k = k

    def __contains__(self, k):
        page = self.pages.get(k >> PAGE_BITS)
        bit = k & (PAGE_INSTANTS - 1)
        return page is not None and bool(page[bit >> 3] & (1 << (bit & 7)))

    def present(self, first_k, last_k):
        """How many instants k, first_k <= k <= last_k, were recorded."""
        if last_k < first_k:
            return 0
        found = 0
        for number in range(first_k >> PAGE_BITS, (last_k >> PAGE_BITS) + 1):
            page = self.pages.get(number)
            if page is None:
                continue
            bits = int.from_bytes(page, 'little')
            low = max(first_k - (number << PAGE_BITS), 0)
            high = min(last_k - (number << PAGE_BITS), PAGE_INSTANTS - 1)
            mask = ((1 << (high - low + 1)) - 1) << low
            found += (bits & mask).bit_count()
        return found

    def missing(self, grid):
        """How many of the instants of `grid` (an InstantGrid of this period) were not
        recorded."""
        if len(grid) == 0:
            return 0
        if self.period_ns is None or grid.period_ns != self.period_ns:
            return len(grid)
        return len(grid) - self.present(0, grid.steps)
