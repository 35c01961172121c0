// The physics: section's parser (experiments/physics_config.hpp), which
// airs_physics and airs_launch share: launch/paper.yaml's section, the
// defaults, and one table of bad sections with the key path each error must
// name. No process is started.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include <yaml-cpp/yaml.h>

#include "airs/config/error.hpp"
#include "airs/config/launch_file.hpp"
#include "airs/env/config.hpp"
#include "physics_config.hpp"

namespace {

namespace fs = std::filesystem;
using airs::experiments::parse_physics_config;
using airs::experiments::PhysicsConfig;

fs::path paper_yaml() {
  const char* s = std::getenv("AIRS_SOURCE_DIR");
  return fs::path(s != nullptr ? s : AIRS_SOURCE_DIR_DEFAULT) / "launch" / "paper.yaml";
}

airs::env::ScenarioConfig paper_scenario() {
  return airs::env::load_scenario_file(paper_yaml().string(), airs::env::kLaunchFileSections);
}

// n copies of `value` as a YAML flow list.
std::string list_of(int n, const std::string& value) {
  std::string s = "[";
  for (int i = 0; i < n; ++i) s += (i ? ", " : "") + value;
  return s + "]";
}

TEST(PhysicsConfig, PaperSectionAndDefaults) {
  const airs::env::ScenarioConfig base = paper_scenario();
  const YAML::Node root = airs::config::resolve_launch_file(paper_yaml());
  const PhysicsConfig p = parse_physics_config(root["physics"], base);
  EXPECT_EQ(p.realisations, 1000);
  EXPECT_EQ(p.fig4_power_w.size(), 9u);
  EXPECT_EQ(p.fig4_aj_positions.size(), 2u);
  EXPECT_DOUBLE_EQ(p.fig4_aj_positions[0].x(), 200.0);
  EXPECT_EQ(p.fig5_gain_airs_elements.back(), 1024.0);
  EXPECT_EQ(p.calibration.realisations, 400);
  EXPECT_DOUBLE_EQ(p.calibration.dirs_growth, 2.79);
  // An absent section gives the defaults, which are the paper file's values.
  const PhysicsConfig d = parse_physics_config(YAML::Node(), base);
  EXPECT_EQ(d.realisations, p.realisations);
  EXPECT_EQ(d.fig4_power_w, p.fig4_power_w);
  EXPECT_EQ(d.fig4_dirs_elements, p.fig4_dirs_elements);
  EXPECT_EQ(d.fig5_power_dbw, p.fig5_power_dbw);
  EXPECT_EQ(d.fig5_airs_elements, p.fig5_airs_elements);
  EXPECT_EQ(d.fig5_gain_airs_elements, p.fig5_gain_airs_elements);
  EXPECT_EQ(d.fig5_gain_blockage_db, p.fig5_gain_blockage_db);
  EXPECT_EQ(d.fig6_blockage_db, p.fig6_blockage_db);
  EXPECT_EQ(d.phase_optimizer, p.phase_optimizer);
  // The Monte-Carlo widths airs_physics allocates: fig4 (2 AJ + 2 DIRS + none) x 9 powers + 1, fig5 (1 + 2 x 2 + 1)
  // x 11, fig5 gain 4 x (7 + 1), and the two planes of the 11 x 11 x 7 grid.
  EXPECT_EQ(airs::experiments::monte_carlo_widths(p, base), (std::vector<long long>{46, 66, 32, 121, 77}));
}

struct BadPhysics {
  const char* name;
  std::string section;   // the physics: mapping
  const char* key_path;  // the error names it
  const char* also = "";
};

void PrintTo(const BadPhysics& c, std::ostream* os) { *os << c.name << ": " << c.section; }

class PhysicsTable : public ::testing::TestWithParam<BadPhysics> {};

TEST_P(PhysicsTable, ABadValueIsRefusedNamingTheKey) {
  const BadPhysics& bc = GetParam();
  const airs::env::ScenarioConfig base = paper_scenario();
  try {
    parse_physics_config(YAML::Load(bc.section), base);
    FAIL() << "no ConfigError for " << bc.section;
  } catch (const airs::config::ConfigError& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.rfind(bc.key_path, 0), 0u) << "message: " << what;
    EXPECT_NE(what.find(bc.also), std::string::npos) << "message: " << what;
    EXPECT_EQ(what.find("bad conversion"), std::string::npos) << "a yaml-cpp message leaked: " << what;
  }
}

INSTANTIATE_TEST_SUITE_P(
    EveryKey, PhysicsTable,
    ::testing::Values(
        BadPhysics{"NotAMapping", "[1, 2]", "physics", "mapping"},
        BadPhysics{"UnknownKey", "{realisation: 10}", "physics.realisation", "unknown key"},
        BadPhysics{"UnknownFigureKey", "{fig4: {powers: [1]}}", "physics.fig4.powers", "unknown key"},
        BadPhysics{"NullKey", "{realisations: ~}", "physics.realisations", "null"},
        BadPhysics{"DuplicateKey", "{realisations: 10, realisations: 20}", "physics.realisations", "given twice"},
        BadPhysics{"StringForNumber", "{fig6: {xy_altitude_m: high}}", "physics.fig6.xy_altitude_m"},
        BadPhysics{"TooFewRealisations", "{realisations: 1}", "physics.realisations", "2 to 100000"},
        BadPhysics{"TooManyRealisations", "{realisations: 1000000000}", "physics.realisations", "2 to 100000"},
        BadPhysics{"BadOptimizer", "{phase_optimizer: mm}", "physics.phase_optimizer"},
        BadPhysics{"ZeroPower", "{fig4: {power_w: [4, 0]}}", "physics.fig4.power_w", "> 0 W"},
        BadPhysics{"NoPowers", "{fig4: {power_w: []}}", "physics.fig4.power_w", "non-empty"},
        BadPhysics{"TooManyPowers", "{fig5: {power_dbw: " + list_of(65, "0") + "}}", "physics.fig5.power_dbw",
                   "1 to 64 entries"},
        BadPhysics{"NoJammerPositions", "{fig4: {active_jammer_positions_m: []}}", "physics.fig4.active_jammer_positions_m"},
        BadPhysics{"BadJammerPosition", "{fig4: {active_jammer_positions_m: [[1, 2]]}}",
                   "physics.fig4.active_jammer_positions_m[0]"},
        BadPhysics{"FractionalDirs", "{fig4: {dirs_elements: [512.5]}}", "physics.fig4.dirs_elements", "integer"},
        BadPhysics{"HugeDirs", "{fig4: {dirs_elements: [1e8]}}", "physics.fig4.dirs_elements", "[1, 1048576]"},
        BadPhysics{"ZeroAirs", "{fig5: {airs_elements: [0]}}", "physics.fig5.airs_elements", "[1, 65536]"},
        BadPhysics{"HugeGainAirs", "{fig5: {gain_airs_elements: [1e9]}}", "physics.fig5.gain_airs_elements", "[1, 65536]"},
        BadPhysics{"TooManyArrays", "{fig5: {gain_airs_elements: " + list_of(40, "65536") + "}}",
                   "physics.fig5.gain_airs_elements", "channel entries"},
        BadPhysics{"NegativeBlockage", "{fig6: {blockage_db: [0, -3]}}", "physics.fig6.blockage_db", ">= 0 dB"},
        BadPhysics{"NegativeGainBlockage", "{fig5: {gain_blockage_db: [-1]}}", "physics.fig5.gain_blockage_db", ">= 0 dB"},
        BadPhysics{"MonteCarloTooBig",
                   "{realisations: 100000, fig5: {gain_blockage_db: " + list_of(30, "0") + ", gain_airs_elements: " +
                       list_of(30, "16") + "}}",
                   "physics.realisations", "fig5 (AIRS gain)"},
        BadPhysics{"CalibrationRealisations", "{calibration: {realisations: 1}}", "physics.calibration.realisations", "4 to"},
        BadPhysics{"CalibrationHugeAirs", "{calibration: {airs_elements: 100000}}", "physics.calibration.airs_elements",
                   "1 to 65536"},
        BadPhysics{"CalibrationUnknownKey", "{calibration: {sinr: 1}}", "physics.calibration.sinr", "unknown key"}),
    [](const ::testing::TestParamInfo<BadPhysics>& info) { return std::string(info.param.name); });

}  // namespace
