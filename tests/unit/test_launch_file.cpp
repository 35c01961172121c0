// The configuration library's launch-file rules (airs/config/launch_file.hpp):
// scenario_from chains with overrides at every level, "ours on top" merging,
// paths relative to the file that names them, cycles, a null or missing
// base, missing files and keys given twice. Every program resolves launch
// files through these functions, so these tests hold for all of them.
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include "airs/config/launch_file.hpp"
#include "airs/config/yaml_reader.hpp"

namespace airs::config {
namespace {

namespace fs = std::filesystem;

// A temporary directory tree, removed at the end of the test.
class Tree : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string tmpl = ::testing::TempDir() + "airs_launch_file_XXXXXX";
    ASSERT_NE(mkdtemp(tmpl.data()), nullptr);
    root_ = tmpl;
  }
  void TearDown() override { fs::remove_all(root_); }
  fs::path write(const std::string& rel, const std::string& text) {
    const fs::path f = root_ / rel;
    fs::create_directories(f.parent_path());
    std::ofstream(f) << text;
    return f;
  }
  // The ConfigError message of resolving `file` ("" when none).
  static std::string error_of(const fs::path& file) {
    try {
      resolve_launch_file(file);
    } catch (const ConfigError& e) {
      return e.what();
    }
    return "";
  }
  fs::path root_;
};

const char* kBase = R"(scenario:
  seed: 1
  sizes: {ues: 3, dirs_elements: 1024}
  radio:
    noise_dbm: -80
    extra_loss_db: {US: 0, UD: 0}
    tx_power_dbw: [2, 2, 2]
physics:
  realisations: 1000
)";

TEST_F(Tree, ChainsMergeOursOnTopAtEveryLevel) {
  write("base.yaml", kBase);
  // The calibrated scenario: a few overrides and its own physics section.
  write("calibrated.yaml", R"(scenario_from: base.yaml
scenario:
  radio:
    noise_dbm: -95
    extra_loss_db: {US: 12, UD: 7}
physics:
  realisations: 10
)");
  const fs::path top = write("local_calibrated.yaml", R"(scenario_from: calibrated.yaml
scenario:
  sizes: {ues: 4}
  radio: {tx_power_dbw: [1, 1, 1, 1]}
learner: {replay_capacity: 5}
)");
  const YAML::Node r = resolve_launch_file(top);
  const YAML::Node sc = r["scenario"];
  EXPECT_EQ(sc["seed"].as<int>(), 1);                           // from the base
  EXPECT_EQ(sc["sizes"]["ues"].as<int>(), 4);                   // the top's
  EXPECT_EQ(sc["sizes"]["dirs_elements"].as<int>(), 1024);      // merged key by key
  EXPECT_EQ(sc["radio"]["noise_dbm"].as<double>(), -95.0);      // the middle's
  EXPECT_EQ(sc["radio"]["extra_loss_db"]["US"].as<double>(), 12.0);
  EXPECT_EQ(sc["radio"]["extra_loss_db"]["UD"].as<double>(), 7.0);
  ASSERT_EQ(sc["radio"]["tx_power_dbw"].size(), 4u);            // a list replaces, never merges
  EXPECT_FALSE(r["scenario_from"].IsDefined());
  EXPECT_FALSE(r["physics"].IsDefined());                       // only the scenario is inherited
  EXPECT_EQ(r["learner"]["replay_capacity"].as<int>(), 5);
  // The middle file resolves on its own too, with its own physics section.
  const YAML::Node mid = resolve_launch_file(root_ / "calibrated.yaml");
  EXPECT_EQ(mid["physics"]["realisations"].as<int>(), 10);
  EXPECT_EQ(mid["scenario"]["radio"]["noise_dbm"].as<double>(), -95.0);
  EXPECT_EQ(mid["scenario"]["sizes"]["ues"].as<int>(), 3);
}

TEST_F(Tree, ScenarioTakesThePlaceOfScenarioFromAndOrderIsKept) {
  write("base.yaml", kBase);
  const fs::path top = write("top.yaml", "launcher: {actors: 1}\nscenario_from: base.yaml\nlearner: {}\nscenario: {seed: 9}\n");
  const YAML::Node r = resolve_launch_file(top);
  std::vector<std::string> keys;
  for (const auto& kv : r) keys.push_back(kv.first.Scalar());
  EXPECT_EQ(keys, (std::vector<std::string>{"launcher", "scenario", "learner"}));
  EXPECT_EQ(r["scenario"]["seed"].as<int>(), 9);
}

TEST_F(Tree, PathsAreRelativeToTheFileThatNamesThem) {
  write("scenarios/base.yaml", kBase);
  write("mid/calibrated.yaml", "scenario_from: ../scenarios/base.yaml\nscenario: {seed: 2}\n");
  const fs::path top = write("runs/deep/top.yaml", "scenario_from: ../../mid/calibrated.yaml\n");
  const fs::path cwd = fs::current_path();
  fs::current_path("/");  // nothing is relative to the working directory
  const YAML::Node r = resolve_launch_file(top);
  fs::current_path(cwd);
  EXPECT_EQ(r["scenario"]["seed"].as<int>(), 2);
  EXPECT_EQ(r["scenario"]["sizes"]["ues"].as<int>(), 3);
  // An absolute scenario_from works from anywhere.
  const fs::path abs = write("elsewhere/abs.yaml", "scenario_from: " + (root_ / "scenarios/base.yaml").string() + "\n");
  EXPECT_EQ(resolve_launch_file(abs)["scenario"]["seed"].as<int>(), 1);
}

TEST_F(Tree, CyclesAreNamed) {
  const fs::path a = write("a.yaml", "scenario_from: b.yaml\n");
  write("b.yaml", "scenario_from: sub/../c.yaml\nscenario: {seed: 2}\n");
  write("c.yaml", "scenario_from: a.yaml\n");
  const std::string e = error_of(a);
  EXPECT_NE(e.find("cycle"), std::string::npos) << e;
  EXPECT_NE(e.find("a.yaml -> "), std::string::npos) << e;
  EXPECT_NE(e.find("c.yaml"), std::string::npos) << e;
  const fs::path self = write("self.yaml", "scenario_from: ./self.yaml\nscenario: {}\n");
  EXPECT_NE(error_of(self).find("cycle"), std::string::npos) << error_of(self);
  // A diamond is no cycle: two files may share a base.
  write("base.yaml", kBase);
  write("left.yaml", "scenario_from: base.yaml\n");
  EXPECT_EQ(error_of(write("right.yaml", "scenario_from: left.yaml\n")), "");
}

TEST_F(Tree, NullAndMissingBases) {
  // A null scenario: an empty one (every default), beside scenario_from or not.
  write("null_base.yaml", "scenario: ~\n");
  const YAML::Node r = resolve_launch_file(write("over_null.yaml", "scenario_from: null_base.yaml\nscenario: {seed: 4}\n"));
  EXPECT_EQ(r["scenario"]["seed"].as<int>(), 4);
  const YAML::Node own_null = resolve_launch_file(write("own_null.yaml", "scenario_from: null_base.yaml\nscenario:\n"));
  EXPECT_TRUE(own_null["scenario"].IsMap());
  EXPECT_EQ(own_null["scenario"].size(), 0u);
  // A base without any scenario is an error naming it.
  write("no_scenario.yaml", "physics: {realisations: 2}\n");
  const std::string e = error_of(write("from_none.yaml", "scenario_from: no_scenario.yaml\n"));
  EXPECT_NE(e.find("from_none.yaml: scenario_from: "), std::string::npos) << e;
  EXPECT_NE(e.find("no_scenario.yaml has no scenario: section"), std::string::npos) << e;
  // scenario_from must name a file.
  EXPECT_NE(error_of(write("null_from.yaml", "scenario_from: ~\n")).find("scenario_from: expected a file name"), std::string::npos);
  EXPECT_NE(error_of(write("list_from.yaml", "scenario_from: [a, b]\n")).find("expected a file name"), std::string::npos);
  // A file without either has no scenario (the caller decides whether it needs one).
  EXPECT_FALSE(resolve_launch_file(root_ / "no_scenario.yaml")["scenario"].IsDefined());
  EXPECT_TRUE(resolve_scenario(root_ / "no_scenario.yaml").IsNull());
  // A scenario that is not a mapping.
  EXPECT_NE(error_of(write("scalar.yaml", "scenario: 3\n")).find("scenario: expected a mapping"), std::string::npos);
}

TEST_F(Tree, MissingFilesBadYamlAndDuplicateKeysNameTheFile) {
  std::string e = error_of(write("missing_base.yaml", "scenario_from: nowhere.yaml\n"));
  EXPECT_NE(e.find((root_ / "nowhere.yaml").string() + ": cannot open"), std::string::npos) << e;
  EXPECT_NE(error_of(root_ / "absent.yaml").find("absent.yaml: cannot open"), std::string::npos);
  e = error_of(write("syntax.yaml", "scenario: {seed: 1\n"));
  EXPECT_NE(e.find("syntax.yaml: "), std::string::npos) << e;
  EXPECT_NE(error_of(write("list.yaml", "- a\n- b\n")).find("expected a mapping of sections"), std::string::npos);
  // yaml-cpp keeps both entries of a key given twice and looks up the first:
  // the reader refuses, with the key path and both lines, at any depth.
  e = error_of(write("dup.yaml", "scenario:\n  seed: 1\nlauncher:\n  nodes:\n    - {name: a, per_actor: true, per_actor: false}\n"));
  EXPECT_NE(e.find("dup.yaml: launcher.nodes[0].per_actor: given twice"), std::string::npos) << e;
  e = error_of(write("dup_top.yaml", "learner: {}\nscenario: {}\nlearner: {}\n"));
  EXPECT_NE(e.find("learner: given twice (lines 1 and 3)"), std::string::npos) << e;
  // ... in a base too.
  write("dup_base.yaml", "scenario: {seed: 1, seed: 2}\n");
  e = error_of(write("from_dup.yaml", "scenario_from: dup_base.yaml\n"));
  EXPECT_NE(e.find("dup_base.yaml: scenario.seed: given twice"), std::string::npos) << e;
}

TEST(MergeYaml, OursOnTopKeyByKeyAndNothingModified) {
  const YAML::Node base = YAML::Load("{a: 1, m: {x: 1, y: [1, 2], n: {p: 1}}, l: [1, 2, 3]}");
  const YAML::Node over = YAML::Load("{b: 2, m: {y: [9], n: {q: 2}, z: ~}, l: [7]}");
  const YAML::Node out = merge_yaml(base, over);
  EXPECT_EQ(out["a"].as<int>(), 1);
  EXPECT_EQ(out["b"].as<int>(), 2);
  EXPECT_EQ(out["m"]["x"].as<int>(), 1);
  ASSERT_EQ(out["m"]["y"].size(), 1u);
  EXPECT_EQ(out["m"]["n"]["p"].as<int>(), 1);
  EXPECT_EQ(out["m"]["n"]["q"].as<int>(), 2);
  EXPECT_TRUE(out["m"]["z"].IsNull());  // an explicit null is kept for the parser to reject
  ASSERT_EQ(out["l"].size(), 1u);
  // A non-mapping on either side: the override replaces.
  EXPECT_EQ(merge_yaml(YAML::Load("{a: 1}"), YAML::Load("5")).as<int>(), 5);
  EXPECT_EQ(merge_yaml(YAML::Node(), YAML::Load("{a: 1}"))["a"].as<int>(), 1);
  EXPECT_EQ(merge_yaml(YAML::Load("3"), YAML::Load("{a: 1}"))["a"].as<int>(), 1);
  // The inputs are untouched.
  EXPECT_EQ(base["m"]["y"].size(), 2u);
  EXPECT_FALSE(base["b"].IsDefined());
  EXPECT_FALSE(base["m"]["n"]["q"].IsDefined());
}

TEST(RepoLaunchFiles, LocalYamlTakesThePapersScenario) {
  const char* src = std::getenv("AIRS_SOURCE_DIR");
  const fs::path dir = fs::path(src != nullptr ? src : AIRS_SOURCE_DIR_DEFAULT) / "launch";
  const YAML::Node local = resolve_launch_file(dir / "local.yaml");
  const YAML::Node paper = load_yaml_file(dir / "paper.yaml");
  YAML::Emitter a, b;
  a << local["scenario"];
  b << paper["scenario"];
  EXPECT_EQ(std::string(a.c_str()), std::string(b.c_str()));
  EXPECT_FALSE(local["physics"].IsDefined());
}

TEST(YamlReaderStrict, NullsAndDuplicatesNameTheKey) {
  YamlReader r(YAML::Load("episodes: ~\nname: x\n"), "launcher");
  int episodes = 7;
  try {
    r.read("episodes", episodes);
    FAIL() << "a null value was taken";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("launcher.episodes: must not be null"), std::string::npos) << e.what();
  }
  EXPECT_EQ(episodes, 7);
  EXPECT_THROW(YamlReader(YAML::Load("{a: 1, a: 2}"), "s"), ConfigError);
  // A null section is an empty one.
  YamlReader empty(YAML::Load("sub: ~"), "t");
  YamlReader sub = empty.child("sub");
  EXPECT_FALSE(sub.has("x"));
  EXPECT_NO_THROW(sub.finish());
  EXPECT_NO_THROW(empty.finish());
}

}  // namespace
}  // namespace airs::config
