#!/usr/bin/env bash
# Does a policy lag change what the learned schemes learn? Runs Fig. 7's
# learned schemes (experiments/plans/fig7.yaml without the Oracle) on the
# calibrated scenario, quick profile (50 episodes), with every seed once per
# learning.policy_lag, and writes results/policy_lag.md: per scheme and lag the
# final utility and the convergence episode (experiments/report/rules.py), with
# 95% intervals over the seeds, and the difference of the means against lag 0.
#
#   bash scripts/lag_study.sh [--seeds N] [--lags "0 1"] [--jobs J] [--report-only]
#
# Resumable: the sweeps live in runs/lag_study/lag<L>/ and a rerun skips every
# finished run. Environment: AIRS_BUILD_DIR (default build), AIRS_BUILD_COMMIT
# (the commit its binaries were built from, for the table; default HEAD).
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD
seeds=5 lags="0 1" jobs=1 report_only=0 domain=170
usage() { echo "usage: $0 [--seeds N] [--lags \"0 1\"] [--jobs J] [--domain D] [--report-only]" >&2; exit 2; }
while [ $# -gt 0 ]; do
  case "$1" in
    --seeds) [ $# -ge 2 ] || usage; seeds=$2; shift 2 ;;
    --lags) [ $# -ge 2 ] || usage; lags=$2; shift 2 ;;
    --jobs) [ $# -ge 2 ] || usage; jobs=$2; shift 2 ;;
    --domain) [ $# -ge 2 ] || usage; domain=$2; shift 2 ;;
    --report-only) report_only=1; shift ;;
    -h|--help) sed -n '2,/^set -euo/p' "$0" | sed -e '$d' -e 's/^# \{0,1\}//'; exit 0 ;;
    *) usage ;;
  esac
done
build=${AIRS_BUILD_DIR:-build}
sweep=$build/experiments/sweep/airs_sweep
[ -x "$sweep" ] || bash scripts/build.sh
runs=runs/lag_study
mkdir -p "$runs" results
bash scripts/calibrated_base.sh "$runs"

status=0
if [ "$report_only" = 0 ]; then
  for lag in $lags; do
    plan=$runs/lag$lag.plan.yaml
    python3 - "$root/$runs/local.yaml" "$lag" "$seeds" experiments/plans/fig7.yaml "$plan" <<'EOF'
import sys, yaml
base, lag, seeds, src, out = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4], sys.argv[5]
p = yaml.safe_load(open(src))
p['base'] = base
p['schemes'] = [s for s in p['schemes'] if s['overrides'].get('short_agent_node.policy') == 'learned']
p.setdefault('overrides', {})['learning.policy_lag'] = lag
p['profiles']['quick']['seeds'] = seeds
with open(out + '.part', 'w') as f:
    f.write('# Written by scripts/lag_study.sh from %s: learned schemes, policy_lag %d\n' % (src, lag))
    yaml.safe_dump(p, f, sort_keys=False)
EOF
    mv "$plan.part" "$plan"
    echo "lag_study: policy_lag $lag ($seeds seeds)"
    # A failed run is left for the next call (the sweep reruns it); the other lags still run.
    "$sweep" run "$plan" --profile quick --out "$runs/lag$lag" --jobs "$jobs" --domain "$domain" --progress-s 60 || status=$?
    [ "$status" = 130 ] && exit 130
  done
fi

cmd="bash scripts/lag_study.sh --seeds $seeds --lags \"$lags\""
commit=${AIRS_BUILD_COMMIT:-$(git rev-parse --short HEAD)}   # of the binaries, when the build is older than HEAD
python3 experiments/report/lag_study.py "$runs" "$lags" "$cmd" "$commit" > results/policy_lag.md.part
mv results/policy_lag.md.part results/policy_lag.md
cat results/policy_lag.md
exit "$status"
