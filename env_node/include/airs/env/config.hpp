// Scenario configuration: every parameter of the jammed-channel model.
//
// ScenarioConfig is a plain value with the paper's defaults (DESIGN §1.4). It is
// filled from the `scenario:` section of a launch YAML by parse_scenario(),
// which rejects unknown keys, wrong types and impossible values by throwing
// ConfigError with the offending key path and value. The struct is immutable
// once a Scenario has been built from it. No threads, no globals.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "airs/config/error.hpp"
#include "airs/config/sections.hpp"
#include "airs/protocol/sample_sizes.hpp"

namespace YAML {
class Node;
}

namespace airs::env {

using Vec3 = Eigen::Vector3d;

// A configuration value that cannot be used (airs/config/error.hpp).
using config::ConfigError;

// Path loss in dB: intercept_db + slope_db * log10(d / 1 m).
struct PathLossLaw {
  double intercept_db = 0.0;
  double slope_db = 0.0;
};

// One state of a DIRS element: reflection phase (rad) and amplitude (0..1).
struct DirsState {
  double phase_rad = 0.0;
  double amplitude = 0.0;
};

enum class JammerKind { kDirs, kActive, kNone };

// How long one small-scale fading draw lasts.
enum class FadingCoherence { kShortInterval, kLongInterval, kEpisode };

// The discrete set of AIRS hovering positions: a regular grid (metres).
struct AirsGrid {
  double x_min_m = -250.0, x_max_m = 250.0;
  double y_min_m = -160.0, y_max_m = 340.0;
  double z_min_m = 100.0, z_max_m = 400.0;
  double step_m = 50.0;
  int nx() const;
  int ny() const;
  int nz() const;
  int size() const { return nx() * ny() * nz(); }
  // Index = (iz * ny + iy) * nx + ix.
  Vec3 position(int index) const;
  // Nearest grid index to p; p must lie inside the grid's box.
  int nearest_index(const Vec3& p) const;
  bool contains(const Vec3& p) const;
};

struct ScenarioConfig {
  std::uint64_t seed = 1;

  // Sizes (paper §V).
  int num_ues = 3;           // K
  int ap_antennas = 12;      // M
  int airs_elements = 128;   // N_A; 0 means no AIRS
  int dirs_elements = 1024;  // N_D

  // Arrays (DESIGN §1.2).
  double wavelength_m = 0.05;
  double spacing_m = 0.025;

  // Geometry, metres.
  Vec3 ap_position{0.0, 0.0, 0.0};
  Vec3 dirs_position{0.0, 2.0, 0.0};
  Vec3 ue_area_center{0.0, 180.0, 0.0};
  double ue_area_side_m = 40.0;
  std::vector<Vec3> ue_positions;  // explicit; empty means uniform in the square

  // Radio.
  double bandwidth_hz = 2e6;
  double noise_w = 1e-11;               // -80 dBm
  std::vector<double> tx_power_w;       // per UE, W
  PathLossLaw path_loss_irs{35.6, 20.0};  // DS and AS links
  PathLossLaw path_loss_ue{32.6, 30.0};   // US, UD, UA links
  // Extra loss on top of the path-loss law per link, dB: blockage or
  // shadowing that the paper does not model (0 = the paper's model).
  double extra_loss_us_db = 0.0, extra_loss_ud_db = 0.0, extra_loss_ds_db = 0.0;
  double extra_loss_ua_db = 0.0, extra_loss_as_db = 0.0;
  double rician_k_ds = 10.0;
  double rician_k_ua = 10.0;
  double rician_k_as = 10.0;
  FadingCoherence fading_coherence = FadingCoherence::kShortInterval;

  // Attacker.
  JammerKind jammer = JammerKind::kDirs;
  std::vector<DirsState> dirs_states;   // equiprobable per element per data slot
  Vec3 aj_position{200.0, 200.0, 0.0};  // active jammer
  double aj_power_w = 1.0;

  // AIRS placement.
  AirsGrid grid;
  Vec3 airs_initial_position{0.0, 190.0, 100.0};

  // Tasks and computing (paper Table III).
  double workload_min_bits = 20e3;
  double workload_max_bits = 40e3;
  double cycles_per_bit = 800.0;
  std::vector<double> f_local_hz;  // per UE, cycles/s
  double f_server_hz = 8e10;
  double kappa = 1e-28;
  double t_max_s = 3e-3;
  double r_min_bps = 13.3e6;

  // Reward weights (paper eq. 17).
  double lambda1 = 1e-7;
  double lambda2 = 1.0;

  // Two-timescale clock.
  int short_per_long = 10;    // J
  int long_per_episode = 10;  // I

  // Fills per-UE vectors that were left empty and checks every invariant.
  // Throws ConfigError naming the key under `path`.
  void finalize(const std::string& path = "scenario");
};

// Parses a `scenario:` mapping. Unknown keys, wrong types and impossible
// values throw ConfigError("scenario.<path>: <reason> (got <value>)").
ScenarioConfig parse_scenario(const YAML::Node& node, const std::string& path = "scenario");

// The top-level sections of a launch file besides `scenario:`
// (airs/config/sections.hpp).
using config::kLaunchFileSections;

// The sizes every sample of a run of `c` carries (what receivers check,
// dds::expected_for). `c` as parse_scenario returns it (finalized).
protocol::SampleSizes sample_sizes(const ScenarioConfig& c);

// Loads a launch YAML file and parses its `scenario:` section, after the
// `scenario_from:` chain (airs/config/launch_file.hpp). The file's other
// top-level sections must be among `allowed_sections` (plus `scenario` and
// `scenario_from`); anything else is rejected.
ScenarioConfig load_scenario_file(const std::string& file,
                                  const std::vector<std::string>& allowed_sections);

// Decibel helpers.
double dbm_to_w(double dbm);
double dbw_to_w(double dbw);

}  // namespace airs::env
