"""Shared pytest setup for SAQ.

At import time (before any test imports rclpy) this points Fast DDS at the project's
default loopback-only profile (``saq_sweep.dds``: shared memory for data, UDPv4 on
127.0.0.1 for discovery) and picks a per-run ROS_DOMAIN_ID, unless the caller (e.g.
scripts/test.sh) already set them.
"""
import os
from pathlib import Path

import pytest

from saq_sweep.dds import DEFAULT_DDS, PROFILES

REPO_ROOT = Path(__file__).resolve().parents[1]
DDS_PROFILE = REPO_ROOT / 'config' / 'dds' / PROFILES[DEFAULT_DDS]  # the repository's copy

os.environ.setdefault('FASTRTPS_DEFAULT_PROFILES_FILE', str(DDS_PROFILE))
os.environ.setdefault('RMW_IMPLEMENTATION', 'rmw_fastrtps_cpp')
os.environ.setdefault('ROS_DOMAIN_ID', str(100 + os.getpid() % 100))
#: Under pytest-xdist (scripts/test.sh: one worker per CPU) each worker is a test run of its
#: own and gets a domain of its own: worker N moves the run's domain by 101 N modulo 233
#: (Fast DDS's valid ids are 0-232), so worker 1 of a run based in 100-199 (ros_env.sh)
#: lands in 201-232 or 0-66, never on another run's worker 0.
XDIST_DOMAIN_STRIDE = 101
if os.environ.get('PYTEST_XDIST_WORKER', '').startswith('gw'):
    _worker = int(os.environ['PYTEST_XDIST_WORKER'][2:])
    os.environ['ROS_DOMAIN_ID'] = str((int(os.environ['ROS_DOMAIN_ID']) + XDIST_DOMAIN_STRIDE * _worker) % 233)


def pytest_configure(config) -> None:
    config.addinivalue_line(
        "markers",
        "host_exclusive: reads a host-wide counter (e.g. /proc/net/snmp's UDP datagrams), which "
        "tests running beside it would disturb; scripts/test.sh runs these alone, after the others")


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


@pytest.fixture(scope="session")
def finding_inputs() -> dict:
    """Every input of ``saq_sweep.thesis.findings`` (name -> computed value), once per
    session for test_findings.py and test_findings_table.py (they need the same keys;
    each computed them serially: the slowest setup of the suite).  The ideal-engine keys
    are spread over the CPUs with ``fork_map``, largest cost first, as ``saq figures``
    does; the node-graph key (``GraphRigKey``: rclpy, DDS threads) runs here, not in a
    forked child."""
    from saq_sweep.runs.forkmap import fork_map
    from saq_sweep.thesis.findings import GraphRigKey, required_inputs

    keys = required_inputs()
    graph = [n for n, k in keys.items() if isinstance(k, GraphRigKey)]
    ideal = sorted((n for n in keys if n not in graph), key=lambda n: -keys[n].cost())
    values = fork_map(_compute_key, [keys[n] for n in ideal], jobs=os.cpu_count() or 1)
    out = dict(zip(ideal, values))
    out.update({n: keys[n].compute() for n in graph})
    return out


def _compute_key(key):
    return key.compute()
