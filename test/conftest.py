"""Fixtures of the multi-process tests."""

import pytest

from harness import new_domain_id, Processes


@pytest.fixture
def procs(tmp_path):
    group = Processes(tmp_path, new_domain_id())
    yield group
    group.stop_all()


@pytest.fixture
def ros_node(procs):
    """An rclpy node in the test process, on the same isolated domain as `procs`."""
    import os

    import rclpy
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=procs.domain_id)
    node = rclpy.create_node('test_probe', context=context)
    executor = rclpy.executors.SingleThreadedExecutor(context=context)
    executor.add_node(node)
    node.test_executor = executor
    yield node
    executor.shutdown()
    node.destroy_node()
    rclpy.try_shutdown(context=context)
