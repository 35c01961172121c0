#!/usr/bin/env bash
# Plots a run directory's metrics: per-episode reward and utility per actor,
# and the per-step reward. Writes <run_dir>/plots/*.png.
set -euo pipefail
run_dir=${1:?usage: plot_run.sh RUN_DIR}
mkdir -p "$run_dir/plots"
eps=$(ls "$run_dir"/metrics/episodes_actor*.csv 2>/dev/null || true)
[ -n "$eps" ] || { echo "plot_run: no metrics in $run_dir"; exit 1; }
plots=""
for f in $eps; do plots="$plots '$f' every ::1 using 1:2 with linespoints lw 2 title '$(basename "$f" .csv)',"; done
gnuplot <<GP
set terminal pngcairo size 1100,450 enhanced font "DejaVu Sans,11"
set output '$run_dir/plots/episodes.png'
set datafile separator ','
set multiplot layout 1,2
set grid
set xlabel 'episode'
set ylabel 'episode reward'
set title 'reward per episode'
plot ${plots%,}
set ylabel 'mean sum utility (bit/J)'
set title 'utility per episode'
plot $(for f in $eps; do printf "'%s' every ::1 using 1:4 with linespoints lw 2 title '%s'," "$f" "$(basename "$f" .csv)"; done | sed 's/,$//')
unset multiplot
GP
echo "plot_run: wrote $run_dir/plots/episodes.png"
