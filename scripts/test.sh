#!/usr/bin/env bash
# Set up .venv and run the whole test suite (extra args go to pytest). .ci/run calls this.
# pytest-xdist spreads the tests over one worker per CPU (SAQ_TEST_WORKERS overrides:
# a number, or 0 for one process); each worker has a ROS domain of its own
# (tests/conftest.py), and the two findings files share one worker (--dist loadgroup).
# Tests marked host_exclusive read host-wide counters: they run alone, afterwards.
# Exit status: the first phase's failure, else the second's ("no test selected", 5,
# counts as success in either phase, e.g. with a -k that leaves one phase empty).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
bash scripts/setup_env.sh
source "$ROOT/scripts/ros_env.sh"
phase() {
    local rc=0
    "$ROOT/.venv/bin/python" -m pytest tests -q "$@" || rc=$?
    [ "$rc" -eq 5 ] && rc=0
    return "$rc"
}
status=0
phase -n "${SAQ_TEST_WORKERS:-auto}" --dist loadgroup -m "not host_exclusive" "$@" || status=$?
phase -m host_exclusive "$@" || { rc=$?; [ "$status" -ne 0 ] || status=$rc; }
exit "$status"
