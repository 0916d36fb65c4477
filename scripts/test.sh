#!/usr/bin/env bash
# Set up .venv and run the whole test suite (extra args go to pytest). .ci/run calls this.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
bash scripts/setup_env.sh
# Loopback-only Fast DDS and a per-run domain, so parallel runs never see each other.
# (ROS_LOCALHOST_ONLY is deprecated in Jazzy; not relied on.)
export FASTRTPS_DEFAULT_PROFILES_FILE="$ROOT/config/dds/loopback.xml"
export RMW_IMPLEMENTATION="${RMW_IMPLEMENTATION:-rmw_fastrtps_cpp}"
export ROS_DOMAIN_ID="${SAQ_ROS_DOMAIN_ID:-$(( 100 + $$ % 100 ))}"
exec "$ROOT/.venv/bin/python" -m pytest tests -q "$@"
