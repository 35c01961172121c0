#!/usr/bin/env bash
# Installs what is missing, builds, and regenerates the physics figures
# (Figs. 4-6) with their CSVs and results/REPORT.md, for the literal scenario
# (launch/paper.yaml -> results/) and the calibrated one
# (launch/paper_calibrated.yaml -> results/calibrated/).
#
#   bash scripts/run_physics.sh [--calibrate] [--scenario literal|calibrated|both] [airs_physics args...]
#
# --calibrate first fits the calibrated scenario again (airs_physics calibrate:
# writes launch/paper_calibrated.yaml and results/calibration.md). Other
# arguments go to airs_physics (e.g. --realisations 200 for a quick look).
set -euo pipefail
cd "$(dirname "$0")/.."
calibrate=0
scenario=both
args=()
while [ $# -gt 0 ]; do
  case "$1" in
    --calibrate) calibrate=1 ;;
    --scenario) scenario="${2:?--scenario needs literal, calibrated or both}"; shift ;;
    -h|--help) sed -n '2,12p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) args+=("$1") ;;
  esac
  shift
done
case "$scenario" in literal|calibrated|both) ;; *) echo "run_physics: --scenario: expected literal, calibrated or both (got '$scenario')" >&2; exit 2 ;; esac
bash scripts/install_deps.sh
bash scripts/build.sh
commit="$(git rev-parse --short HEAD 2>/dev/null || echo unknown)$(git diff --quiet HEAD -- . ':!results' ':!launch/paper_calibrated.yaml' 2>/dev/null || echo ' (with local changes)')"
physics=./build/experiments/airs_physics
provenance() {  # out_dir command start
  {
    echo "command: $2"
    echo "commit:  $commit"
    echo "date:    $(date -u +%Y-%m-%dT%H:%M:%SZ)"
    echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //')"
    echo "elapsed: $(( $(date +%s) - $3 )) s"
  } > "$1/provenance.txt"
}
if [ "$calibrate" = 1 ]; then
  start=$(date +%s)
  AIRS_PROVENANCE="commit $commit, $(date -u +%Y-%m-%d)" \
    "$physics" calibrate --config launch/paper.yaml --write launch/paper_calibrated.yaml --out results "${args[@]}"
  echo "calibrate: $(( $(date +%s) - start )) s" > results/calibration_time.txt
fi
if [ "$scenario" != calibrated ]; then
  start=$(date +%s)
  "$physics" all --config launch/paper.yaml --out results "${args[@]}"
  provenance results "$physics all --config launch/paper.yaml --out results ${args[*]}" "$start"
fi
if [ "$scenario" != literal ]; then
  mkdir -p results/calibrated
  start=$(date +%s)
  "$physics" all --config launch/paper_calibrated.yaml --out results/calibrated "${args[@]}"
  provenance results/calibrated "$physics all --config launch/paper_calibrated.yaml --out results/calibrated ${args[*]}" "$start"
fi
bash scripts/assemble_report.sh
echo "run_physics: results in results/ and results/calibrated/ (report: results/REPORT.md)"
