#!/usr/bin/env bash
# The main job: installs what is missing, builds, and runs the service over
# DDS with every node on this host (env_node, short_agent_node,
# long_agent_node, learner) from launch/local.yaml, showing progress; then
# plots the run. Extra arguments go to airs_launch (e.g. --episodes 5).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install_deps.sh
bash scripts/build.sh
run_dir="runs/$(date -u +%Y%m%dT%H%M%SZ)_local"
./build/tools/launch/airs_launch launch/local.yaml --run-dir "$run_dir" "$@"
bash scripts/plot_run.sh "$run_dir"
echo "run_main: run directory $run_dir (metrics/, plots/, logs/, run.yaml)"
