#!/usr/bin/env bash
# Set up .venv and run the whole test suite (extra args go to pytest). .ci/run calls this.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
bash scripts/setup_env.sh
source "$ROOT/scripts/ros_env.sh"
exec "$ROOT/.venv/bin/python" -m pytest tests -q "$@"
