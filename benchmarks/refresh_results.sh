#!/usr/bin/env bash
# Rerun the benchmarks whose results the docs' Performance page shows, one after the
# other (never two at once: they time each other), on the installed packages, with the
# arguments recorded in each file; each writes benchmarks/results/<name>.json. Run it on
# a committed tree (the files record the commit and whether the tree was dirty), on an
# otherwise idle machine, then commit the files. Extra arguments: names to run (default all).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
bash scripts/setup_env.sh
source "$ROOT/scripts/ros_env.sh"
PY="$ROOT/.venv/bin/python"
declare -A RUNS=(
  [startup_floor]="benchmarks/startup_floor.py"
  [bench_sink]="benchmarks/bench_sink.py"
  [bench_road]="benchmarks/bench_road.py --duration 20 --repeat 3"
  [bench_sweep]="benchmarks/bench_sweep.py --quick"
  [bench_throughput]="benchmarks/bench_throughput.py"
  [probe_search]="benchmarks/probe_search.py --laws type4 --presets chalasani --omega 12:45:24 --probe 12 --jobs 2"
  [bench_graph]="benchmarks/bench_graph.py --windows 100 --repeat 1"
  [check_discovery]="benchmarks/check_discovery.py --probes 20"
  [bench_bound]="benchmarks/bench_bound.py"
  [stress_signals_nodes]="benchmarks/stress_signals.py --entries plant,controller,sweep,road,replay,live --name stress_signals_nodes --seed 30"
  [stress_signals_commands]="benchmarks/stress_signals.py --entries saq-sweep,saq-road,saq-demo,saq-design --name stress_signals_commands --seed 31"
)
# the stress runs take 30-60 min each: named, not in the default order
ORDER=(startup_floor bench_sink bench_road bench_sweep bench_throughput probe_search bench_graph check_discovery bench_bound)
[ "$#" -gt 0 ] && ORDER=("$@")
for name in "${ORDER[@]}"; do
  cmd="${RUNS[$name]:-}"
  [ -n "$cmd" ] || { echo "refresh_results: error: $name: not one of ${!RUNS[*]}" >&2; exit 2; }
  echo "refresh_results: $name: $cmd" >&2
  start=$(date +%s)
  # shellcheck disable=SC2086
  "$PY" $cmd > "/tmp/saq_refresh_$name.log" 2>&1 || { echo "refresh_results: $name failed (log /tmp/saq_refresh_$name.log)" >&2; exit 1; }
  echo "refresh_results: $name done in $(( $(date +%s) - start )) s" >&2
done
