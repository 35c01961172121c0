#!/usr/bin/env bash
# Where the learned schemes lose against the Oracle in the calibrated
# scenario: experiments/plans/diagnose_calibrated.yaml (placement, phases and
# ratios each learned or model-based in turn) through airs_sweep, then
# results/calibrated/diagnosis.md (experiments/report/diagnosis.py).
#
#   bash scripts/diagnose_calibrated.sh [quick|paper] [--report-only]
#
# The Oracle's position comes from results/calibrated/oracle.yaml (written by
# `bash scripts/run_experiments.sh PROFILE --scenario calibrated`). Runs go to
# runs/diagnose_calibrated_<profile>/; finished runs are skipped, so an
# interrupted call resumes. Environment: AIRS_BUILD_DIR (default build),
# AIRS_DIAG_DOMAIN (DDS domain of job slot 0, default 185), AIRS_EXP_JOBS (2).
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD
profile=quick report_only=0
for a in "$@"; do
  case "$a" in
    quick|paper) profile=$a ;;
    --report-only) report_only=1 ;;
    -h|--help) sed -n '2,/^set -euo/p' "$0" | sed -e '$d' -e 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "usage: $0 [quick|paper] [--report-only]" >&2; exit 2 ;;
  esac
done
build=${AIRS_BUILD_DIR:-build}
sweep=$build/experiments/sweep/airs_sweep
[ -x "$sweep" ] || { bash scripts/build.sh; sweep=build/experiments/sweep/airs_sweep; }
oracle=results/calibrated/oracle.yaml
[ -s "$oracle" ] || { echo "diagnose_calibrated: no $oracle; run: bash scripts/run_experiments.sh $profile --scenario calibrated" >&2; exit 1; }
runs=runs/diagnose_calibrated_$profile
if [ "$report_only" = 0 ]; then
  bash scripts/calibrated_base.sh "$runs"
  bash scripts/derive_plan.sh experiments/plans/diagnose_calibrated.yaml "$root/$runs/local.yaml" "$oracle" "$runs/plan.yaml"
  grep -q "# ORACLE_POSITION" "$runs/plan.yaml" || { echo "diagnose_calibrated: the plan has no Oracle position to set" >&2; exit 1; }
  "$sweep" run "$runs/plan.yaml" --profile "$profile" --out "$runs/sweep" --jobs "${AIRS_EXP_JOBS:-2}" \
    --domain "${AIRS_DIAG_DOMAIN:-185}" --progress-s 30
fi
python3 experiments/report/diagnosis.py "$runs/sweep" "$oracle" results/calibrated "bash scripts/diagnose_calibrated.sh $profile"
