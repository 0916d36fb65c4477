"""Shared pytest setup for SAQ.

At import time (before any test imports rclpy) this points Fast DDS at the project's
default loopback-only profile (``saq_sweep.dds``: shared memory for data, UDPv4 on
127.0.0.1 for discovery) and picks a per-run ROS_DOMAIN_ID, unless the caller (e.g.
scripts/test.sh) already set them.

Under CI (``CI=true`` in the environment, as CI services set it) a skipped test is a
failure: the suite has no legitimate skip, only ones for something missing (rclpy,
``pytest.importorskip``; a console script not installed), and a CI run that skipped the
graph tests must not pass.  A test's skip (in setup or call) is reported as a failure
naming the skip's reason; a module skipped while collected (a module-level
``importorskip``) is collected as one failing item, ``<module>::skipped_while_collected``,
so the rest of the suite still runs.  Without ``CI=true`` skips stay skips.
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


#: ``CI=true``: skips fail the run (see the module docstring).
CI = os.environ.get('CI', '').strip().lower() == 'true'


def _ci_skip_message(reason: str) -> str:
    return (f"CI=true: a skip fails under CI (every test must run there), and this one was skipped: {reason} "
            "-- install what it names (scripts/setup_env.sh installs rclpy and the console scripts)")


def _skip_reason(longrepr) -> str:
    if isinstance(longrepr, tuple) and len(longrepr) == 3:  # (path, line, "Skipped: reason")
        return str(longrepr[2]).removeprefix('Skipped: ')
    return str(longrepr)


class _SkippedWhileCollected(pytest.Item):
    """Stands, under CI, for a module that skipped itself while collected; fails when run."""

    def __init__(self, *, reason: str, **kwargs) -> None:
        super().__init__(**kwargs)
        self.reason = reason

    def runtest(self) -> None:
        pytest.fail(_ci_skip_message(f"{self.parent.nodeid} (the whole module): {self.reason}"), pytrace=False)

    def reportinfo(self):
        return self.path, None, f"{self.parent.nodeid}: skipped while collected"


@pytest.hookimpl(wrapper=True)
def pytest_make_collect_report(collector):
    report = yield
    if CI and report.skipped and isinstance(collector, pytest.Module):
        item = _SkippedWhileCollected.from_parent(collector, name='skipped_while_collected',
                                                  reason=_skip_reason(report.longrepr))
        report = pytest.CollectReport(report.nodeid, 'passed', None, [item], report.sections)
    return report


@pytest.hookimpl(wrapper=True)
def pytest_runtest_makereport(item, call):
    report = yield
    if CI and report.skipped and not hasattr(report, 'wasxfail'):  # an xfail is reported as skipped
        report.outcome = 'failed'
        report.longrepr = _ci_skip_message(_skip_reason(report.longrepr))
    return report


def pytest_report_header(config):
    return 'CI=true: a skipped test fails the run' if CI else None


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
