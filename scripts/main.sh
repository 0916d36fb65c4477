#!/usr/bin/env bash
# Set up .venv and run the main job: `saq demo` (extra args are passed on).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
bash scripts/setup_env.sh
export FASTRTPS_DEFAULT_PROFILES_FILE="$ROOT/config/dds/loopback.xml"
export RMW_IMPLEMENTATION="${RMW_IMPLEMENTATION:-rmw_fastrtps_cpp}"
export ROS_DOMAIN_ID="${SAQ_ROS_DOMAIN_ID:-$(( 100 + $$ % 100 ))}"
exec "$ROOT/.venv/bin/saq" demo "$@"
