#!/usr/bin/env bash
# Set up .venv and run the main job: `saq demo` (extra args are passed on).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
bash scripts/setup_env.sh
source "$ROOT/scripts/ros_env.sh"
exec "$ROOT/.venv/bin/saq" demo "$@"
