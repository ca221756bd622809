"""ROS_DOMAIN_IDs for the tests' private graphs: one per test (or per named graph),
deterministic, away from the default domain 0.

AUV_TEST_DOMAINS=BASE:SPAN moves the range to BASE .. BASE+SPAN-1 (default 1:100), so
that two checkouts running their tests on one machine at once stay apart (each its own
range; ids up to 232 are valid on Linux, auv_bringup.isolation.DOMAIN_MAX)."""

import os
import zlib

from auv_bringup.isolation import parse_domain_range


def domain_range():
    """(base, span) of the test domains, from AUV_TEST_DOMAINS (default 1:100)."""
    return parse_domain_range(os.environ.get('AUV_TEST_DOMAINS', '1:100'), 'AUV_TEST_DOMAINS')


def domain_for(name):
    """The domain of the graph called `name` (a test's node id, say)."""
    base, span = domain_range()
    return base + zlib.crc32(name.encode()) % span


def domain_block(name, count):
    """`count` consecutive domains of the range for the graphs called `name` (a test that
    needs a range of its own, for --domain-id auto)."""
    base, span = domain_range()
    if count > span:
        raise ValueError(f'AUV_TEST_DOMAINS: {count} consecutive domains wanted, the range '
                         f'has {span}')
    return base + zlib.crc32(name.encode()) % (span - count + 1)
