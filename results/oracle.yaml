# airs_oracle: every AIRS position evaluated with the model-based action (MM phases, per-UE optimal
# ratios given the realised rates: genie-aided), the same draws at every position, pooled over seeds.
scenario_file: launch/local.yaml
seeds: [1, 2]
realisations_per_seed: 40
positions_evaluated: 847
best: {grid_index: 59, position_m: [-50, 90, 100], utility_mean: 18812742.83, utility_ci95: 965456.2844}
worst: {grid_index: 60, position_m: [0, 90, 100], utility_mean: 18717145.01, utility_ci95: 974943.4321}
best_position_m: [-50, 90, 100]
genie_utility_mean: 18812742.83          # bit/J, the upper reference line
genie_utility_ci95: 965456.2844
spread_best_over_worst: 0.005107499999      # mean(best)/mean(worst) - 1 on paired draws
spread_ci95: 0.002567843599
