#!/usr/bin/env bash
# Installs what is missing, builds, and regenerates the physics figures
# (Figs. 4-6) with their CSVs and results/REPORT.md.
# Extra arguments go to airs_physics (e.g. --realisations 200 for a quick look).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install_deps.sh
bash scripts/build.sh
start=$(date +%s)
commit="$(git rev-parse --short HEAD 2>/dev/null || echo unknown)$(git diff --quiet HEAD -- . ':!results' 2>/dev/null || echo ' (with local changes)')"
./build/experiments/airs_physics all --config launch/paper.yaml --out results "$@"
{
  echo "command: build/experiments/airs_physics all --config launch/paper.yaml --out results $*"
  echo "commit:  $commit"
  echo "date:    $(date -u +%Y-%m-%dT%H:%M:%SZ)"
  echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //')"
  echo "elapsed: $(( $(date +%s) - start )) s"
} > results/provenance.txt
bash scripts/assemble_report.sh
echo "run_physics: results in results/ (report: results/REPORT.md)"
