#!/usr/bin/env bash
# Gathers the report fragments written by the experiments into results/REPORT.md.
set -euo pipefail
cd "$(dirname "$0")/.."
out=results/REPORT.md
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
  for f in fig4 fig5 fig6 fig7 fig8 fig9 fig10 overhead claims training_speed bench_env service_speed; do
    if [ -f "results/$f.md" ]; then cat "results/$f.md"; echo; fi
  done
  if [ -f results/provenance.txt ]; then
    echo "## Provenance"; echo; echo '```'; cat results/provenance.txt; echo '```'
  fi
} > "$out"
echo "assemble_report: wrote $out"
