// The `physics:` section of a launch file: what `airs_physics` computes for
// the figures that need no learning (Figs. 4-6) and the paper's points that
// `airs_physics calibrate` fits (physics.calibration). Parsed here, apart
// from the figures' code, so that airs_launch checks the section before any
// node starts and airs_physics reads it the same way.
//
// Strict like every section (config/yaml_reader.hpp): an unknown, duplicate
// or null key, a wrong type or a value out of range is a ConfigError naming
// its key path (`physics.fig4.dirs_elements: ...`). Sizes are bounded by the
// project's table of limits (config/limits.hpp), and each figure's
// Monte-Carlo matrix (realisations x points) by limits::kMaxMonteCarloBytes.
// Plain values and pure functions; thread-compatible.
#pragma once

#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "airs/env/config.hpp"
#include "airs/env/optimizer.hpp"

namespace airs::experiments {

// The paper's points and how they are evaluated (physics.calibration).
struct CalibrationTargets {
  double power_dbw = -2.0;                    // [paper, Fig. 5] P = -2 dB, read as dBW
  double sinr_without_airs = 4.3933 / 3.589;  // [paper, Fig. 5] 4.3933 is 258.90 % above it
  int airs_elements = 72;                     // [paper, Fig. 5]
  double sinr_with_airs = 4.3933;             // [paper, Fig. 5]
  int larger_airs_elements = 200;             // [paper, Fig. 5]
  double larger_airs_gain = 1.3961;           // [paper, Fig. 5] +39.61 % (checked, not fitted)
  double power_lo_w = 4.0, power_hi_w = 20.0; // [paper, Fig. 4]
  int dirs_elements = 1024;                   // [paper, Fig. 4]
  double dirs_growth = 2.79;                  // [paper, Fig. 4]
  double aj_growth = 4.56;                    // [paper, Fig. 4] (checked, not fitted)
  int realisations = 400;                     // per evaluation, the same draws everywhere
  std::vector<double> family_dirs_growth{1.5, 2.0, 3.5, 4.5};  // other Fig. 4 growths for the family table
  airs::env::PhaseObjective objective = airs::env::PhaseObjective::kZfSumRate;
};

// Reads physics.calibration (every key optional; `path` names it in errors).
// Throws config::ConfigError.
CalibrationTargets parse_calibration(const YAML::Node& node, const std::string& path);

// The figures' settings (physics:), defaults as in launch/paper.yaml.
struct PhysicsConfig {
  int realisations = 1000;  // per point
  std::vector<double> fig4_power_w{4, 6, 8, 10, 12, 14, 16, 18, 20};                       // W
  std::vector<airs::env::Vec3> fig4_aj_positions{{200, 200, 0}, {20, 100, 0}};            // metres
  std::vector<double> fig4_dirs_elements{512, 1024};                                      // N_D
  std::vector<double> fig5_power_dbw{-10, -8, -6, -4, -2, 0, 2, 4, 6, 8, 10};             // dBW
  std::vector<double> fig5_airs_elements{72, 200};                                        // N_A
  std::vector<double> fig5_gain_airs_elements{16, 32, 64, 128, 256, 512, 1024};          // N_A
  std::vector<double> fig5_gain_blockage_db{0, 10, 20, 30};                               // dB
  double fig6_xy_altitude_m = 100.0;  // the (x, y) plane's altitude (nearest grid plane)
  double fig6_yz_x_m = 0.0;           // the (y, z) plane's x (nearest grid plane)
  std::vector<double> fig6_blockage_db{0, 20};                                            // dB
  airs::env::PhaseObjective phase_optimizer = airs::env::PhaseObjective::kZfSumRate;      // Figs. 5-6
  CalibrationTargets calibration;
  YAML::Node section;  // the physics: mapping as read (copied into a calibrated file)
};

// Reads `section` (the launch file's physics: mapping; null gives the
// defaults) against the scenario the figures vary (`base`: its AP antennas
// and UEs bound the array sizes, its AIRS grid the Fig. 6 planes). Throws
// config::ConfigError naming physics.<key>.
PhysicsConfig parse_physics_config(const YAML::Node& section, const airs::env::ScenarioConfig& base);

// The width of each figure's Monte-Carlo matrix (one column per point), in
// the order fig4, fig5 SINR vs power, fig5 AIRS gain, fig6 (x, y), fig6 (y, z).
std::vector<long long> monte_carlo_widths(const PhysicsConfig& c, const airs::env::ScenarioConfig& base);

}  // namespace airs::experiments
