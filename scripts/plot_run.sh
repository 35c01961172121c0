#!/usr/bin/env bash
# Plots a run directory's learning curve: per actor, the episode reward, the
# mean sum utility, the mean sum energy and the fraction of deadlines met,
# each with its 10-episode moving average. Writes
# <run_dir>/plots/learning_curve_actor<a>.csv and
# <run_dir>/plots/learning_curve.png.
set -euo pipefail
run_dir=${1:?usage: plot_run.sh RUN_DIR}
mkdir -p "$run_dir/plots"
eps=$(ls "$run_dir"/metrics/episodes_actor*.csv 2>/dev/null || true)
[ -n "$eps" ] || { echo "plot_run: no metrics in $run_dir"; exit 1; }
curves=()
for f in $eps; do
  a=$(basename "$f" .csv | sed 's/episodes_//')
  out="$run_dir/plots/learning_curve_$a.csv"
  # episodes CSV: episode,reward,mean_step_reward,mean_sum_utility,mean_sum_energy_j,mean_sinr,deadline_met_fraction
  awk -F, -v w=10 'BEGIN { OFS = ","; print "episode,reward,reward_ma10,mean_sum_utility,utility_ma10,mean_sum_energy_j,energy_ma10,deadline_met_fraction,deadline_met_ma10" }
    NR > 1 {
      n = NR - 2; r[n] = $2; u[n] = $4; e[n] = $5; d[n] = $7
      lo = n - w + 1; if (lo < 0) lo = 0
      sr = su = se = sd = 0
      for (i = lo; i <= n; ++i) { sr += r[i]; su += u[i]; se += e[i]; sd += d[i] }
      k = n - lo + 1
      printf "%s,%.10g,%.10g,%.10g,%.10g,%.10g,%.10g,%.10g,%.10g\n", $1, $2, sr / k, $4, su / k, $5, se / k, $7, sd / k
    }' "$f" > "$out"
  curves+=("$out")
done
panel() {  # column of the raw value, column of its average, y label, title
  local raw=$1 avg=$2 label=$3 title=$4 plots="" c
  for c in "${curves[@]}"; do
    local t; t=$(basename "$c" .csv | sed 's/learning_curve_//')
    plots="$plots '$c' every ::1 using 1:$raw with points pt 7 ps 0.4 lc rgb '#9ecae1' title '$t',"
    plots="$plots '$c' every ::1 using 1:$avg with lines lw 2.5 lc rgb '#08519c' title '$t, 10-episode mean',"
  done
  printf "set ylabel '%s'\nset title '%s'\nplot %s\n" "$label" "$title" "${plots%,}"
}
gnuplot <<GP
set terminal pngcairo size 1400,900 enhanced font "DejaVu Sans,11"
set output '$run_dir/plots/learning_curve.png'
set datafile separator ','
set multiplot layout 2,2 title 'Learning curve: $(basename "$run_dir")' noenhanced
set grid
set key bottom right
set xlabel 'episode'
$(panel 2 3 'episode reward' 'reward per episode')
$(panel 4 5 'mean sum utility (bit/J)' 'utility')
$(panel 6 7 'mean sum energy per interval (J)' 'energy')
set yrange [0:1]
$(panel 8 9 'fraction of (UE, interval) deadlines met' 'deadlines met')
unset multiplot
GP
echo "plot_run: wrote $run_dir/plots/learning_curve.png and ${curves[*]}"
