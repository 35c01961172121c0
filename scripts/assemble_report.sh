#!/usr/bin/env bash
# Gathers the report fragments written by the experiments into results/REPORT.md.
set -euo pipefail
cd "$(dirname "$0")/.."
out=results/REPORT.md
# The calibrated scenario's fragments, their headings marked and their links
# (relative to results/calibrated/) made relative to results/.
calibrated() {
  local f
  for f in "$@"; do
    if [ -f "results/calibrated/$f.md" ]; then
      sed -e 's|^## \(Fig\. [0-9]*\):|## \1 (calibrated scenario):|' -e 's|^## \(Overhead per scheme\)|## \1 (calibrated scenario)|' \
        -e 's|](\(fig[0-9][^)]*\))|](calibrated/\1)|g' \
        -e 's|`\(fig[0-9][a-z0-9_]*\(/[a-z0-9_*]*\)\{0,1\}\.csv\)`|`calibrated/\1`|g' "results/calibrated/$f.md"
      echo
    fi
  done
}
{
  cat <<'HEAD'
# Results: AIRS-aided secure offloading against DISCO jamming

Every number below was produced by this repository's own commands; each
section names the command and the CSV it comes from. The scenario is
`launch/paper.yaml` (each parameter there is marked as from the paper, from the
DISCO authors' code, or assumed, with the reason). Intervals are normal 95%
confidence intervals over Monte-Carlo realisations.

Regenerate the physics figures: `bash scripts/run_physics.sh` (or
`build/experiments/airs_physics all --out results`). Regenerate the speed
sections: `bash scripts/measure_training.sh`, `bash scripts/bench_env.sh` and `bash scripts/measure_service.sh`.
Regenerate the learning figures (Figs. 7-10), the overhead table and the claims
table: `bash scripts/run_experiments.sh quick` (or `paper`); their intervals
are Student-t 95% intervals over seeds.

HEAD
  for f in fig4 fig5 fig6; do
    if [ -f "results/$f.md" ]; then cat "results/$f.md"; echo; fi
  done
  if [ -f results/calibration.md ] || [ -d results/calibrated ]; then
    cat <<'CAL'
# The calibrated scenario

`launch/paper_calibrated.yaml` is `launch/paper.yaml` with three knobs fitted by
`airs_physics calibrate` to the paper's own reported SINR points (below); the
path-loss laws and the geometry are the paper's. Regenerate:
`bash scripts/run_physics.sh --calibrate`.

CAL
    if [ -f results/calibration.md ]; then cat results/calibration.md; echo; fi
    calibrated fig4 fig5 fig6
    echo "# Learning results (literal scenario)"; echo
  fi
  for f in fig7 fig8 fig9 fig10 overhead; do
    if [ -f "results/$f.md" ]; then cat "results/$f.md"; echo; fi
  done
  if [ -f results/calibrated/fig7.md ]; then
    echo "# Learning results (calibrated scenario)"; echo
    calibrated fig7 fig8 fig9 fig10 overhead diagnosis
  fi
  for f in claims training_speed bench_env service_speed; do
    if [ -f "results/$f.md" ]; then cat "results/$f.md"; echo; fi
  done
  if [ -f results/provenance.txt ]; then
    echo "## Provenance"; echo; echo '```'; cat results/provenance.txt; echo '```'
  fi
  if [ -f results/calibrated/provenance.txt ]; then
    echo; echo "Calibrated scenario:"; echo; echo '```'; cat results/calibrated/provenance.txt; echo '```'
  fi
} > "$out"
echo "assemble_report: wrote $out"
