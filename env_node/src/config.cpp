#include "airs/env/config.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include <yaml-cpp/yaml.h>

#include "airs/config/launch_file.hpp"
#include "airs/config/limits.hpp"
#include "airs/config/yaml_reader.hpp"

namespace airs::env {

using config::YamlReader;
namespace limits = config::limits;

double dbm_to_w(double dbm) { return std::pow(10.0, (dbm - 30.0) / 10.0); }
double dbw_to_w(double dbw) { return std::pow(10.0, dbw / 10.0); }

namespace {

int grid_count(double lo, double hi, double step) {
  return static_cast<int>(std::floor((hi - lo) / step + 1e-9)) + 1;
}

template <typename T>
std::string str(const T& v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

std::string str(const Vec3& v) {
  std::ostringstream os;
  os << "[" << v.x() << ", " << v.y() << ", " << v.z() << "]";
  return os.str();
}

// Path of the section being finalised, for error messages.
thread_local std::string g_root = "scenario";

template <typename T>
[[noreturn]] void bad(const std::string& key, const std::string& reason, const T& value) {
  throw ConfigError(g_root + "." + key + ": " + reason + " (got " + str(value) + ")");
}

void broadcast(std::vector<double>& v, int k, double fallback, const std::string& key) {
  if (v.empty()) v.assign(static_cast<std::size_t>(k), fallback);
  if (v.size() == 1) v.assign(static_cast<std::size_t>(k), v[0]);
  if (v.size() != static_cast<std::size_t>(k)) {
    throw ConfigError(g_root + "." + key + ": expected one value or " + str(k) + " values (got " +
                      str(v.size()) + ")");
  }
}

}  // namespace

int AirsGrid::nx() const { return grid_count(x_min_m, x_max_m, step_m); }
int AirsGrid::ny() const { return grid_count(y_min_m, y_max_m, step_m); }
int AirsGrid::nz() const { return grid_count(z_min_m, z_max_m, step_m); }

Vec3 AirsGrid::position(int index) const {
  const int ix = index % nx();
  const int iy = (index / nx()) % ny();
  const int iz = index / (nx() * ny());
  return {x_min_m + ix * step_m, y_min_m + iy * step_m, z_min_m + iz * step_m};
}

bool AirsGrid::contains(const Vec3& p) const {
  constexpr double kTol = 1e-9;
  return p.x() >= x_min_m - kTol && p.x() <= x_max_m + kTol && p.y() >= y_min_m - kTol &&
         p.y() <= y_max_m + kTol && p.z() >= z_min_m - kTol && p.z() <= z_max_m + kTol;
}

int AirsGrid::nearest_index(const Vec3& p) const {
  auto idx = [this](double v, double lo, int n) {
    return std::clamp(static_cast<int>(std::lround((v - lo) / step_m)), 0, n - 1);
  };
  return (idx(p.z(), z_min_m, nz()) * ny() + idx(p.y(), y_min_m, ny())) * nx() + idx(p.x(), x_min_m, nx());
}

void ScenarioConfig::finalize(const std::string& path) {
  g_root = path;
  if (num_ues < 1 || num_ues > limits::kMaxUes) bad("sizes.ues", "must be in [1, " + str(limits::kMaxUes) + "]", num_ues);
  if (ap_antennas < num_ues) bad("sizes.ap_antennas", "zero-forcing needs at least as many AP antennas as UEs", ap_antennas);
  if (ap_antennas > limits::kMaxApAntennas) bad("sizes.ap_antennas", "must be <= " + str(limits::kMaxApAntennas), ap_antennas);
  if (airs_elements < 0 || airs_elements > limits::kMaxAirsElements) {
    bad("sizes.airs_elements", "must be in [0, " + str(limits::kMaxAirsElements) + "] (0 = no AIRS)", airs_elements);
  }
  if (dirs_elements <= 0 || dirs_elements > limits::kMaxDirsElements) {
    bad("sizes.dirs_elements", "must be in [1, " + str(limits::kMaxDirsElements) + "]", dirs_elements);
  }
  // The largest channel matrices: H_DS (N_D x M), H_UD (N_D x K), H_AS, H_UA.
  const std::int64_t widest = std::max(ap_antennas, num_ues);
  for (auto [n, key] : {std::pair{dirs_elements, "sizes.dirs_elements"}, std::pair{airs_elements, "sizes.airs_elements"}}) {
    if (n * widest > limits::kMaxChannelEntries) {
      bad(key, "a channel matrix of this many elements x max(ap_antennas, ues) = " + str(widest) + " exceeds " +
                   str(limits::kMaxChannelEntries) + " entries", n);
    }
  }
  if (!(wavelength_m > 0.0)) bad("arrays.wavelength_m", "must be > 0", wavelength_m);
  if (!(spacing_m > 0.0)) bad("arrays.spacing_m", "must be > 0", spacing_m);
  if (!(ue_area_side_m >= 0.0)) bad("geometry.ue_area_side_m", "must be >= 0", ue_area_side_m);
  if (!ue_positions.empty() && ue_positions.size() != static_cast<std::size_t>(num_ues)) {
    bad("geometry.ue_positions_m", "needs one position per UE (sizes.ues = " + str(num_ues) + ")",
        ue_positions.size());
  }
  if ((dirs_position - ap_position).norm() <= 0.0) bad("geometry.dirs_m", "must differ from the AP position", str(dirs_position));
  for (const Vec3& u : ue_positions) {
    if ((u - ap_position).norm() <= 0.0) bad("geometry.ue_positions_m", "a UE sits on the AP", str(u));
  }
  if (!(bandwidth_hz > 0.0)) bad("radio.bandwidth_hz", "must be > 0", bandwidth_hz);
  if (!(bandwidth_hz <= limits::kMaxBandwidthHz)) {
    bad("radio.bandwidth_hz", "must be <= " + str(limits::kMaxBandwidthHz) + " (every rate stays below the samples' limit)", bandwidth_hz);
  }
  if (!(noise_w > 0.0) || !std::isfinite(noise_w)) bad("radio.noise_dbm", "noise power must be a finite W > 0", noise_w);
  broadcast(tx_power_w, num_ues, dbw_to_w(2.0), "radio.tx_power_dbw");
  for (double p : tx_power_w) {
    if (!(p > 0.0) || !std::isfinite(p)) bad("radio.tx_power_dbw", "transmit power must be > 0 W", p);
  }
  for (auto [k, name] : {std::pair{rician_k_ds, "DS"}, std::pair{rician_k_ua, "UA"}, std::pair{rician_k_as, "AS"}}) {
    if (!(k >= 0.0)) bad(std::string("radio.rician_k.") + name, "must be >= 0", k);
  }
  for (auto [x, name] : {std::pair{extra_loss_us_db, "US"}, std::pair{extra_loss_ud_db, "UD"},
                         std::pair{extra_loss_ds_db, "DS"}, std::pair{extra_loss_ua_db, "UA"},
                         std::pair{extra_loss_as_db, "AS"}}) {
    if (!(x >= 0.0)) bad(std::string("radio.extra_loss_db.") + name, "an extra loss must be >= 0 dB", x);
  }
  if (dirs_states.empty()) {
    dirs_states = {{M_PI / 6.0, 0.5}, {2.0 * M_PI / 3.0, 0.8}};
  }
  for (const DirsState& s : dirs_states) {
    if (!(s.amplitude >= 0.0 && s.amplitude <= 1.0)) bad("attacker.dirs_states", "a passive element's amplitude must lie in [0, 1]", s.amplitude);
    if (!std::isfinite(s.phase_rad)) bad("attacker.dirs_states", "phase must be finite", s.phase_rad);
  }
  if (!(aj_power_w >= 0.0)) bad("attacker.active_power_w", "must be >= 0", aj_power_w);
  if ((aj_position - ap_position).norm() <= 0.0) bad("attacker.active_position_m", "must differ from the AP position", str(aj_position));

  if (!(grid.step_m > 0.0)) bad("airs.grid.step_m", "must be > 0", grid.step_m);
  if (!(grid.x_min_m <= grid.x_max_m)) bad("airs.grid.x_m", "min must not exceed max", grid.x_min_m);
  if (!(grid.y_min_m <= grid.y_max_m)) bad("airs.grid.y_m", "min must not exceed max", grid.y_min_m);
  if (!(grid.z_min_m <= grid.z_max_m)) bad("airs.grid.z_m", "min must not exceed max", grid.z_min_m);
  if (!(grid.z_min_m > 0.0)) bad("airs.grid.z_m", "an aerial IRS flies above the ground: altitude must be > 0", grid.z_min_m);
  {
    const auto count = [this](double lo, double hi) { return std::floor((hi - lo) / grid.step_m + 1e-9) + 1.0; };
    const double points = count(grid.x_min_m, grid.x_max_m) * count(grid.y_min_m, grid.y_max_m) * count(grid.z_min_m, grid.z_max_m);
    if (!(points <= static_cast<double>(limits::kMaxGridPoints))) {
      bad("airs.grid.step_m", "the grid would hold " + str(points) + " positions (at most " + str(limits::kMaxGridPoints) + ")",
          grid.step_m);
    }
  }
  if (!grid.contains(airs_initial_position)) {
    bad("airs.initial_position_m", "must lie inside the AIRS grid", str(airs_initial_position));
  }

  if (!(workload_min_bits > 0.0)) bad("task.workload_bits", "must be > 0", workload_min_bits);
  if (!(workload_min_bits <= workload_max_bits)) bad("task.workload_bits", "min must not exceed max", workload_max_bits);
  if (!(workload_max_bits <= limits::kMaxWorkloadBits)) {
    bad("task.workload_bits", "must be <= " + str(limits::kMaxWorkloadBits) + " bits (what every receiver accepts)", workload_max_bits);
  }
  if (!(cycles_per_bit > 0.0)) bad("task.cycles_per_bit", "must be > 0", cycles_per_bit);
  broadcast(f_local_hz, num_ues, 4e9, "task.f_local_hz");
  for (double f : f_local_hz) {
    if (!(f > 0.0)) bad("task.f_local_hz", "must be > 0", f);
  }
  if (!(f_server_hz > 0.0)) bad("task.f_server_hz", "must be > 0", f_server_hz);
  if (!(kappa > 0.0)) bad("task.kappa", "must be > 0 (local computing costs energy)", kappa);
  {
    // Every cost and utility of a step is a finite double: the local time and
    // energy of the largest task at the slowest and fastest UE, and the
    // utility L / E of the smallest.
    const auto [f_lo, f_hi] = std::minmax_element(f_local_hz.begin(), f_local_hz.end());
    const double t_hi = workload_max_bits * cycles_per_bit / *f_lo;
    const double e_hi = kappa * workload_max_bits * cycles_per_bit * *f_hi * *f_hi;
    const double e_lo = kappa * workload_min_bits * cycles_per_bit * *f_lo * *f_lo;
    if (!std::isfinite(t_hi)) bad("task.cycles_per_bit", "the local time of a task, L eps / f_l, overflows", cycles_per_bit);
    if (!std::isfinite(workload_max_bits * cycles_per_bit / f_server_hz)) {
      bad("task.f_server_hz", "the server time of a task, L eps / f_o, overflows", f_server_hz);
    }
    if (!std::isfinite(e_hi) || !(e_lo >= std::numeric_limits<double>::min())) {
      bad("task.kappa", "the local energy of a task, kappa L eps f_l^2 J, must be a finite double > 0", kappa);
    }
    if (!std::isfinite(lambda1 * workload_max_bits / e_lo)) {
      bad("reward.lambda1", "lambda1 times the utility L / E of a task computed locally overflows", lambda1);
    }
  }
  if (!(t_max_s > 0.0)) bad("task.t_max_s", "must be > 0", t_max_s);
  if (!(r_min_bps >= 0.0)) bad("task.r_min_bps", "must be >= 0", r_min_bps);
  if (!std::isfinite(lambda1)) bad("reward.lambda1", "must be finite", lambda1);
  if (!std::isfinite(lambda2)) bad("reward.lambda2", "must be finite", lambda2);
  if (short_per_long < 1 || short_per_long > limits::kMaxShortPerLong) {
    bad("clock.short_per_long", "must be in [1, " + str(limits::kMaxShortPerLong) + "]", short_per_long);
  }
  if (long_per_episode < 1 || long_per_episode > limits::kMaxLongPerEpisode) {
    bad("clock.long_per_episode", "must be in [1, " + str(limits::kMaxLongPerEpisode) + "]", long_per_episode);
  }
  if (static_cast<std::int64_t>(short_per_long) * long_per_episode > limits::kMaxStepsPerEpisode) {
    bad("clock.long_per_episode", "short_per_long x long_per_episode must be <= " + str(limits::kMaxStepsPerEpisode) + " steps",
        long_per_episode);
  }
}

namespace {

void read_range(YamlReader& r, const std::string& key, double& lo, double& hi) {
  std::vector<double> v{lo, hi};
  r.read(key, v);
  if (v.size() != 2) r.fail(key, "expected [min, max]");
  lo = v[0];
  hi = v[1];
}

}  // namespace

ScenarioConfig parse_scenario(const YAML::Node& node, const std::string& path) {
  ScenarioConfig c;
  YamlReader r(node, path);
  r.read("seed", c.seed);
  {
    YamlReader s = r.child("sizes");
    s.read("ues", c.num_ues);
    s.read("ap_antennas", c.ap_antennas);
    s.read("airs_elements", c.airs_elements);
    s.read("dirs_elements", c.dirs_elements);
    s.finish();
  }
  {
    YamlReader s = r.child("arrays");
    s.read("wavelength_m", c.wavelength_m);
    c.spacing_m = c.wavelength_m / 2.0;
    s.read("spacing_m", c.spacing_m);
    s.finish();
  }
  {
    YamlReader s = r.child("geometry");
    s.read("ap_m", c.ap_position);
    s.read("dirs_m", c.dirs_position);
    s.read("ue_area_center_m", c.ue_area_center);
    s.read("ue_area_side_m", c.ue_area_side_m);
    s.read("ue_positions_m", c.ue_positions);
    s.finish();
  }
  {
    YamlReader s = r.child("radio");
    s.read("bandwidth_hz", c.bandwidth_hz);
    double noise_dbm = -80.0;
    s.read("noise_dbm", noise_dbm);
    c.noise_w = dbm_to_w(noise_dbm);
    std::vector<double> p_dbw;
    s.read("tx_power_dbw", p_dbw);
    c.tx_power_w.clear();
    for (double p : p_dbw) c.tx_power_w.push_back(dbw_to_w(p));
    for (auto [key, law] : {std::pair{"path_loss_irs", &c.path_loss_irs}, std::pair{"path_loss_ue", &c.path_loss_ue}}) {
      YamlReader pl = s.child(key);
      pl.read("intercept_db", law->intercept_db);
      pl.read("slope_db", law->slope_db);
      pl.finish();
    }
    {
      YamlReader x = s.child("extra_loss_db");
      x.read("US", c.extra_loss_us_db);
      x.read("UD", c.extra_loss_ud_db);
      x.read("DS", c.extra_loss_ds_db);
      x.read("UA", c.extra_loss_ua_db);
      x.read("AS", c.extra_loss_as_db);
      x.finish();
    }
    {
      YamlReader k = s.child("rician_k");
      k.read("DS", c.rician_k_ds);
      k.read("UA", c.rician_k_ua);
      k.read("AS", c.rician_k_as);
      k.finish();
    }
    s.read_choice("fading_coherence", c.fading_coherence,
                  {{"short_interval", FadingCoherence::kShortInterval},
                   {"long_interval", FadingCoherence::kLongInterval},
                   {"episode", FadingCoherence::kEpisode}});
    s.finish();
  }
  {
    YamlReader s = r.child("attacker");
    s.read_choice("kind", c.jammer, {{"dirs", JammerKind::kDirs}, {"active", JammerKind::kActive}, {"none", JammerKind::kNone}});
    const YAML::Node states = s.raw("dirs_states");
    if (states.IsDefined() && !states.IsNull()) {
      if (!states.IsSequence() || states.size() == 0) s.fail("dirs_states", "expected a list of {phase_deg, amplitude}");
      for (std::size_t i = 0; i < states.size(); ++i) {
        YamlReader one(states[i], s.key_path("dirs_states") + "[" + std::to_string(i) + "]");
        double phase_deg = 0.0, amplitude = -1.0;
        one.read("phase_deg", phase_deg);
        one.read("amplitude", amplitude);
        if (!one.has("phase_deg") || !one.has("amplitude")) one.fail("amplitude", "each state needs phase_deg and amplitude");
        if (!(amplitude >= 0.0 && amplitude <= 1.0)) one.fail("amplitude", "a passive element's amplitude must lie in [0, 1]");
        one.finish();
        c.dirs_states.push_back({phase_deg * M_PI / 180.0, amplitude});
      }
    }
    s.read("active_position_m", c.aj_position);
    s.read("active_power_w", c.aj_power_w);
    s.finish();
  }
  {
    YamlReader s = r.child("airs");
    YamlReader g = s.child("grid");
    read_range(g, "x_m", c.grid.x_min_m, c.grid.x_max_m);
    read_range(g, "y_m", c.grid.y_min_m, c.grid.y_max_m);
    read_range(g, "z_m", c.grid.z_min_m, c.grid.z_max_m);
    g.read("step_m", c.grid.step_m);
    g.finish();
    s.read("initial_position_m", c.airs_initial_position);
    s.finish();
  }
  {
    YamlReader s = r.child("task");
    read_range(s, "workload_bits", c.workload_min_bits, c.workload_max_bits);
    s.read("cycles_per_bit", c.cycles_per_bit);
    s.read("f_local_hz", c.f_local_hz);
    s.read("f_server_hz", c.f_server_hz);
    s.read("kappa", c.kappa);
    s.read("t_max_s", c.t_max_s);
    s.read("r_min_bps", c.r_min_bps);
    s.finish();
  }
  {
    YamlReader s = r.child("reward");
    s.read("lambda1", c.lambda1);
    s.read("lambda2", c.lambda2);
    s.finish();
  }
  {
    YamlReader s = r.child("clock");
    s.read("short_per_long", c.short_per_long);
    s.read("long_per_episode", c.long_per_episode);
    s.finish();
  }
  r.finish();
  c.finalize(path);
  return c;
}

protocol::SampleSizes sample_sizes(const ScenarioConfig& c) {
  protocol::SampleSizes s;
  s.num_ues = static_cast<std::uint32_t>(c.num_ues);
  s.ap_antennas = static_cast<std::uint32_t>(c.ap_antennas);
  s.airs_elements = static_cast<std::uint32_t>(c.airs_elements);
  s.grid_size = c.grid.size();
  s.short_per_long = c.short_per_long;
  s.long_per_episode = c.long_per_episode;
  return s;
}

ScenarioConfig load_scenario_file(const std::string& file, const std::vector<std::string>& allowed_sections) {
  const YAML::Node root = config::resolve_launch_file(file);
  for (const auto& kv : root) {
    const std::string key = kv.first.Scalar();
    if (key != "scenario" && std::find(allowed_sections.begin(), allowed_sections.end(), key) == allowed_sections.end()) {
      throw ConfigError(file + ": " + key + ": unknown section");
    }
  }
  const YAML::Node scenario = config::child_or_null(root, "scenario");
  if (!scenario.IsMap()) throw ConfigError(file + ": scenario: missing section (give scenario: or scenario_from: FILE)");
  return parse_scenario(scenario);
}

}  // namespace airs::env
