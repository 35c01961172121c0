# The paper's scenario (Min et al., "Aerial IRS Deployment-Aided Secure
# Computation Offloading Against DISCO Jamming Attacks", §V and Table III).
# Every value says where it comes from: [paper] = stated in the paper,
# [DISCO code] = the DISCO authors' public simulation code, [assumed] = not in
# the paper, chosen here for the reason given. Units are in the key names.
scenario:
  seed: 1                          # [assumed] any seed; every random stream derives from it

  sizes:
    ues: 3                         # K [paper]
    ap_antennas: 12                # M [paper]
    airs_elements: 128             # N_A [paper]
    dirs_elements: 1024            # N_D [paper]; a 32 x 32 planar array

  arrays:
    wavelength_m: 0.05             # [DISCO code] 6 GHz; the paper states no carrier
    spacing_m: 0.025               # [paper] d = lambda / 2

  geometry:
    ap_m: [0, 0, 0]                # [paper] the AP sits at the origin
    dirs_m: [0, 2, 0]              # [DISCO code] the jammer is about 2 m from the AP, here towards the UEs
    ue_area_center_m: [0, 180, 0]  # [DISCO code] users around (0, 180) m
    ue_area_side_m: 40             # [paper, Fig. 10] UEs uniform in a 40 x 40 m square, drawn once per seed

  radio:
    bandwidth_hz: 2.0e6            # B [paper]
    noise_dbm: -80                 # sigma^2 [paper]
    tx_power_dbw: 2                # p [paper] "2 dB", read as 2 dBW = 1.58 W per UE
    path_loss_irs: {intercept_db: 35.6, slope_db: 20}   # DS and AS links [paper]
    path_loss_ue: {intercept_db: 32.6, slope_db: 30}    # US, UD and UA links [paper]
    rician_k: {DS: 10, UA: 10, AS: 10}                  # [paper]
    extra_loss_db: {US: 0, UD: 0, DS: 0, UA: 0, AS: 0}  # [assumed] no blockage, as in the paper
    fading_coherence: short_interval   # [assumed] block fading, redrawn every short interval

  attacker:
    kind: dirs                     # dirs | active | none
    dirs_states:                   # [paper, after Huang et al.] 1-bit DIRS, state drawn per element per data slot
      - {phase_deg: 30, amplitude: 0.5}
      - {phase_deg: 120, amplitude: 0.8}
    active_position_m: [200, 200, 0]   # [paper, Fig. 4] the active jammer of the comparison
    active_power_w: 1.0            # [assumed] the paper gives no jamming power; 1 W

  airs:
    grid:                          # [paper] a 500 m square, altitude 100-400 m, 50 m steps: 11 x 11 x 7 = 847
      x_m: [-250, 250]             # [assumed] the square is centred between the AP and the UE area
      y_m: [-160, 340]
      z_m: [100, 400]
      step_m: 50
    initial_position_m: [0, 190, 100]  # [assumed] the grid point closest above the UE area

  task:
    workload_bits: [20000, 40000]  # L ~ U[20, 40] kbit per UE per short interval [paper]
    cycles_per_bit: 800            # epsilon [paper]
    f_local_hz: 4.0e9              # f_l [paper]
    f_server_hz: 8.0e10            # f_o [paper]
    kappa: 1.0e-28                 # [paper]
    t_max_s: 0.003                 # [assumed] half the 6 ms a 30 kbit task takes locally, so every UE must split its task
    r_min_bps: 1.333e7             # [assumed] L_max / T_max: the rate that offloads the largest task in time

  reward:
    lambda1: 1.0e-7                # [assumed] utility is ~5e6 bit/J, so lambda1 * U is O(1)
    lambda2: 1.0                   # [assumed] R_out lies in [-1, 0]

  clock:
    short_per_long: 10             # J [assumed] short intervals per AIRS placement
    long_per_episode: 10           # I [assumed] placements per episode

# The physics figures (airs_physics): Monte-Carlo settings and sweep points.
physics:
  realisations: 1000               # per point, as asked of Figs. 4-6
  phase_optimizer: zf_sum_rate     # [assumed] AIRS phases of Figs. 5-6: zf_sum_rate (zero-forcing sum rate) | channel_power (MM, the first round's)
  fig4:
    power_w: [4, 6, 8, 10, 12, 14, 16, 18, 20]              # [paper] 4-20 W
    active_jammer_positions_m: [[200, 200, 0], [20, 100, 0]] # [paper] (200, 200, 0); [assumed] a second, closer one
    dirs_elements: [512, 1024]                               # [paper]
  fig5:
    power_dbw: [-10, -8, -6, -4, -2, 0, 2, 4, 6, 8, 10]      # [assumed] around the paper's -2 dB point
    airs_elements: [72, 200]                                 # [paper] the two sizes it quotes
    gain_airs_elements: [16, 32, 64, 128, 256, 512, 1024]    # [assumed] sensitivity beyond the paper
    gain_blockage_db: [0, 10, 20, 30]                        # [assumed] extra loss on the UE-AP and UE-DIRS links
  fig6:
    xy_altitude_m: 100             # [assumed] the lowest allowed altitude
    yz_x_m: 0                      # [assumed] the plane through the AP and the UE area
    blockage_db: [0, 20]           # [paper] model, and [assumed] a blocked variant where the AIRS matters
  calibration:                     # airs_physics calibrate: the knobs fitted to the paper's reported points (experiments/calibrate.hpp)
    power_dbw: -2                  # [paper, Fig. 5] "P = -2 dB", read as dBW like p
    sinr_without_airs: 1.22410     # [paper, Fig. 5] 4.3933 / (1 + 2.5890)
    airs_elements: 72              # [paper, Fig. 5]
    sinr_with_airs: 4.3933         # [paper, Fig. 5]
    larger_airs_elements: 200      # [paper, Fig. 5]
    larger_airs_gain: 1.3961       # [paper, Fig. 5] +39.61 %; checked, not fitted
    dirs_growth_power_w: [4, 20]   # [paper, Fig. 4]
    dirs_elements: 1024            # [paper, Fig. 4]
    dirs_growth: 2.79              # [paper, Fig. 4]
    aj_growth: 4.56                # [paper, Fig. 4] active jammer at (200, 200, 0) m; checked, not fitted
    realisations: 400              # [assumed] per evaluation, common random numbers; halves are fitted too (stability)
    family_dirs_growth: [1.5, 2.0, 3.5, 4.5]   # [assumed] other Fig. 4 growths, to show the family of fits
    phase_optimizer: zf_sum_rate   # [assumed] the optimiser the paper's "optimised phases" are read as
