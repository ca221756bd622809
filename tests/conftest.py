"""Shared fixtures: a private ROS graph per test (own ROS_DOMAIN_ID, own log folder,
every process it starts stopped at the end) and an in-test rclpy node on that domain."""

import contextlib
import os
import sys
import time

import pytest

from auv_bringup.launcher import Launcher, ros_environment
from auv_common.ros_io import use_dds_profile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from domains import domain_for  # noqa: E402

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CONFIG = os.path.join(REPO, 'config')


@pytest.fixture
def domain_id(request):
    return domain_for(request.node.nodeid)


@pytest.fixture
def launcher(tmp_path, domain_id):
    """A Launcher for node processes on this test's domain; all stopped afterwards."""
    env = ros_environment(domain_id, log_dir=tmp_path / 'ros-log')
    with Launcher(env, tmp_path / 'node-logs') as graph:
        yield graph


@pytest.fixture
def ros_node(domain_id, tmp_path):
    """An rclpy node in the test process on this test's domain; spin with `spin_until`."""
    with probe_node(domain_id, tmp_path / 'ros-log') as node:
        yield node


@contextlib.contextmanager
def probe_node(domain_id, log_dir):
    """An rclpy node 'test_probe' in the test process on `domain_id` (ros_node's)."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    os.environ['ROS_LOG_DIR'] = str(log_dir)
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    use_dds_profile()   # the nodes' Fast DDS profile (a short heartbeat) for ours too
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain_id)
    node = rclpy.create_node('test_probe', context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)

    def spin_until(condition, timeout=20.0):
        """Spin until condition() is true; returns whether it became true in time."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if condition():
                return True
            executor.spin_once(timeout_sec=0.02)
        return condition()

    def until_answered(send, answered, timeout=60.0, period=0.5):
        """send() again every `period` s until answered() (at most `timeout` s), as the
        plant re-sends t_0 during discovery: a publisher that sees our subscription may
        not yet be seen by it (matching is per side), so the first answer can be lost;
        re-sending an instant gives the same outputs again. Returns answered()."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            send()
            if spin_until(answered, min(period, max(0.0, deadline - time.monotonic()))):
                return True
        return answered()

    node.spin_until = spin_until
    node.until_answered = until_answered
    yield node
    executor.remove_node(node)
    node.destroy_node()
    rclpy.shutdown(context=context)
