// Every section of a launch file is parsed by its node's (or tool's) own
// parser in the launcher, before any node starts (issue 17): one table of bad launch files,
// each a set of sections replacing launch/local.yaml's, with the key path the
// launcher's error must name. airs_launch turns any of these ConfigErrors into
// exit code 2 with no run directory (tests/system/launch: bad_key). No process
// is started.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <yaml-cpp/yaml.h>

#include "airs/config/launch_file.hpp"
#include "launch_config.hpp"

namespace {

namespace fs = std::filesystem;

fs::path source_dir() {
  const char* s = std::getenv("AIRS_SOURCE_DIR");
  return s != nullptr ? fs::path(s) : fs::path(AIRS_SOURCE_DIR_DEFAULT);
}

struct BadLaunch {
  const char* name;
  const char* sections;  // top-level sections replacing local.yaml's (raw text: duplicates stay)
  const char* key_path;  // the error names it
  const char* also = "";
};

void PrintTo(const BadLaunch& c, std::ostream* os) { *os << c.name << ":\n" << c.sections; }

// launch/local.yaml, resolved (scenario inlined, paths absolute), without the
// sections `replaced`, as text; the case's sections follow it.
std::string local_without(const YAML::Node& replaced) {
  YAML::Node base = airs::config::resolve_launch_file(source_dir() / "launch" / "local.yaml");
  base["launcher"]["profiles"] = (source_dir() / "launch" / "dds_profiles.xml").string();
  YAML::Node out(YAML::NodeType::Map);
  for (const auto& kv : base) {
    bool drop = false;
    for (const auto& r : replaced) drop = drop || r.first.Scalar() == kv.first.Scalar();
    if (!drop) out[kv.first.Scalar()] = kv.second;
  }
  YAML::Emitter e;
  e << out;
  return std::string(e.c_str()) + "\n";
}

class LaunchTest : public ::testing::TestWithParam<BadLaunch> {
 protected:
  void SetUp() override { dir_ = fs::temp_directory_path() / ("airs_launch_config_" + std::to_string(::getpid())); }
  void TearDown() override { fs::remove_all(dir_); }
  // `sections` with @LAUNCH@ standing for the repository's launch/ folder.
  fs::path write(std::string sections) {
    for (std::size_t at; (at = sections.find("@LAUNCH@")) != std::string::npos;) {
      sections.replace(at, 8, (source_dir() / "launch").string());
    }
    fs::create_directories(dir_);
    const fs::path f = dir_ / "launch.yaml";
    std::ofstream(f) << local_without(YAML::Load(sections)) << sections;
    return f;
  }
  fs::path dir_;
};

TEST_F(LaunchTest, TheBaseOfTheTableLoads) {
  const airs::launch::LaunchConfig c = airs::launch::load_launch(write("learner: {checkpoint_every_episodes: 100}\n"), {});
  EXPECT_EQ(c.resolved["learner"]["checkpoint_every_episodes"].as<int>(), 100);
  EXPECT_EQ(c.short_per_long, 10);
}

TEST_P(LaunchTest, ABadSectionIsRefusedNamingTheKey) {
  const BadLaunch& bc = GetParam();
  const fs::path f = write(bc.sections);
  try {
    airs::launch::load_launch(f, {});
    FAIL() << "no ConfigError for:\n" << bc.sections;
  } catch (const airs::config::ConfigError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(bc.key_path), std::string::npos) << "message: " << what;
    EXPECT_NE(what.find(bc.also), std::string::npos) << "message: " << what;
    EXPECT_EQ(what.find("bad conversion"), std::string::npos) << "a yaml-cpp message leaked: " << what;
  }
}

INSTANTIATE_TEST_SUITE_P(
    EverySection, LaunchTest,
    ::testing::Values(
        // env_node:
        BadLaunch{"EnvUnknownKey", "env_node: {action_timeout: 3}\n", "env_node.action_timeout", "unknown key"},
        BadLaunch{"EnvBadMode", "env_node: {mode: fast}\n", "env_node.mode", "lockstep or async"},
        BadLaunch{"EnvNegativeTimeout", "env_node: {action_timeout_s: -1}\n", "env_node.action_timeout_s", "(0, 1e6]"},
        BadLaunch{"EnvZeroTrainingTimeout", "env_node: {training_timeout_s: 0}\n", "env_node.training_timeout_s", "(0, 1e6]"},
        BadLaunch{"EnvStringForNumber", "env_node: {resend_ms: soon}\n", "env_node.resend_ms", "number"},
        BadLaunch{"EnvResendTooLong", "env_node: {resend_ms: 5000}\n", "env_node.resend_ms", "(0, 1000]"},
        BadLaunch{"EnvNotABool", "env_node: {require_learner: perhaps}\n", "env_node.require_learner", "true or false"},
        BadLaunch{"EnvNotAMapping", "env_node: [1, 2]\n", "env_node", "mapping"},
        // short_agent_node: / long_agent_node:
        BadLaunch{"ShortUnknownPolicy", "short_agent_node: {policy: clever}\n", "short_agent_node.policy", "learned"},
        BadLaunch{"ShortRatioAboveOne", "short_agent_node: {policy: fixed, fixed_ratio: 1.5}\n", "short_agent_node.fixed_ratio", "[0, 1]"},
        BadLaunch{"ShortBadPhases", "short_agent_node: {phases: spiral}\n", "short_agent_node.phases", "coherent"},
        BadLaunch{"ShortUnknownKey", "short_agent_node: {polcy: random}\n", "short_agent_node.polcy", "unknown key"},
        BadLaunch{"ShortNegativeSeed", "short_agent_node: {seed: -3}\n", "short_agent_node.seed", "non-negative"},
        BadLaunch{"LongUnknownPolicy", "long_agent_node: {policy: hover}\n", "long_agent_node.policy", "learned"},
        BadLaunch{"LongUnknownKey", "long_agent_node: {policy: fixed, speed: 3}\n", "long_agent_node.speed", "unknown key"},
        // learning:
        BadLaunch{"LearningNegativeExploration", "learning: {exploration_states: -1}\n", "learning.exploration_states", ">= 1"},
        BadLaunch{"LearningNullExploration", "learning: {exploration_states: ~}\n", "learning.exploration_states", "null"},
        BadLaunch{"LearningHugeExploration", "learning: {exploration_states: 2000000000}\n", "learning.exploration_states", "4 GiB"},
        BadLaunch{"LearningBadAlgorithm", "learning: {short_algorithm: sac}\n", "learning.short_algorithm", "td3 or ddpg"},
        BadLaunch{"LearningBadWidths", "learning: {td3: {actor_hidden: [64, 0]}}\n", "learning.td3.actor_hidden", "[1, 65536]"},
        BadLaunch{"LearningGammaAboveOne", "learning: {dqn: {gamma: 1.5}}\n", "learning.dqn.gamma", "[0, 1]"},
        BadLaunch{"LearningHugeReplay", "learning: {td3: {replay_capacity: 2000000000}}\n", "learning.td3.replay_capacity", "<="},
        BadLaunch{"LearningBadEpsilon", "learning: {dqn: {epsilon: {kind: cosine}}}\n", "learning.dqn.epsilon.kind", "linear"},
        BadLaunch{"LearningDuplicateKey", "learning: {explore: true, explore: false}\n", "learning.explore", "given twice"},
        // learner:
        BadLaunch{"LearnerNegativeCheckpoints", "learner: {checkpoint_every_episodes: -1}\n", "learner.checkpoint_every_episodes",
                  ">= 0"},
        BadLaunch{"LearnerRawReplayIsGone", "learner: {replay_capacity: 100}\n", "learner.replay_capacity", "unknown key"},
        BadLaunch{"LearnerBadNice", "learner: {nice_when_storing: 25}\n", "learner.nice_when_storing", "0 to 19"},
        BadLaunch{"LearnerUnknownKey", "learner: {replay: 10}\n", "learner.replay", "unknown key"},
        BadLaunch{"LearnerBadIngest", "learner: {ingest: thread}\n", "learner.ingest", "expected listener or queue"},
        // physics: (airs_physics's section, experiments/physics_config.hpp)
        BadLaunch{"PhysicsUnknownKey", "physics: {realisation: 10}\n", "physics.realisation", "unknown key"},
        BadLaunch{"PhysicsNullKey", "physics: {realisations: ~}\n", "physics.realisations", "null"},
        BadLaunch{"PhysicsDuplicateKey", "physics: {realisations: 10, realisations: 20}\n", "physics.realisations",
                  "given twice"},
        BadLaunch{"PhysicsTooFewRealisations", "physics: {realisations: 1}\n", "physics.realisations", "2 to"},
        BadLaunch{"PhysicsHugeDirs", "physics: {fig4: {dirs_elements: [1e8]}}\n", "physics.fig4.dirs_elements", "integer"},
        BadLaunch{"PhysicsBadOptimizer", "physics: {phase_optimizer: mm}\n", "physics.phase_optimizer"},
        BadLaunch{"PhysicsCalibration", "physics: {calibration: {realisations: 1}}\n", "physics.calibration.realisations",
                  "4 to"},
        // launcher: nulls, duplicates, ranges
        BadLaunch{"LauncherNullEpisodes", "launcher: {episodes: ~, nodes: [env_node]}\n", "launcher.episodes", "null"},
        BadLaunch{"LauncherDuplicateKey", "launcher: {episodes: 3, episodes: 4, nodes: [env_node]}\n", "launcher.episodes",
                  "given twice"},
        BadLaunch{"LauncherHugeEpisodes", "launcher: {episodes: 2000000000, nodes: [env_node]}\n", "launcher.episodes", "[1,"},
        BadLaunch{"LauncherHugeTimeout", "launcher: {start_timeout_s: 1e300, nodes: [env_node]}\n", "launcher.start_timeout_s",
                  "1e6"},
        BadLaunch{"DuplicateSection", "learner: {blas_threads: 1}\nlearner: {blas_threads: 2}\n", "learner",
                  "given twice"},
        // scenario: (inlined from paper.yaml) - the upper bounds the validators agree with
        BadLaunch{"ScenarioHugeWorkload", "scenario_from: @LAUNCH@/paper.yaml\nscenario: {task: {workload_bits: [1e300, 1e300]}}\n",
                  "scenario.task.workload_bits", "1e+12"},
        BadLaunch{"ScenarioHugeAirs", "scenario_from: @LAUNCH@/paper.yaml\nscenario: {sizes: {airs_elements: 100000000}}\n",
                  "scenario.sizes.airs_elements"},
        BadLaunch{"ScenarioHugeKappa", "scenario_from: @LAUNCH@/paper.yaml\nscenario: {task: {kappa: 1e300}}\n", "scenario.task.kappa",
                  "finite"},
        BadLaunch{"ScenarioNullKey", "scenario_from: @LAUNCH@/paper.yaml\nscenario: {radio: {noise_dbm: ~}}\n", "scenario.radio.noise_dbm",
                  "null"}),
    [](const ::testing::TestParamInfo<BadLaunch>& info) { return std::string(info.param.name); });

}  // namespace
