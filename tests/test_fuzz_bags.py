"""The bag reader fuzzed (hypothesis, bounded): arbitrary bytes, truncations and bit
flips of a real small bag's .mcap given to read_run either raise BagError or return
what could be read — never another exception."""

import shutil

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st
from geometry_msgs.msg import TwistStamped
from nav_msgs.msg import Odometry
from std_msgs.msg import String

from auv_bag.bag_reader import BagError, read_run
from auv_bag.bag_writer import BagWriter, serialize
from auv_bag.recorder_node import offered_profile
from auv_common import interfaces
from auv_common.ros_io import (fill_odometry, fill_twist, named_vector, ns_to_stamp,
                               qos_for, seconds_to_ns)

INSTANTS = 60
FUZZ = settings(max_examples=30, deadline=None, derandomize=True,
                suppress_health_check=[HealthCheck.function_scoped_fixture,
                                       HealthCheck.too_slow])


def small_bag(bag_dir):
    """A small bag written like the recorder writes one: several zstd chunks."""
    topics = (interfaces.SCENARIO, interfaces.ODOMETRY, interfaces.WATER_VELOCITY,
              interfaces.PATH_ERRORS)
    with BagWriter(bag_dir, chunk_size=2048, flush_period=None) as bag:
        for t in topics:
            bag.add_topic(f'/auv/{t.name}', t.type, [offered_profile(qos_for(t))])
        bag.write_topic('/auv/scenario', serialize(String(data='runner: {ros__parameters: '
                                                                '{name: fuzz}}\n')), 0)
        for k in range(INSTANTS):
            ns = seconds_to_ns(0.1 * k)
            stamp = ns_to_stamp(ns)
            eta = np.array([0.1 * k, -20.0, 5.0, 0.0, 0.01 * k, 0.02])
            nu = np.array([1.0, 0.0, 0.0, 0.0, 0.0, 0.01])
            bag.write_topic('/auv/odometry',
                            serialize(fill_odometry(Odometry(), stamp, eta, nu)), ns)
            bag.write_topic('/auv/water_velocity',
                            serialize(fill_twist(TwistStamped(), stamp, nu)), ns)
            values = [0.1, 0.2 * k, 0.3, 0.0, 0.0, 0.1 * k, 0.0, 1.0, 0.0, 100.0]
            bag.write_topic('/auv/path/errors', serialize(named_vector(
                stamp, interfaces.PATH_ERROR_FIELDS, values)), ns)
    return bag_dir


@pytest.fixture(scope='module')
def original(tmp_path_factory):
    bag = small_bag(tmp_path_factory.mktemp('fuzz') / 'bag')
    mcap = next(bag.glob('*.mcap'))
    return bag, mcap.name, mcap.read_bytes()


def read_with(tmp_path, original, data, name):
    bag, file_name, _ = original
    target = tmp_path / name
    if target.exists():
        shutil.rmtree(target)
    shutil.copytree(bag, target)
    (target / file_name).write_bytes(data)
    try:
        run = read_run(target)
    except BagError as error:
        assert str(target) in str(error)
        return None
    assert run.messages_read > 0
    for series in run.series.values():
        assert len(series.stamp_ns) == len(next(iter(series.values.values()), series.stamp_ns))
    return run


def test_the_original_reads_completely(original, tmp_path):
    run = read_with(tmp_path, original, original[2], 'intact')
    assert run.problems == [] and len(run.get('odometry')) == INSTANTS
    assert run.name == 'fuzz'


@FUZZ
@given(fraction=st.floats(0.0, 1.0))
def test_truncations(original, tmp_path, fraction):
    data = original[2]
    run = read_with(tmp_path, original, data[:int(len(data) * fraction)], 'cut')
    if run is not None and fraction < 0.99:
        assert run.problems, 'a cut bag read without a word'


@FUZZ
@given(flips=st.lists(st.tuples(st.floats(0.0, 1.0, exclude_max=True), st.integers(0, 7)),
                      min_size=1, max_size=8))
def test_bit_flips(original, tmp_path, flips):
    data = bytearray(original[2])
    for where, bit in flips:
        data[int(where * len(data))] ^= 1 << bit
    read_with(tmp_path, original, bytes(data), 'flipped')


@FUZZ
@given(data=st.binary(max_size=4096), keep_magic=st.booleans())
def test_arbitrary_bytes(original, tmp_path, data, keep_magic):
    if keep_magic:
        data = original[2][:8] + data   # past the magic, into the records
    assert read_with(tmp_path, original, data, 'garbage') is None or keep_magic
