#include "physics_config.hpp"

#include <cmath>
#include <string>

#include "airs/config/limits.hpp"
#include "airs/config/yaml_reader.hpp"

namespace airs::experiments {

namespace limits = airs::config::limits;
using airs::config::YamlReader;

namespace {

std::string str(long long v) { return std::to_string(v); }

// Each entry of an array-size list: an integer in [1, max].
void check_sizes(const YamlReader& r, const std::string& key, const std::vector<double>& v, int max) {
  for (double n : v) {
    if (!(n >= 1.0 && n <= max && n == std::floor(n))) r.fail(key, "each must be an integer in [1, " + str(max) + "]");
  }
}

// A list of figure points: not empty, at most kMaxFigurePoints.
template <typename T>
void check_points(const YamlReader& r, const std::string& key, const std::vector<T>& v) {
  if (v.empty() || v.size() > static_cast<std::size_t>(limits::kMaxFigurePoints)) {
    r.fail(key, "expected 1 to " + str(limits::kMaxFigurePoints) + " entries (got " + str(static_cast<long long>(v.size())) + ")");
  }
}

// A list of blockages: figure points, each >= 0 dB.
void check_blockages(const YamlReader& r, const std::string& key, const std::vector<double>& v) {
  check_points(r, key, v);
  for (double b : v) {
    if (!(b >= 0.0)) r.fail(key, "a blockage must be >= 0 dB");
  }
}

}  // namespace

CalibrationTargets parse_calibration(const YAML::Node& node, const std::string& path) {
  CalibrationTargets t;
  YamlReader r(node, path);
  r.read("power_dbw", t.power_dbw);
  r.read("sinr_without_airs", t.sinr_without_airs);
  r.read("airs_elements", t.airs_elements);
  r.read("sinr_with_airs", t.sinr_with_airs);
  r.read("larger_airs_elements", t.larger_airs_elements);
  r.read("larger_airs_gain", t.larger_airs_gain);
  std::vector<double> powers{t.power_lo_w, t.power_hi_w};
  r.read("dirs_growth_power_w", powers);
  r.read("dirs_elements", t.dirs_elements);
  r.read("dirs_growth", t.dirs_growth);
  r.read("aj_growth", t.aj_growth);
  r.read("realisations", t.realisations);
  r.read("family_dirs_growth", t.family_dirs_growth);
  std::string objective = airs::env::phase_objective_name(t.objective);
  r.read("phase_optimizer", objective);
  r.finish();
  t.objective = airs::env::parse_phase_objective(objective, r.key_path("phase_optimizer"));
  if (powers.size() != 2 || !(powers[0] > 0.0) || !(powers[1] > powers[0])) {
    r.fail("dirs_growth_power_w", "expected [low, high] powers in W with 0 < low < high");
  }
  t.power_lo_w = powers[0];
  t.power_hi_w = powers[1];
  const double ratio = t.power_hi_w / t.power_lo_w;
  if (!(t.sinr_without_airs > 0.0)) r.fail("sinr_without_airs", "must be > 0");
  if (!(t.sinr_with_airs > t.sinr_without_airs)) r.fail("sinr_with_airs", "must exceed sinr_without_airs");
  for (auto [key, n] : {std::pair{"airs_elements", t.airs_elements}, std::pair{"larger_airs_elements", t.larger_airs_elements}}) {
    if (n < 1 || n > limits::kMaxAirsElements) r.fail(key, "expected 1 to " + str(limits::kMaxAirsElements));
  }
  if (t.dirs_elements < 1 || t.dirs_elements > limits::kMaxDirsElements) {
    r.fail("dirs_elements", "expected 1 to " + str(limits::kMaxDirsElements));
  }
  if (!(t.dirs_growth > 1.0 && t.dirs_growth < ratio)) r.fail("dirs_growth", "must lie strictly between 1 and the power ratio");
  for (double g : t.family_dirs_growth) {
    if (!(g > 1.0 && g < ratio)) r.fail("family_dirs_growth", "each must lie strictly between 1 and the power ratio");
  }
  if (t.realisations < 4 || t.realisations > limits::kMaxRealisations) {
    r.fail("realisations", "expected 4 to " + str(limits::kMaxRealisations));
  }
  return t;
}

std::vector<long long> monte_carlo_widths(const PhysicsConfig& c, const airs::env::ScenarioConfig& base) {
  const auto n = [](const auto& v) { return static_cast<long long>(v.size()); };
  const long long fig4_variants = n(c.fig4_aj_positions) + n(c.fig4_dirs_elements) + 1;  // + no jammer
  const long long fig5_curves = 1 + 2 * n(c.fig5_airs_elements) + 1;  // no AIRS, two optimisers, random phases
  const airs::env::AirsGrid& g = base.grid;
  return {fig4_variants * n(c.fig4_power_w) + 1, fig5_curves * n(c.fig5_power_dbw),
          n(c.fig5_gain_blockage_db) * (n(c.fig5_gain_airs_elements) + 1), static_cast<long long>(g.nx()) * g.ny(),
          static_cast<long long>(g.ny()) * g.nz()};
}

PhysicsConfig parse_physics_config(const YAML::Node& section, const airs::env::ScenarioConfig& base) {
  PhysicsConfig c;
  c.section = section;
  YamlReader r(section, "physics");
  r.read("realisations", c.realisations);
  std::string optimizer = airs::env::phase_objective_name(c.phase_optimizer);
  r.read("phase_optimizer", optimizer);
  c.phase_optimizer = airs::env::parse_phase_objective(optimizer, r.key_path("phase_optimizer"));
  if (r.has("calibration")) c.calibration = parse_calibration(r.raw("calibration"), r.key_path("calibration"));
  // The arrays a figure builds: N x (M + K) complex LoS entries per scenario.
  const long long per_element = static_cast<long long>(base.ap_antennas) + base.num_ues;
  const auto check_arrays = [&](const YamlReader& f, const std::string& key, const std::vector<double>& sizes,
                                long long copies) {
    long long entries = 0;
    for (double s : sizes) entries += static_cast<long long>(s) * per_element * copies;
    if (entries > limits::kMaxFigureChannelEntries) {
      f.fail(key, "the figure's arrays would hold " + str(entries) + " channel entries (at most " +
                      str(limits::kMaxFigureChannelEntries) + " fit this machine)");
    }
  };
  {
    YamlReader f = r.child("fig4");
    f.read("power_w", c.fig4_power_w);
    f.read("active_jammer_positions_m", c.fig4_aj_positions);
    f.read("dirs_elements", c.fig4_dirs_elements);
    f.finish();
    check_points(f, "power_w", c.fig4_power_w);
    for (double p : c.fig4_power_w) {
      if (!(p > 0.0)) f.fail("power_w", "powers must be > 0 W");
    }
    check_points(f, "active_jammer_positions_m", c.fig4_aj_positions);
    check_points(f, "dirs_elements", c.fig4_dirs_elements);
    check_sizes(f, "dirs_elements", c.fig4_dirs_elements, limits::kMaxDirsElements);
    check_arrays(f, "dirs_elements", c.fig4_dirs_elements, 1);
  }
  {
    YamlReader f = r.child("fig5");
    f.read("power_dbw", c.fig5_power_dbw);
    f.read("airs_elements", c.fig5_airs_elements);
    f.read("gain_airs_elements", c.fig5_gain_airs_elements);
    f.read("gain_blockage_db", c.fig5_gain_blockage_db);
    f.finish();
    check_points(f, "power_dbw", c.fig5_power_dbw);
    for (const auto& [key, v] : {std::pair{"airs_elements", &c.fig5_airs_elements},
                                 std::pair{"gain_airs_elements", &c.fig5_gain_airs_elements}}) {
      check_points(f, key, *v);
      check_sizes(f, key, *v, limits::kMaxAirsElements);
    }
    check_blockages(f, "gain_blockage_db", c.fig5_gain_blockage_db);
    check_arrays(f, "airs_elements", c.fig5_airs_elements, 3);  // two optimisers and random phases
    check_arrays(f, "gain_airs_elements", c.fig5_gain_airs_elements, static_cast<long long>(c.fig5_gain_blockage_db.size()));
  }
  {
    YamlReader f = r.child("fig6");
    f.read("xy_altitude_m", c.fig6_xy_altitude_m);
    f.read("yz_x_m", c.fig6_yz_x_m);
    f.read("blockage_db", c.fig6_blockage_db);
    f.finish();
    check_blockages(f, "blockage_db", c.fig6_blockage_db);
  }
  r.finish();
  if (c.realisations < 2 || c.realisations > limits::kMaxRealisations) {
    r.fail("realisations", "expected 2 to " + str(limits::kMaxRealisations));
  }
  // realisations x points doubles per figure, held at once.
  static const char* const kFigure[] = {"fig4", "fig5 (SINR vs power)", "fig5 (AIRS gain)", "fig6 (x, y)", "fig6 (y, z)"};
  const std::vector<long long> widths = monte_carlo_widths(c, base);
  for (std::size_t i = 0; i < widths.size(); ++i) {
    const double bytes = static_cast<double>(c.realisations) * static_cast<double>(widths[i]) * sizeof(double);
    if (bytes > limits::kMaxMonteCarloBytes) {
      r.fail("realisations", std::string(kFigure[i]) + " would hold " + str(c.realisations) + " x " + str(widths[i]) +
                                 " values (" + str(static_cast<long long>(bytes / (1 << 20))) + " MB; at most " +
                                 str(static_cast<long long>(limits::kMaxMonteCarloBytes / (1 << 20))) + " MB)");
    }
  }
  return c;
}

}  // namespace airs::experiments
