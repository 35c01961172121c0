# The paper's scenario calibrated to the paper's own reported operating points.
# Written by `airs_physics calibrate` (commit 22f752e, 2026-12-17); do not edit by hand:
# run it again. Everything not below is paper.yaml's scenario (scenario_from).
# The three knobs are fitted to three reported points with common random numbers over
# 400 realisations, phases by the zf_sum_rate optimiser; results/calibration.md gives
# every point's residual and the family of fits that come close.
scenario_from: paper.yaml

scenario:
  radio:
    noise_dbm: -110.46                 # [calibrated] Fig. 4: DIRS SINR growth 2.79x from 4 to 20 W (model 2.790x)
    extra_loss_db:
      US: 47.82                      # [calibrated] Fig. 5: SINR 4.3933 with 72 AIRS elements at -2 dBW (model 4.3957)
      UD: 41.12                      # [calibrated] Fig. 5: SINR 1.2241 without AIRS at -2 dBW (model 1.2241)

# The physics figures on this scenario (paper.yaml's settings).
physics:
  realisations: 1000
  phase_optimizer: zf_sum_rate
  fig4:
    power_w: [4, 6, 8, 10, 12, 14, 16, 18, 20]
    active_jammer_positions_m: [[200, 200, 0], [20, 100, 0]]
    dirs_elements: [512, 1024]
  fig5:
    power_dbw: [-10, -8, -6, -4, -2, 0, 2, 4, 6, 8, 10]
    airs_elements: [72, 200]
    gain_airs_elements: [16, 32, 64, 128, 256, 512, 1024]
    gain_blockage_db: [0, 10, 20, 30]
  fig6:
    xy_altitude_m: 100
    yz_x_m: 0
    blockage_db: [0, 20]
  calibration:
    power_dbw: -2
    sinr_without_airs: 1.22410
    airs_elements: 72
    sinr_with_airs: 4.3933
    larger_airs_elements: 200
    larger_airs_gain: 1.3961
    dirs_growth_power_w: [4, 20]
    dirs_elements: 1024
    dirs_growth: 2.79
    aj_growth: 4.56
    realisations: 400
    family_dirs_growth: [1.5, 2.0, 3.5, 4.5]
    phase_optimizer: zf_sum_rate
