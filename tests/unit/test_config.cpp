// Scenario configuration: the paper launch file, defaults, and one check per
// class of bad input (config.hpp, yaml_reader.hpp; STYLE "Errors" and
// "Configuration"): every error is a ConfigError whose message names the full
// key path.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <ostream>
#include <string>
#include <type_traits>
#include <vector>

#include <unistd.h>

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include "airs/env/config.hpp"
#include "airs/env/yaml_reader.hpp"

namespace airs::env {
namespace {

static_assert(std::is_base_of_v<std::runtime_error, ConfigError>);

std::string source_dir() {
  if (const char* s = std::getenv("AIRS_SOURCE_DIR")) return s;
  return AIRS_SOURCE_DIR_DEFAULT;
}

std::string paper_yaml() { return source_dir() + "/launch/paper.yaml"; }

// A temporary directory removed at the end of the test.
class TempDir {
 public:
  TempDir() {
    std::string tmpl = ::testing::TempDir() + "airs_config_XXXXXX";
    char* p = mkdtemp(tmpl.data());
    if (p == nullptr) throw std::runtime_error("mkdtemp failed");
    path_ = p;
  }
  ~TempDir() {
    for (const std::string& f : files_) std::remove(f.c_str());
    rmdir(path_.c_str());
  }
  std::string write(const std::string& name, const std::string& text) {
    const std::string f = path_ + "/" + name;
    std::ofstream(f) << text;
    files_.push_back(f);
    return f;
  }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  std::vector<std::string> files_;
};

// The launch file holds one section per node; allow whichever others it has.
std::vector<std::string> other_sections(const std::string& file) {
  std::vector<std::string> v;
  for (const auto& kv : YAML::LoadFile(file)) {
    const std::string key = kv.first.as<std::string>();
    if (key != "scenario") v.push_back(key);
  }
  return v;
}

TEST(Config, PaperYamlParses) {
  const ScenarioConfig c = load_scenario_file(paper_yaml(), other_sections(paper_yaml()));
  EXPECT_EQ(c.num_ues, 3);
  EXPECT_EQ(c.ap_antennas, 12);
  EXPECT_EQ(c.airs_elements, 128);
  EXPECT_EQ(c.dirs_elements, 1024);
  EXPECT_EQ(c.grid.size(), 847);
  EXPECT_EQ(c.seed, 1U);
  EXPECT_EQ(c.jammer, JammerKind::kDirs);
  EXPECT_EQ(c.fading_coherence, FadingCoherence::kShortInterval);
  EXPECT_DOUBLE_EQ(c.bandwidth_hz, 2e6);
  EXPECT_NEAR(c.noise_w, 1e-11, 1e-24);  // -80 dBm
  ASSERT_EQ(c.tx_power_w.size(), 3U);
  for (double p : c.tx_power_w) EXPECT_NEAR(p, std::pow(10.0, 0.2), 1e-12);  // 2 dBW
  ASSERT_EQ(c.f_local_hz.size(), 3U);
  for (double f : c.f_local_hz) EXPECT_DOUBLE_EQ(f, 4e9);
  ASSERT_EQ(c.dirs_states.size(), 2U);
  EXPECT_NEAR(c.dirs_states[0].phase_rad, M_PI / 6.0, 1e-15);
  EXPECT_DOUBLE_EQ(c.dirs_states[0].amplitude, 0.5);
  EXPECT_NEAR(c.dirs_states[1].phase_rad, 2.0 * M_PI / 3.0, 1e-15);
  EXPECT_DOUBLE_EQ(c.dirs_states[1].amplitude, 0.8);
  EXPECT_DOUBLE_EQ(c.wavelength_m, 0.05);
  EXPECT_DOUBLE_EQ(c.spacing_m, 0.025);
  EXPECT_DOUBLE_EQ(c.path_loss_irs.intercept_db, 35.6);
  EXPECT_DOUBLE_EQ(c.path_loss_ue.slope_db, 30.0);
  EXPECT_DOUBLE_EQ(c.rician_k_as, 10.0);
  EXPECT_DOUBLE_EQ(c.t_max_s, 3e-3);
  EXPECT_DOUBLE_EQ(c.workload_min_bits, 20000.0);
  EXPECT_DOUBLE_EQ(c.workload_max_bits, 40000.0);
  EXPECT_EQ(c.airs_initial_position, Vec3(0.0, 190.0, 100.0));
  EXPECT_EQ(c.short_per_long, 10);
  EXPECT_EQ(c.long_per_episode, 10);
}

TEST(Config, EmptyMappingGivesFinalizedDefaults) {
  const ScenarioConfig c = parse_scenario(YAML::Load("{}"));
  EXPECT_EQ(c.num_ues, 3);
  ASSERT_EQ(c.tx_power_w.size(), 3U);
  EXPECT_NEAR(c.tx_power_w[0], std::pow(10.0, 0.2), 1e-12);
  ASSERT_EQ(c.dirs_states.size(), 2U);
  EXPECT_NEAR(c.noise_w, 1e-11, 1e-24);
  // Spacing follows the wavelength unless given.
  const ScenarioConfig d = parse_scenario(YAML::Load("arrays: {wavelength_m: 0.1}"));
  EXPECT_DOUBLE_EQ(d.spacing_m, 0.05);
  // Per-UE lists are broadcast from one value, or taken as given.
  const ScenarioConfig e = parse_scenario(YAML::Load("radio: {tx_power_dbw: [0, 10, 20]}"));
  EXPECT_NEAR(e.tx_power_w[0], 1.0, 1e-15);
  EXPECT_NEAR(e.tx_power_w[1], 10.0, 1e-13);
  EXPECT_NEAR(e.tx_power_w[2], 100.0, 1e-12);
}

TEST(Config, ParsesDirsStatesInDegreesAndExplicitUes) {
  const ScenarioConfig c = parse_scenario(YAML::Load(R"(
sizes: {ues: 2, ap_antennas: 4}
attacker: {kind: none, dirs_states: [{phase_deg: 90, amplitude: 0.0}, {phase_deg: 180, amplitude: 1.0}, {phase_deg: 45, amplitude: 0.3}]}
geometry: {ue_positions_m: [[1, 150, 0], [-3, 170, 2]]}
)"));
  EXPECT_EQ(c.jammer, JammerKind::kNone);
  ASSERT_EQ(c.dirs_states.size(), 3U);
  EXPECT_NEAR(c.dirs_states[0].phase_rad, M_PI / 2.0, 1e-15);
  EXPECT_NEAR(c.dirs_states[1].phase_rad, M_PI, 1e-15);
  EXPECT_NEAR(c.dirs_states[2].amplitude, 0.3, 1e-15);
  ASSERT_EQ(c.ue_positions.size(), 2U);
  EXPECT_EQ(c.ue_positions[1], Vec3(-3.0, 170.0, 2.0));
}

struct BadCase {
  const char* name;
  const char* yaml;
  const char* key_path;     // must appear in what()
  const char* also = "";    // optional second fragment (reason or value)
};

void PrintTo(const BadCase& c, std::ostream* os) { *os << c.name << ": " << c.yaml; }

class ConfigErrorCase : public ::testing::TestWithParam<BadCase> {};

TEST_P(ConfigErrorCase, ThrowsNamingTheKey) {
  const BadCase& bc = GetParam();
  try {
    parse_scenario(YAML::Load(bc.yaml));
    FAIL() << "no ConfigError for: " << bc.yaml;
  } catch (const ConfigError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(bc.key_path), std::string::npos) << "message: " << what;
    EXPECT_NE(what.find(bc.also), std::string::npos) << "message: " << what;
  }
}

INSTANTIATE_TEST_SUITE_P(
    AllClasses, ConfigErrorCase,
    ::testing::Values(
        // Unknown keys, at the top and nested.
        BadCase{"UnknownTopKey", "sizes: {ues: 3}\nfoo: 1", "scenario.foo", "unknown key"},
        BadCase{"UnknownNestedKeyTypo", "radio: {bandwith_hz: 2.0e6}", "scenario.radio.bandwith_hz", "unknown key"},
        BadCase{"UnknownDeepKey", "airs: {grid: {stepm: 50}}", "scenario.airs.grid.stepm", "unknown key"},
        BadCase{"UnknownKeyInDirsState", "attacker: {dirs_states: [{phase_deg: 0, amplitude: 0.5, bits: 1}]}",
                "scenario.attacker.dirs_states[0].bits", "unknown key"},
        // Wrong types.
        BadCase{"StringForInteger", "sizes: {dirs_elements: many}", "scenario.sizes.dirs_elements", "'many'"},
        BadCase{"FractionForInteger", "sizes: {ues: 2.5}", "scenario.sizes.ues", "integer"},
        BadCase{"StringForNumber", "radio: {bandwidth_hz: wide}", "scenario.radio.bandwidth_hz", "number"},
        BadCase{"ListForScalar", "radio: {bandwidth_hz: [1, 2]}", "scenario.radio.bandwidth_hz", "number"},
        BadCase{"MapForScalar", "task: {t_max_s: {value: 1}}", "scenario.task.t_max_s", "number"},
        BadCase{"ScalarForSection", "sizes: 3", "scenario.sizes", "mapping"},
        BadCase{"NegativeSeed", "seed: -1", "scenario.seed", "non-negative"},
        BadCase{"ShortVector", "geometry: {dirs_m: [0, 2]}", "scenario.geometry.dirs_m", "[x, y, z]"},
        BadCase{"ScalarRange", "task: {workload_bits: 30000}", "scenario.task.workload_bits", "[min, max]"},
        BadCase{"InfiniteNumber", "task: {f_server_hz: .inf}", "scenario.task.f_server_hz", "finite"},
        // Impossible values.
        BadCase{"ZeroDirsElements", "sizes: {dirs_elements: 0}", "scenario.sizes.dirs_elements", "got 0"},
        BadCase{"NegativeDirsElements", "sizes: {dirs_elements: -16}", "scenario.sizes.dirs_elements", "got -16"},
        BadCase{"NoUes", "sizes: {ues: 0}", "scenario.sizes.ues", "got 0"},
        BadCase{"FewerAntennasThanUes", "sizes: {ues: 4, ap_antennas: 3}", "scenario.sizes.ap_antennas", "got 3"},
        BadCase{"AirsTooHigh", "airs: {initial_position_m: [0, 190, 450]}", "scenario.airs.initial_position_m", "450"},
        BadCase{"AirsTooLow", "airs: {initial_position_m: [0, 190, 50]}", "scenario.airs.initial_position_m", "grid"},
        BadCase{"ZeroDeadline", "task: {t_max_s: 0}", "scenario.task.t_max_s", "> 0"},
        BadCase{"NegativeDeadline", "task: {t_max_s: -0.003}", "scenario.task.t_max_s", "> 0"},
        BadCase{"DirsAmplitudeAboveOne", "attacker: {dirs_states: [{phase_deg: 30, amplitude: 1.2}]}",
                "scenario.attacker.dirs_states[0].amplitude", "1.2"},
        BadCase{"DirsStateMissingAmplitude", "attacker: {dirs_states: [{phase_deg: 30}]}",
                "scenario.attacker.dirs_states[0].amplitude"},
        BadCase{"EmptyDirsStates", "attacker: {dirs_states: []}", "scenario.attacker.dirs_states"},
        BadCase{"NegativeBandwidth", "radio: {bandwidth_hz: -2.0e6}", "scenario.radio.bandwidth_hz", "> 0"},
        BadCase{"GridMinAboveMax", "airs: {grid: {x_m: [250, -250]}}", "scenario.airs.grid.x_m", "min"},
        BadCase{"GridZMinAboveMax", "airs: {grid: {z_m: [400, 100]}}", "scenario.airs.grid.z_m", "min"},
        BadCase{"GridZeroStep", "airs: {grid: {step_m: 0}}", "scenario.airs.grid.step_m"},
        BadCase{"WorkloadMinAboveMax", "task: {workload_bits: [40000, 20000]}", "scenario.task.workload_bits", "min"},
        BadCase{"WrongNumberOfPowers", "radio: {tx_power_dbw: [2, 2]}", "scenario.radio.tx_power_dbw", "3 values"},
        // An explicit empty list is a wrong number of per-UE values too, not "use the default".
        BadCase{"EmptyPowerList", "radio: {tx_power_dbw: []}", "scenario.radio.tx_power_dbw"},
        BadCase{"EmptyCpuFrequencyList", "task: {f_local_hz: []}", "scenario.task.f_local_hz"},
        BadCase{"WrongNumberOfCpuFrequencies", "task: {f_local_hz: [4e9, 4e9, 4e9, 4e9]}", "scenario.task.f_local_hz",
                "3 values"},
        BadCase{"WrongNumberOfUePositions", "geometry: {ue_positions_m: [[1, 150, 0]]}",
                "scenario.geometry.ue_positions_m"},
        BadCase{"UnknownAttackerKind", "attacker: {kind: laser}", "scenario.attacker.kind", "'laser'"},
        BadCase{"UnknownFadingCoherence", "radio: {fading_coherence: sometimes}", "scenario.radio.fading_coherence"},
        BadCase{"NegativeRicianFactor", "radio: {rician_k: {DS: -1}}", "scenario.radio.rician_k.DS"},
        BadCase{"NegativeExtraLoss", "radio: {extra_loss_db: {US: -1}}", "scenario.radio.extra_loss_db.US", ">= 0"},
        BadCase{"UnknownExtraLossLink", "radio: {extra_loss_db: {AJ: 3}}", "scenario.radio.extra_loss_db.AJ",
                "unknown key"},
        BadCase{"ZeroShortPerLong", "clock: {short_per_long: 0}", "scenario.clock.short_per_long"},
        BadCase{"DirsOnTheAp", "geometry: {dirs_m: [0, 0, 0]}", "scenario.geometry.dirs_m"},
        // Nulls and keys given twice (yaml-cpp would keep one silently).
        BadCase{"NullValue", "sizes: {ues: ~}", "scenario.sizes.ues", "null"},
        BadCase{"NullRange", "task: {workload_bits: ~}", "scenario.task.workload_bits", "null"},
        BadCase{"DuplicateKey", "sizes: {ues: 3, ues: 4}", "scenario.sizes.ues", "given twice"},
        BadCase{"DuplicateSection", "clock: {short_per_long: 2}\nclock: {short_per_long: 3}", "scenario.clock", "given twice"},
        // Upper bounds (airs/config/limits.hpp), the validators' among them.
        BadCase{"TooManyUes", "sizes: {ues: 1000, ap_antennas: 1000}", "scenario.sizes.ues", "got 1000"},
        BadCase{"AirsElementsOverflowInt", "sizes: {airs_elements: 1e8}", "scenario.sizes.airs_elements", "integer"},
        BadCase{"HugeAirs", "sizes: {airs_elements: 100000000}", "scenario.sizes.airs_elements", "got 100000000"},
        BadCase{"HugeDirs", "sizes: {dirs_elements: 100000000}", "scenario.sizes.dirs_elements", "got 100000000"},
        BadCase{"HugeChannelMatrix", "sizes: {dirs_elements: 500000}", "scenario.sizes.dirs_elements", "entries"},
        BadCase{"HugeWorkload", "task: {workload_bits: [1e300, 1e300]}", "scenario.task.workload_bits", "1e+12"},
        BadCase{"HugeBandwidth", "radio: {bandwidth_hz: 1e13}", "scenario.radio.bandwidth_hz", "rate"},
        BadCase{"InfiniteEnergy", "task: {kappa: 1e300}", "scenario.task.kappa", "finite"},
        BadCase{"EnergyUnderflow", "task: {kappa: 1e-320, f_local_hz: 1}", "scenario.task.kappa", "finite"},
        BadCase{"UtilityOverflow", "reward: {lambda1: 1e305}", "scenario.reward.lambda1", "overflows"},
        BadCase{"LocalTimeOverflow", "task: {cycles_per_bit: 1e300, workload_bits: [1e12, 1e12], f_local_hz: 1e-3}",
                "scenario.task.cycles_per_bit", "overflows"},
        BadCase{"ServerTimeOverflow", "task: {f_server_hz: 1e-305}", "scenario.task.f_server_hz", "overflows"},
        BadCase{"HugeLongPerEpisode", "clock: {long_per_episode: 100000000}", "scenario.clock.long_per_episode", "got 100000000"},
        BadCase{"HugeEpisode", "clock: {short_per_long: 5000, long_per_episode: 5000}", "scenario.clock.long_per_episode", "steps"},
        BadCase{"HugeGrid", "airs: {grid: {step_m: 0.01}}", "scenario.airs.grid.step_m", "positions"},
        BadCase{"InfiniteNoise", "radio: {noise_dbm: 1e300}", "scenario.radio.noise_dbm", "finite"}),
    [](const ::testing::TestParamInfo<BadCase>& info) { return std::string(info.param.name); });

TEST(Config, ErrorPathFollowsTheGivenRoot) {
  // parse_scenario(node, path) promises "<path>.<key>" in every message.
  // Reader errors (unknown key, wrong type) use the given root.
  try {
    parse_scenario(YAML::Load("radio: {bandwith_hz: 1}"), "env.scenario");
    FAIL() << "no ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("env.scenario.radio.bandwith_hz"), std::string::npos) << e.what();
  }
  // Value errors must use it too.
  try {
    parse_scenario(YAML::Load("sizes: {dirs_elements: 0}"), "env.scenario");
    FAIL() << "no ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("env.scenario.sizes.dirs_elements"), std::string::npos) << e.what();
  }
}

TEST(Config, FinalizeRejectsBadStructValues) {
  ScenarioConfig c;
  c.dirs_states = {{0.0, 1.5}};
  EXPECT_THROW(c.finalize(), ConfigError);
  ScenarioConfig d;
  d.noise_w = 0.0;
  EXPECT_THROW(d.finalize(), ConfigError);
  ScenarioConfig e;
  e.airs_elements = -1;
  EXPECT_THROW(e.finalize(), ConfigError);
  ScenarioConfig ok;
  EXPECT_NO_THROW(ok.finalize());
  EXPECT_EQ(ok.f_local_hz.size(), 3U);
}

TEST(ConfigFile, UnknownTopLevelSectionIsRejected) {
  TempDir dir;
  const std::string f = dir.write("bad.yaml", "scenario: {sizes: {ues: 2, ap_antennas: 4}}\nlearnr: {}\n");
  try {
    load_scenario_file(f, {"learner", "short_agent"});
    FAIL() << "no ConfigError";
  } catch (const ConfigError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("learnr"), std::string::npos) << what;
    EXPECT_NE(what.find("unknown section"), std::string::npos) << what;
  }
  // The same section is accepted when it is allowed.
  const std::string g = dir.write("ok.yaml", "scenario: {sizes: {ues: 2, ap_antennas: 4}}\nlearner: {lr: 1}\n");
  const ScenarioConfig c = load_scenario_file(g, {"learner"});
  EXPECT_EQ(c.num_ues, 2);
  EXPECT_EQ(c.ap_antennas, 4);
}

// The calibrated scenarios chain: paper.yaml <- paper_calibrated.yaml (a few
// radio overrides and its own physics section) <- local_calibrated.yaml (the
// service's sections). Before the configuration library, env_core refused
// scenario: beside scenario_from:.
TEST(ConfigFile, ScenarioFromChainsWithOverrides) {
  TempDir dir;
  dir.write("paper_calibrated.yaml", "scenario_from: " + paper_yaml() +
                                         "\nscenario:\n  radio:\n    noise_dbm: -95.5\n"
                                         "    extra_loss_db: {US: 11, UD: 6.5}\nphysics:\n  realisations: 10\n");
  const std::string local = dir.write("local_calibrated.yaml",
                                      "scenario_from: paper_calibrated.yaml\nscenario:\n  seed: 7\n"
                                      "learner: {checkpoint_every_episodes: 10}\n");
  const ScenarioConfig paper = load_scenario_file(paper_yaml(), kLaunchFileSections);
  const ScenarioConfig c = load_scenario_file(local, kLaunchFileSections);
  EXPECT_EQ(c.seed, 7U);
  EXPECT_DOUBLE_EQ(c.noise_w, dbm_to_w(-95.5));
  EXPECT_DOUBLE_EQ(c.extra_loss_us_db, 11.0);
  EXPECT_DOUBLE_EQ(c.extra_loss_ud_db, 6.5);
  EXPECT_DOUBLE_EQ(c.extra_loss_ds_db, paper.extra_loss_ds_db);  // untouched keys come from paper.yaml
  EXPECT_EQ(c.dirs_elements, paper.dirs_elements);
  EXPECT_DOUBLE_EQ(c.bandwidth_hz, paper.bandwidth_hz);
  EXPECT_EQ(c.tx_power_w, paper.tx_power_w);
  const ScenarioConfig mid = load_scenario_file(dir.path() + "/paper_calibrated.yaml", kLaunchFileSections);
  EXPECT_EQ(mid.seed, paper.seed);
  EXPECT_DOUBLE_EQ(mid.extra_loss_us_db, 11.0);
  // An override is checked like any value, naming the key.
  const std::string bad = dir.write("bad_override.yaml", "scenario_from: paper_calibrated.yaml\nscenario: {radio: {extra_loss_db: {US: -3}}}\n");
  try {
    load_scenario_file(bad, kLaunchFileSections);
    FAIL() << "no ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("scenario.radio.extra_loss_db.US"), std::string::npos) << e.what();
  }
}

TEST(ConfigFile, MissingMalformedOrSectionlessFiles) {
  TempDir dir;
  const std::string missing = dir.path() + "/does_not_exist.yaml";
  try {
    load_scenario_file(missing, {});
    FAIL() << "no ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find(missing), std::string::npos) << e.what();
  }
  const std::string broken = dir.write("broken.yaml", "scenario: {sizes: [unclosed\n");
  EXPECT_THROW(load_scenario_file(broken, {}), ConfigError);
  const std::string no_scenario = dir.write("none.yaml", "learner: {}\n");
  try {
    load_scenario_file(no_scenario, {"learner"});
    FAIL() << "no ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("scenario"), std::string::npos) << e.what();
  }
  const std::string list_top = dir.write("list.yaml", "- a\n- b\n");
  EXPECT_THROW(load_scenario_file(list_top, {}), ConfigError);
  // Errors inside the section carry the key path.
  const std::string bad_key = dir.write("key.yaml", "scenario:\n  sizes:\n    dirs_elements: 0\n");
  try {
    load_scenario_file(bad_key, {});
    FAIL() << "no ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("scenario.sizes.dirs_elements"), std::string::npos) << e.what();
  }
}

TEST(YamlReader, MarksKeysAndRejectsUnread) {
  const YAML::Node n = YAML::Load("a: 1.5\nb: 7\nc: [1, 2, 3]\nflag: true\nname: hi\nsub: {x: 2}\n");
  YamlReader r(n, "root");
  double a = 0;
  int b = 0;
  Vec3 c = Vec3::Zero();
  bool flag = false;
  std::string name;
  r.read("a", a);
  r.read("b", b);
  r.read("c", c);
  r.read("flag", flag);
  r.read("name", name);
  EXPECT_DOUBLE_EQ(a, 1.5);
  EXPECT_EQ(b, 7);
  EXPECT_EQ(c, Vec3(1, 2, 3));
  EXPECT_TRUE(flag);
  EXPECT_EQ(name, "hi");
  // `sub` not read yet -> finish() names it.
  try {
    r.finish();
    FAIL() << "no ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("root.sub"), std::string::npos) << e.what();
  }
  YamlReader s = r.child("sub");
  EXPECT_EQ(s.path(), "root.sub");
  EXPECT_NO_THROW(r.finish());
  EXPECT_THROW(s.finish(), ConfigError);  // x unread
  double x = 0;
  s.read("x", x);
  EXPECT_NO_THROW(s.finish());
  // Missing keys leave the value unchanged.
  double keep = 42.0;
  r.read("absent", keep);
  EXPECT_EQ(keep, 42.0);
  EXPECT_EQ(r.key_path("k"), "root.k");
  // Wrong types for bool and string.
  YamlReader t(YAML::Load("flag: maybe\nname: [1]\n"), "t");
  EXPECT_THROW(t.read("flag", flag), ConfigError);
  EXPECT_THROW(t.read("name", name), ConfigError);
  // A non-mapping node is rejected up front; null reads as empty.
  EXPECT_THROW(YamlReader(YAML::Load("[1, 2]"), "list"), ConfigError);
  EXPECT_NO_THROW(YamlReader(YAML::Node(), "null").finish());
}

TEST(YamlReader, ReadChoiceMapsNamesAndListsEveryChoice) {
  enum class Kind { kA, kB, kC };
  YamlReader r(YAML::Load("k: b\ns: async\nbad: d\nbad_s: fast\nn: ~\n"), "root");
  Kind k = Kind::kA;
  r.read_choice("k", k, {{"a", Kind::kA}, {"b", Kind::kB}, {"c", Kind::kC}});
  EXPECT_EQ(k, Kind::kB);
  Kind keep = Kind::kC;
  r.read_choice("absent", keep, {{"a", Kind::kA}, {"b", Kind::kB}});
  EXPECT_EQ(keep, Kind::kC);  // a missing key keeps the value
  std::string s = "lockstep";
  r.read_choice("s", s, {"lockstep", "async"});
  EXPECT_EQ(s, "async");
  auto message = [](auto&& f) {
    try {
      f();
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no ConfigError");
  };
  EXPECT_EQ(message([&] { r.read_choice("bad", k, {{"a", Kind::kA}, {"b", Kind::kB}, {"c", Kind::kC}}); }),
            "root.bad: expected a, b or c (got 'd')");
  EXPECT_EQ(k, Kind::kB);  // unchanged by the failed read
  EXPECT_EQ(message([&] { r.read_choice("bad_s", s, {"lockstep", "async"}); }),
            "root.bad_s: expected lockstep or async (got 'fast')");
  EXPECT_NE(message([&] { r.read_choice("n", s, {"lockstep"}); }).find("root.n"), std::string::npos);  // null
  EXPECT_EQ(config::expected_one_of({"x"}), "expected x");
  EXPECT_NO_THROW(r.finish());  // every key read, the failed ones included
}

}  // namespace
}  // namespace airs::env
