"""ROS_DOMAIN_IDs for the tests' private graphs: one per test (or per named graph),
deterministic, away from the default domain 0.

AUV_TEST_DOMAINS=BASE:SPAN moves the range to BASE .. BASE+SPAN-1 (default 1:100), so
that two checkouts running their tests on one machine at once stay apart (each its own
range; ids up to 232 are valid on Linux)."""

import os
import zlib


def domain_range():
    """(base, span) of the test domains, from AUV_TEST_DOMAINS (default 1:100)."""
    text = os.environ.get('AUV_TEST_DOMAINS', '1:100')
    try:
        base, span = (int(v) for v in text.split(':'))
    except ValueError:
        raise ValueError(f'AUV_TEST_DOMAINS must be BASE:SPAN, got {text!r}') from None
    if not (0 <= base and span >= 1 and base + span - 1 <= 232):
        raise ValueError(f'AUV_TEST_DOMAINS {text!r}: the domains must lie in 0..232')
    return base, span


def domain_for(name):
    """The domain of the graph called `name` (a test's node id, say)."""
    base, span = domain_range()
    return base + zlib.crc32(name.encode()) % span
