"""Shared pytest setup for SAQ.

At import time (before any test imports rclpy) this points Fast DDS at the project's
loopback-only profile and picks a per-run ROS_DOMAIN_ID, unless the caller (e.g.
scripts/test.sh) already set them.
"""
import os
from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parents[1]
DDS_PROFILE = REPO_ROOT / 'config' / 'dds' / 'loopback.xml'

os.environ.setdefault('FASTRTPS_DEFAULT_PROFILES_FILE', str(DDS_PROFILE))
os.environ.setdefault('RMW_IMPLEMENTATION', 'rmw_fastrtps_cpp')
os.environ.setdefault('ROS_DOMAIN_ID', str(100 + os.getpid() % 100))


@pytest.fixture
def repo_root() -> Path:
    return REPO_ROOT


@pytest.fixture
def ros_context():
    """A fresh, initialised rclpy Context; shut down after the test.

    rclpy is imported here, so tests that do not use ROS never load it.
    """
    import rclpy
    from rclpy.context import Context

    ctx = Context()
    rclpy.init(context=ctx)
    try:
        yield ctx
    finally:
        rclpy.try_shutdown(context=ctx)
