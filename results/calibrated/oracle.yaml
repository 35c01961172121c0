# airs_oracle: every AIRS position evaluated with the model-based action (optimised phases, per-UE
# optimal ratios given the realised rates: genie-aided), the same draws at every position, pooled over seeds.
scenario_file: /work/main/runs/experiments_calibrated_quick/local.yaml
phase_objective: zf_sum_rate
seeds: [1, 2]
realisations_per_seed: 40
positions_evaluated: 847
best: {grid_index: 72, position_m: [50, 140, 100], utility_mean: 8262176.066, utility_ci95: 386346.5171}
worst: {grid_index: 736, position_m: [250, -160, 400], utility_mean: 885140.0389, utility_ci95: 202001.6106}
best_position_m: [50, 140, 100]
genie_utility_mean: 8262176.066          # bit/J, the upper reference line
genie_utility_ci95: 386346.5171
spread_best_over_worst: 8.334315141      # mean(best)/mean(worst) - 1 on paired draws
spread_ci95: 1.942475342
