#!/usr/bin/env bash
# Set up .venv and run the whole test suite (extra args go to pytest). .ci/run calls this.
# pytest-xdist spreads the tests over one worker per CPU (SAQ_TEST_WORKERS overrides:
# a number, or 0 for one process); each worker has a ROS domain of its own
# (tests/conftest.py), and the two findings files share one worker (--dist loadgroup).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
bash scripts/setup_env.sh
source "$ROOT/scripts/ros_env.sh"
exec "$ROOT/.venv/bin/python" -m pytest tests -q -n "${SAQ_TEST_WORKERS:-auto}" --dist loadgroup "$@"
