#!/usr/bin/env bash
# Figs. 7-10 of the paper, the overhead table and the claims table.
#
#   bash scripts/run_experiments.sh [quick|paper] [--scenario literal|calibrated] [--report-only]
#
# --scenario literal (default): launch/local.yaml as it is (launch/paper.yaml's
#   scenario); runs in runs/experiments_<profile>/, results in results/.
# --scenario calibrated: the same service on launch/paper_calibrated.yaml (a
#   copy of local.yaml with that scenario_from, in the runs directory); runs in
#   runs/experiments_calibrated_<profile>/, results in results/calibrated/, and
#   the Oracle ranks with the ZF sum-rate phases (there the channel-power
#   phases leave most of the AIRS gain unused, results/calibration.md), after
#   a channel-power screen of every position (airs_oracle --screen-keep 20).
#
# 1. airs_oracle: every AIRS grid position with the model-based optimiser over
#    the plan's seeds -> runs/experiments_<profile>/oracle.yaml (best position,
#    genie utility), kept there so that a resumed call does not search again.
# 2. airs_sweep run for experiments/plans/fig7..fig10.yaml with the profile
#    (fig7's Oracle scheme gets the best position) -> runs/experiments_<profile>/.
#    Finished runs are skipped, so an interrupted call resumes.
# 3. Once every plan has its runs: airs_sweep aggregate -> results/fig7..fig10/
#    (mean and 95% CI over seeds, PNGs; each replaced only when its aggregate
#    succeeded), the Oracle copied to results/oracle.yaml, then the fragments
#    results/fig7..fig10.md, overhead.md, claims.md (experiments/report/report.py,
#    its rules in experiments/report/rules.py), and results/REPORT.md through
#    scripts/assemble_report.sh. A call that fails before leaves results/ as it
#    was. `bash scripts/run_experiments.sh PROFILE --report-only` redoes only
#    the fragments and REPORT.md from the runs and aggregates already there.
# Builds nothing unless the binaries are missing (then scripts/build.sh).
# Environment: AIRS_BUILD_DIR (default build), AIRS_EXP_DOMAIN (DDS domain of
# job slot 0, default 195), AIRS_EXP_JOBS (runs at a time, default 2);
# AIRS_EXP_EXECUTOR=slurm runs each plan as a Slurm job array instead, with
# AIRS_EXP_SLURM_ARGS added to airs_sweep run (docs/cluster.md).
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD
usage() { echo "usage: $0 [quick|paper] [--scenario literal|calibrated] [--report-only]" >&2; exit 2; }
profile=quick scenario=literal report_only=0
while [ $# -gt 0 ]; do
  case "$1" in
    quick|paper) profile=$1 ;;
    --scenario) [ $# -ge 2 ] || usage; scenario=$2; shift ;;
    --scenario=*) scenario=${1#--scenario=} ;;
    --report-only) report_only=1 ;;
    -h|--help) sed -n '2,/^set -euo/p' "$0" | sed -e '$d' -e 's/^# \{0,1\}//'; exit 0 ;;
    *) usage ;;
  esac
  shift
done
case "$profile" in
  quick) seeds=1,2; realisations=40 ;;
  paper) seeds=1,2,3,4,5; realisations=500 ;;
esac
build=${AIRS_BUILD_DIR:-build}
domain=${AIRS_EXP_DOMAIN:-195}
jobs=${AIRS_EXP_JOBS:-2}
executor=(--jobs "$jobs")
if [ "${AIRS_EXP_EXECUTOR:-local}" = slurm ]; then read -r -a executor <<< "--executor slurm ${AIRS_EXP_SLURM_ARGS:-}"; fi
sweep=$build/experiments/sweep/airs_sweep
oracle=$build/experiments/oracle/airs_oracle
for b in "$sweep" "$oracle" "$build/tools/launch/airs_launch"; do
  if [ ! -x "$b" ]; then bash scripts/build.sh; build=build; sweep=$build/experiments/sweep/airs_sweep; oracle=$build/experiments/oracle/airs_oracle; break; fi
done
case "$scenario" in
  literal) runs=runs/experiments_$profile; res=results; base=$root/launch/local.yaml; phases=(--phases channel_power) ;;
  calibrated)
    runs=runs/experiments_calibrated_$profile; res=results/calibrated; base=$root/$runs/local.yaml; phases=(--phases zf_sum_rate --screen-keep 20)
    bash scripts/calibrated_base.sh "$runs" ;;
  *) usage ;;
esac
mkdir -p "$runs" "$res"

# The fragments from the runs (per-seed values straight from the run directories).
cmd="bash scripts/run_experiments.sh $profile"
[ "$scenario" = literal ] || cmd="$cmd --scenario $scenario"
report() {
  python3 experiments/report/report.py "$profile" "$runs" "$res" experiments/plots "$cmd" "$scenario"
  python3 experiments/report/claims.py results   # both scenarios' claims side by side
}
if [ "$report_only" = 1 ]; then report; bash scripts/assemble_report.sh; exit 0; fi
start=$(date +%s)
timing=$runs/timing.txt
: > "$timing"

# 1. Oracle (once per runs directory: the search is the same every call)
t0=$(date +%s)
if [ -s "$runs/oracle.yaml" ] && [ -s "$runs/oracle_positions.csv" ]; then
  echo "run_experiments: Oracle from $runs/oracle.yaml (searched by an earlier call)"
else
  # The literal search keeps the channel-power phases: there the two optimisers
  # differ by < 0.2 % in SINR, and 847 positions x seeds x draws with the
  # ZF-rate optimiser (2.1 ms an action at N_A = 128 against 0.37 ms,
  # BM_Phases) take about 40 min on the paper profile, not 13 min. The
  # calibrated search screens every position with those phases and evaluates
  # the 20 best (and the worst) with the ZF-rate ones: on the quick profile it
  # finds the full search's best position and genie value.
  "$oracle" --config "$base" --seeds "$seeds" --realisations "$realisations" --threads 2 \
    "${phases[@]}" --out "$runs/oracle.part.yaml" --csv "$runs/oracle_positions.part.csv"
  mv "$runs/oracle_positions.part.csv" "$runs/oracle_positions.csv"
  mv "$runs/oracle.part.yaml" "$runs/oracle.yaml"
  echo "$(( $(date +%s) - t0 ))" > "$runs/oracle_wall_s.txt"  # kept for the report of a later, resumed call
fi
echo "oracle $(( $(date +%s) - t0 ))" >> "$timing"

# 2. The plans: every derived copy has the absolute base (local.yaml or its
# calibrated copy); fig7's also the Oracle position.
for fig in fig7 fig8 fig9 fig10; do
  bash scripts/derive_plan.sh experiments/plans/$fig.yaml "$base" "$runs/oracle.yaml" "$runs/$fig.plan.yaml"
done
grep -q "# ORACLE_POSITION" "$runs/fig7.plan.yaml" || { echo "run_experiments: fig7 has no Oracle position to set" >&2; exit 1; }
status=0
for fig in fig7 fig8 fig9 fig10; do
  plan=$runs/$fig.plan.yaml
  t0=$(date +%s)
  "$sweep" run "$plan" --profile "$profile" --out "$runs/$fig" "${executor[@]}" --domain "$domain" --progress-s 30 || status=$?
  echo "$fig $(( $(date +%s) - t0 ))" >> "$timing"
  [ "$status" = 130 ] && exit 130
done

# 3. Aggregate and report.
for fig in fig7 fig8 fig9 fig10; do
  if [ ! -f "$runs/$fig/sweep.yaml" ]; then
    echo "run_experiments: $fig has no runs ($runs/$fig); results/ left as it was" >&2
    exit 1
  fi
done
for fig in fig7 fig8 fig9 fig10; do
  metrics=mean_sum_energy_j,mean_sum_utility
  [ "$fig" = fig9 ] && metrics=mean_sinr,mean_sum_utility
  rm -rf "$res/$fig.new"
  "$sweep" aggregate "$runs/$fig" --out "$res/$fig.new" --plot-metrics "$metrics"
  rm -rf "$res/$fig"
  mv "$res/$fig.new" "$res/$fig"
done
cp "$runs/oracle.yaml" "$res/oracle.yaml"
cp "$runs/oracle_positions.csv" "$res/oracle_positions.csv"
echo "total $(( $(date +%s) - start ))" >> "$timing"
report
bash scripts/assemble_report.sh
exit "$status"
