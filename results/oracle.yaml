# airs_oracle: every AIRS position evaluated with the model-based action (MM phases, per-UE optimal
# ratios given the realised rates: genie-aided), the same draws at every position, pooled over seeds.
scenario_file: launch/local.yaml
seeds: [1, 2, 3, 4, 5]
realisations_per_seed: 500
positions_evaluated: 847
best: {grid_index: 61, position_m: [50, 90, 100], utility_mean: 18878482.85, utility_ci95: 162831.0325}
worst: {grid_index: 60, position_m: [0, 90, 100], utility_mean: 18804435.53, utility_ci95: 163044.1861}
best_position_m: [50, 90, 100]
genie_utility_mean: 18878482.85          # bit/J, the upper reference line
genie_utility_ci95: 162831.0325
spread_best_over_worst: 0.003937757754      # mean(best)/mean(worst) - 1 on paired draws
spread_ci95: 0.0002486858928
