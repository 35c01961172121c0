// The jammed-channel simulator: fixed model data (Scenario), changing state
// (State) and the functions that step one through the other, in the manner of
// MuJoCo's mj_step(const mjModel*, mjData*).
//
// A Scenario is built once from a ScenarioConfig and never changes: array
// geometry, UE placement, fixed path losses and the DIRS-AP LoS matrix. A
// State holds the two-timescale clock, the AIRS position, the channels and
// DIRS configuration of the current short interval and the previous rates.
// One short interval is:
//
//   begin_interval(sc, st);          // draw workload, fading, DIRS slot
//   evaluate(sc, st, action, out);   // pure: SINR, rates, costs, reward
//   advance(sc, st, out);            // remember rates, tick the clock
//
// and, on a long boundary (st.clock.short_index == 0) before begin_interval,
// set_airs_position(sc, st, p). Everything random is drawn from streams keyed
// by (seed, purpose, step index), so a State can be rebuilt at any step.
// A Scenario may be shared read-only between threads; a State may not.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "airs/env/config.hpp"
#include "airs/env/geometry.hpp"
#include "airs/env/offload.hpp"

namespace airs::env {

struct Clock {
  int episode = 0;
  int long_index = 0;   // i in [0, I)
  int short_index = 0;  // j in [0, J)
  // Global short-interval index ((episode * I + i) * J + j).
  std::uint64_t step_index(int short_per_long, int long_per_episode) const;
};

// Geometry of the AIRS at one position: LoS parts and large-scale gains.
struct AirsGeometry {
  Vec3 position{0.0, 0.0, 0.0};
  MatrixXc los_ua;               // N_A x K, unit modulus
  MatrixXc los_as;               // N_A x M, unit modulus, rank one
  Eigen::VectorXd path_loss_ua_db;  // K
  double path_loss_as_db = 0.0;
  Eigen::VectorXd sqrt_gain_ua;     // K, sqrt(10^(-PL/10))
};

struct Channels {
  MatrixXc h_us;  // M x K   UE -> AP, Rayleigh
  MatrixXc h_ud;  // N_D x K UE -> DIRS, Rayleigh
  MatrixXc h_ds;  // N_D x M DIRS -> AP, Rician
  MatrixXc h_ua;  // N_A x K UE -> AIRS, Rician
  MatrixXc h_as;  // N_A x M AIRS -> AP, Rician
  VectorXc h_aj;  // M       active jammer -> AP, Rayleigh
};

struct State {
  Clock clock;
  AirsGeometry airs;
  Channels ch;
  Eigen::VectorXi dirs_state;      // N_D, index into config.dirs_states
  VectorXc dirs_coeff;             // N_D, rho e^{j theta} of this data slot
  MatrixXc jam;                    // M x K, column k = h_D,k = H_DS^H Theta_D H_UD[:,k]
  Eigen::VectorXd workload_bits;   // K, L_k of this interval
  Eigen::VectorXd prev_rate_bps;   // K, R_k of the previous interval (0 at start)
};

struct ShortAction {
  Eigen::VectorXd offload_ratio;  // K, each in [0, 1]
  Eigen::VectorXd airs_phase;     // N_A, radians
};

struct Outcome {
  MatrixXc g;  // M x K effective legitimate channel G
  MatrixXc w;  // M x K ZF combiner
  Eigen::VectorXd sinr, rate_bps, t_local_s, t_offload_s, latency_s, energy_local_j,
      energy_offload_j, energy_j, penalty, utility, r_out;
  double reward = 0.0;  // sum_k lambda1 U_k + lambda2 R_out,k
};

class Scenario {
 public:
  explicit Scenario(ScenarioConfig config);

  const ScenarioConfig& config() const { return config_; }
  int num_ues() const { return config_.num_ues; }
  int ap_antennas() const { return config_.ap_antennas; }
  int airs_elements() const { return config_.airs_elements; }
  int dirs_elements() const { return config_.dirs_elements; }

  const std::vector<Vec3>& ue_positions() const { return ue_positions_; }
  const Eigen::MatrixX3d& ap_antenna_positions() const { return ap_antennas_; }
  const Eigen::MatrixX3d& dirs_element_positions() const { return dirs_elements_; }
  const MatrixXc& los_ds() const { return los_ds_; }
  const Eigen::VectorXd& path_loss_us_db() const { return pl_us_db_; }
  const Eigen::VectorXd& path_loss_ud_db() const { return pl_ud_db_; }
  double path_loss_ds_db() const { return pl_ds_db_; }
  double path_loss_aj_db() const { return pl_aj_db_; }
  const Eigen::VectorXd& tx_power_w() const { return tx_power_w_; }
  const Eigen::VectorXd& sqrt_gain_us() const { return sqrt_gain_us_; }
  const Eigen::VectorXd& sqrt_gain_ud() const { return sqrt_gain_ud_; }
  // rho e^{j theta} of each DIRS state.
  const VectorXc& dirs_coefficients() const { return dirs_coeff_; }
  TaskParams task(int k) const;

  AirsGeometry airs_geometry(const Vec3& position) const;

  // Episode 0, step 0, AIRS at config.airs_initial_position, nothing drawn yet.
  State initial_state() const;

 private:
  ScenarioConfig config_;
  std::vector<Vec3> ue_positions_;
  Eigen::MatrixX3d ap_antennas_;
  Eigen::MatrixX3d dirs_elements_;
  MatrixXc los_ds_;
  Eigen::VectorXd pl_us_db_, pl_ud_db_;
  double pl_ds_db_ = 0.0;
  double pl_aj_db_ = 0.0;
  Eigen::VectorXd tx_power_w_;
  Eigen::VectorXd sqrt_gain_us_, sqrt_gain_ud_;
  VectorXc dirs_coeff_;
};

// Moves the AIRS (a long-timescale action). The position must lie in the grid.
void set_airs_position(const Scenario& sc, State& st, const Vec3& position);

// Draws the workload, small-scale fading and the DIRS data-slot configuration
// of the interval at st.clock, and the resulting jamming channels.
void begin_interval(const Scenario& sc, State& st);

// Redraws only H_UA and H_AS of the current interval for the current AIRS
// position (same streams as begin_interval). Lets an experiment move the
// AIRS within one realisation without redrawing the other links.
void draw_airs_channels(const Scenario& sc, State& st);

// Which fading draw the clock points at (the step, long interval or episode
// index, per config.fading_coherence).
std::uint64_t fading_counter(const ScenarioConfig& cfg, const Clock& clock);

// Effective channels, ZF combiner, SINR, rates, costs and reward of `action`
// in the current interval. Does not change the state. Actions must already be
// valid (sizes and ranges); see validate_short_action().
void evaluate(const Scenario& sc, const State& st, const ShortAction& action, Outcome& out);

// Remembers the rates and moves the clock one short interval on.
void advance(const Scenario& sc, State& st, const Outcome& out);

// Returns an empty string if `action` fits the scenario, else the reason.
std::string validate_short_action(const Scenario& sc, const ShortAction& action);

// G = H_US + H_AS^H Theta_A H_UA for given phases (M x K).
void effective_channel(const State& st, const Eigen::VectorXd& airs_phase, MatrixXc& g);

}  // namespace airs::env
