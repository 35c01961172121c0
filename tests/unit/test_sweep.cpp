// Unit tests of airs::sweep_core: plan parsing and expansion into derived
// launch files, what counts as a finished run (skip / resume), the ETA, and
// the statistics over seeds. No process is started; every test works in its
// own temporary directory.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>

#include <yaml-cpp/yaml.h>

#include "aggregate.hpp"
#include "airs/env/config.hpp"
#include "launch_config.hpp"
#include "plan.hpp"
#include "run_state.hpp"

namespace {

namespace fs = std::filesystem;
using airs::env::ConfigError;
using namespace airs::sweep;

fs::path source_dir() {
  const char* s = std::getenv("AIRS_SOURCE_DIR");
  return s != nullptr ? fs::path(s) : fs::path(AIRS_SOURCE_DIR_DEFAULT);
}

void write(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream out(p);
  out << text;
}

// The message of the ConfigError `f` throws ("" when it does not throw).
template <typename F>
std::string config_error(F f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

class SweepTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string tmpl = (fs::temp_directory_path() / "airs_sweep_test_XXXXXX").string();
    ASSERT_NE(::mkdtemp(tmpl.data()), nullptr);
    dir_ = tmpl;
    write(dir_ / "launch" / "scen.yaml",
          "scenario:\n  seed: 1\n  sizes: {ues: 3, airs_elements: 128}\n  clock: {short_per_long: 10, long_per_episode: 10}\n");
    write(dir_ / "launch" / "base.yaml",
          "scenario_from: scen.yaml\n"
          "scenario:\n  clock: {short_per_long: 2}\n"
          "launcher:\n  episodes: 2\n  nodes:\n    - {name: env_node, exe: ../bin/env}\n    - learner\n"
          "short_agent_node: {policy: fixed, fixed_ratio: 0.5}\n"
          "long_agent_node: {policy: fixed}\n");
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }

  Plan plan(const std::string& text) {
    write(dir_ / "plans" / "p.yaml", text);
    return load_plan(dir_ / "plans" / "p.yaml");
  }

  static constexpr const char* kPlan =
      "base: ../launch/base.yaml\n"
      "episodes: 4\n"
      "seeds: [3, 5]\n"
      "overrides: {scenario.sizes.ues: 2}\n"
      "sweep: {key: scenario.sizes.airs_elements, name: N_A, values: [16, 64, 128]}\n"
      "schemes:\n"
      "  - {name: random, overrides: {short_agent_node.policy: random}}\n"
      "  - {name: model_based, overrides: {short_agent_node.policy: model_based, long_agent_node.policy: model_based}}\n"
      "profiles:\n"
      "  quick: {episodes: 2, seeds: 1, values: [16], overrides: {scenario.clock.long_per_episode: 3}}\n"
      "  paper: {episodes: 600}\n";

  fs::path dir_;
};

// ---- key-path overrides ------------------------------------------------------

TEST(WithOverride, CreatesMergesAndReplaces) {
  const YAML::Node root = YAML::Load("a: {b: 1, c: {d: 2}}\ne: [1, 2]\n");
  const YAML::Node x = with_override(root, "a.c.d", YAML::Node(5));
  EXPECT_EQ(x["a"]["c"]["d"].as<int>(), 5);
  EXPECT_EQ(x["a"]["b"].as<int>(), 1);
  EXPECT_EQ(root["a"]["c"]["d"].as<int>(), 2) << "the input must stay unchanged";
  const YAML::Node y = with_override(root, "f.g.h", YAML::Node("new"));
  EXPECT_EQ(y["f"]["g"]["h"].as<std::string>(), "new");
  // A mapping value merges into a mapping key by key.
  const YAML::Node z = with_override(root, "a", YAML::Load("{c: {k: 3}}"));
  EXPECT_EQ(z["a"]["b"].as<int>(), 1);
  EXPECT_EQ(z["a"]["c"]["d"].as<int>(), 2);
  EXPECT_EQ(z["a"]["c"]["k"].as<int>(), 3);
  // A list replaces.
  const YAML::Node w = with_override(root, "e", YAML::Load("[7]"));
  ASSERT_TRUE(w["e"].IsSequence());
  EXPECT_EQ(w["e"].size(), 1u);
}

TEST(WithOverride, RejectsAPathThroughAScalar) {
  const YAML::Node root = YAML::Load("a: {b: 1}\n");
  const std::string msg = config_error([&] { with_override(root, "a.b.c", YAML::Node(1)); });
  EXPECT_NE(msg.find("a.b.c"), std::string::npos) << msg;
  EXPECT_NE(msg.find("a.b is not a mapping"), std::string::npos) << msg;
  EXPECT_NE(config_error([&] { with_override(root, "a..b", YAML::Node(1)); }), "");
}

TEST(ValueLabel, IsDirectorySafe) {
  EXPECT_EQ(value_label(YAML::Node("16")), "16");
  EXPECT_EQ(value_label(YAML::Node("1.0e-3")), "1.0e-3");
  EXPECT_EQ(value_label(YAML::Node("a/b c")), "a_b_c");
  EXPECT_EQ(value_label(YAML::Load("[0, 190, 100]")), "_0__190__100_");
}

// ---- plans ---------------------------------------------------------------------

TEST_F(SweepTest, ParsesAPlan) {
  const Plan p = plan(kPlan);
  EXPECT_EQ(p.base, (dir_ / "launch" / "base.yaml").lexically_normal());
  EXPECT_EQ(p.episodes, 4);
  EXPECT_EQ(p.seeds, (std::vector<std::uint64_t>{3, 5}));
  ASSERT_TRUE(p.sweep.has_value());
  EXPECT_EQ(p.sweep->name, "N_A");
  EXPECT_EQ(p.sweep->values.size(), 3u);
  ASSERT_EQ(p.schemes.size(), 2u);
  EXPECT_EQ(p.schemes[1].name, "model_based");
  EXPECT_EQ(p.profiles.size(), 2u);
}

TEST_F(SweepTest, RejectsBadPlansNamingTheKey) {
  const std::string schemes = "schemes: [{name: a}]\n";
  const auto err = [&](const std::string& text) { return config_error([&] { plan(text); }); };
  EXPECT_NE(err("episodes: 1\nseeds: 1\n" + schemes).find("base: missing"), std::string::npos);
  EXPECT_NE(err("base: ../launch/nope.yaml\n" + schemes).find("does not exist"), std::string::npos);
  EXPECT_NE(err("base: ../launch/base.yaml\nepisodez: 3\n" + schemes).find("episodez"), std::string::npos);
  EXPECT_NE(err("base: ../launch/base.yaml\n").find("schemes: missing"), std::string::npos);
  EXPECT_NE(err("base: ../launch/base.yaml\nschemes: [{name: a}, {name: a}]\n").find("appears twice"), std::string::npos);
  EXPECT_NE(err("base: ../launch/base.yaml\nschemes: [{name: 'a b'}]\n").find("schemes[0].name"), std::string::npos);
  EXPECT_NE(err("base: ../launch/base.yaml\nschemes: [{name: a, overides: {}}]\n").find("schemes[0].overides"), std::string::npos);
  EXPECT_NE(err("base: ../launch/base.yaml\nseeds: [1, 1]\n" + schemes).find("seeds[1]"), std::string::npos);
  EXPECT_NE(err("base: ../launch/base.yaml\nseeds: -2\n" + schemes).find("seeds"), std::string::npos);
  EXPECT_NE(err("base: ../launch/base.yaml\nepisodes: 0\n" + schemes).find("episodes"), std::string::npos);
  EXPECT_NE(err("base: ../launch/base.yaml\nsweep: {key: a.b, values: [1, 1]}\n" + schemes).find("sweep.values[1]"),
            std::string::npos);
  EXPECT_NE(err("base: ../launch/base.yaml\nsweep: {values: [1]}\n" + schemes).find("sweep.key"), std::string::npos);
  EXPECT_NE(err("base: ../launch/base.yaml\nprofiles: {q: {values: [1]}}\n" + schemes).find("no sweep"), std::string::npos);
  EXPECT_NE(err("base: ../launch/base.yaml\nprofiles: {q: {episods: 1}}\n" + schemes).find("profiles.q.episods"), std::string::npos);
  EXPECT_NE(err("base: ../launch/base.yaml\noverrides: {'a..b': 1}\n" + schemes).find("overrides.a..b"), std::string::npos);
}

TEST_F(SweepTest, ProfilesOverrideAndMustExist) {
  const Plan p = plan(kPlan);
  const Plan q = apply_profile(p, "quick");
  EXPECT_EQ(q.episodes, 2);
  EXPECT_EQ(q.seeds, (std::vector<std::uint64_t>{1}));
  ASSERT_EQ(q.sweep->values.size(), 1u);
  EXPECT_EQ(q.sweep->values[0].Scalar(), "16");
  EXPECT_TRUE(q.overrides["scenario.sizes.ues"].IsDefined());
  EXPECT_TRUE(q.overrides["scenario.clock.long_per_episode"].IsDefined());
  const Plan paper = apply_profile(p, "paper");
  EXPECT_EQ(paper.episodes, 600);
  EXPECT_EQ(paper.seeds, p.seeds);
  const std::string msg = config_error([&] { apply_profile(p, "nope"); });
  EXPECT_NE(msg.find("paper, quick"), std::string::npos) << msg;
  // Without episodes anywhere the plan cannot run.
  const Plan bare = plan("base: ../launch/base.yaml\nseeds: 1\nschemes: [{name: a}]\n");
  EXPECT_NE(config_error([&] { apply_profile(bare, ""); }).find("episodes: missing"), std::string::npos);
}

TEST_F(SweepTest, ResolvesTheBaseLaunchFile) {
  const YAML::Node b = resolve_base(dir_ / "launch" / "base.yaml");
  EXPECT_FALSE(b["scenario_from"].IsDefined());
  EXPECT_EQ(b["scenario"]["clock"]["short_per_long"].as<int>(), 2) << "the file's own scenario merges on top";
  EXPECT_EQ(b["scenario"]["clock"]["long_per_episode"].as<int>(), 10);
  EXPECT_EQ(b["scenario"]["sizes"]["airs_elements"].as<int>(), 128);
  EXPECT_EQ(fs::path(b["launcher"]["profiles"].as<std::string>()), (dir_ / "launch" / "dds_profiles.xml").lexically_normal());
  EXPECT_EQ(fs::path(b["launcher"]["nodes"][0]["exe"].as<std::string>()), (dir_ / "bin" / "env").lexically_normal());
  EXPECT_EQ(b["launcher"]["nodes"][1].as<std::string>(), "learner");
}

TEST_F(SweepTest, ExpandsSeedMajorWithDerivedLaunchFiles) {
  const ExpandedPlan x = expand(plan(kPlan), "");
  ASSERT_EQ(x.runs.size(), 2u * 3u * 2u);
  // Seed-major: every (value, scheme) of seed 3 before seed 5.
  EXPECT_EQ(x.runs[0].rel_dir, fs::path("random/N_A=16/seed3"));
  EXPECT_EQ(x.runs[1].rel_dir, fs::path("model_based/N_A=16/seed3"));
  EXPECT_EQ(x.runs[2].rel_dir, fs::path("random/N_A=64/seed3"));
  EXPECT_EQ(x.runs[6].rel_dir, fs::path("random/N_A=16/seed5"));
  EXPECT_EQ(x.runs[11].rel_dir, fs::path("model_based/N_A=128/seed5"));
  EXPECT_EQ(x.runs[11].rel_launch(), fs::path("model_based/N_A=128/seed5.yaml"));
  std::set<std::string> dirs;
  for (const RunSpec& r : x.runs) dirs.insert(r.rel_dir.string());
  EXPECT_EQ(dirs.size(), x.runs.size());

  const RunSpec& r = x.runs[3];  // model_based, N_A = 64, seed 3
  EXPECT_EQ(r.scheme, "model_based");
  EXPECT_EQ(r.value, "64");
  EXPECT_EQ(r.point, "N_A=64");
  EXPECT_EQ(r.seed, 3u);
  EXPECT_EQ(r.episodes, 4);
  const YAML::Node l = YAML::Load(r.launch_yaml);
  EXPECT_FALSE(l["scenario_from"].IsDefined());
  EXPECT_EQ(l["scenario"]["seed"].as<int>(), 3);
  EXPECT_EQ(l["scenario"]["sizes"]["airs_elements"].as<int>(), 64);
  EXPECT_EQ(l["scenario"]["sizes"]["ues"].as<int>(), 2);
  EXPECT_EQ(l["scenario"]["clock"]["short_per_long"].as<int>(), 2);
  EXPECT_EQ(l["short_agent_node"]["policy"].as<std::string>(), "model_based");
  EXPECT_EQ(l["short_agent_node"]["fixed_ratio"].as<double>(), 0.5);
  EXPECT_EQ(l["long_agent_node"]["policy"].as<std::string>(), "model_based");
  EXPECT_EQ(l["launcher"]["episodes"].as<int>(), 4);
  EXPECT_EQ(YAML::Load(x.runs[2].launch_yaml)["short_agent_node"]["policy"].as<std::string>(), "random");
}

TEST_F(SweepTest, SchemeOverridesWinOverTheSweepValue) {
  const ExpandedPlan x = expand(plan("base: ../launch/base.yaml\nepisodes: 1\nseeds: 1\n"
                                     "sweep: {key: scenario.sizes.airs_elements, values: [16, 64]}\n"
                                     "schemes:\n  - {name: no_airs, overrides: {scenario.sizes.airs_elements: 0}}\n"
                                     "  - {name: plain}\n"),
                                "");
  ASSERT_EQ(x.runs.size(), 4u);
  EXPECT_EQ(x.runs[0].rel_dir, fs::path("no_airs/airs_elements=16/seed1"));
  EXPECT_EQ(YAML::Load(x.runs[0].launch_yaml)["scenario"]["sizes"]["airs_elements"].as<int>(), 0);
  EXPECT_EQ(YAML::Load(x.runs[3].launch_yaml)["scenario"]["sizes"]["airs_elements"].as<int>(), 64);
}

TEST_F(SweepTest, WithoutASweepRunsAreSchemeAndSeed) {
  const ExpandedPlan x = expand(plan("base: ../launch/base.yaml\nepisodes: 1\nseeds: [7]\n"
                                     "seed_keys: [scenario.seed, short_agent_node.seed]\nschemes: [{name: a}]\n"),
                                "");
  ASSERT_EQ(x.runs.size(), 1u);
  EXPECT_EQ(x.runs[0].rel_dir, fs::path("a/seed7"));
  EXPECT_EQ(x.runs[0].point, "");
  const YAML::Node l = YAML::Load(x.runs[0].launch_yaml);
  EXPECT_EQ(l["scenario"]["seed"].as<int>(), 7);
  EXPECT_EQ(l["short_agent_node"]["seed"].as<int>(), 7);
}

TEST_F(SweepTest, TheProfileShapesTheExpansion) {
  const ExpandedPlan x = expand(plan(kPlan), "quick");
  ASSERT_EQ(x.runs.size(), 2u);  // 1 seed x 1 value x 2 schemes
  const YAML::Node l = YAML::Load(x.runs[0].launch_yaml);
  EXPECT_EQ(l["scenario"]["clock"]["long_per_episode"].as<int>(), 3);
  EXPECT_EQ(l["launcher"]["episodes"].as<int>(), 2);
  const YAML::Node planfile = YAML::Load(expanded_plan_yaml(x));
  EXPECT_EQ(planfile["profile"].as<std::string>(), "quick");
  ASSERT_EQ(planfile["runs"].size(), 2u);
  EXPECT_EQ(planfile["runs"][1]["dir"].as<std::string>(), "model_based/N_A=16/seed1");
  EXPECT_EQ(planfile["runs"][1]["launch"].as<std::string>(), "model_based/N_A=16/seed1.yaml");
}

// The derived files of the real launch/local.yaml pass the launcher's own checks.
TEST(SweepLocal, DerivedLaunchFilesLoadInTheLauncher) {
  const fs::path tmp = fs::temp_directory_path() / ("airs_sweep_local_" + std::to_string(::getpid()));
  fs::create_directories(tmp);
  write(tmp / "p.yaml", "base: " + (source_dir() / "launch" / "local.yaml").string() +
                            "\nepisodes: 3\nseeds: [4]\n"
                            "sweep: {key: scenario.sizes.airs_elements, values: [8]}\n"
                            "schemes: [{name: r, overrides: {short_agent_node.policy: random}}]\n");
  const ExpandedPlan x = expand(load_plan(tmp / "p.yaml"), "");
  ASSERT_EQ(x.runs.size(), 1u);
  write(tmp / "elsewhere" / "derived.yaml", x.runs[0].launch_yaml);
  const airs::launch::LaunchConfig c = airs::launch::load_launch(tmp / "elsewhere" / "derived.yaml", {});
  EXPECT_EQ(c.episodes, 3);
  EXPECT_EQ(c.resolved["scenario"]["seed"].as<int>(), 4);
  EXPECT_EQ(c.resolved["scenario"]["sizes"]["airs_elements"].as<int>(), 8);
  EXPECT_EQ(c.resolved["short_agent_node"]["policy"].as<std::string>(), "random");
  EXPECT_EQ(c.profiles, (source_dir() / "launch" / "dds_profiles.xml").lexically_normal());
  // A scenario typo is caught before anything runs, naming the key.
  write(tmp / "bad.yaml", "base: " + (source_dir() / "launch" / "local.yaml").string() +
                              "\nepisodes: 3\nseeds: 1\nschemes: [{name: r, overrides: {scenario.sizes.airs_elementz: 8}}]\n");
  write(tmp / "elsewhere" / "bad_derived.yaml", expand(load_plan(tmp / "bad.yaml"), "").runs[0].launch_yaml);
  const std::string msg = config_error([&] { airs::launch::load_launch(tmp / "elsewhere" / "bad_derived.yaml", {}); });
  EXPECT_NE(msg.find("airs_elementz"), std::string::npos) << msg;
  fs::remove_all(tmp);
}

// ---- what is on disk -------------------------------------------------------------

class RunStateTest : public SweepTest {
 protected:
  void SetUp() override {
    SweepTest::SetUp();
    x_ = expand(plan(kPlan), "quick");
    run_ = x_.runs[0];
    out_ = dir_ / "out";
  }
  // A complete run as airs_launch leaves it.
  void finish(const RunSpec& r, int exit_code = 0, int episodes = -1) {
    if (episodes < 0) episodes = r.episodes;
    write(out_ / r.rel_launch(), r.launch_yaml);
    write(out_ / r.rel_log(), "launcher output\n");
    write(out_ / r.rel_dir / "run.yaml", "status: " + std::string(exit_code == 0 ? "ok" : "interrupted") +
                                             "\nexit_code: " + std::to_string(exit_code) + "\nwall_s: 12.5\n");
    std::string csv = "episode,reward,mean_sum_utility\n";
    for (int e = 0; e < episodes; ++e) csv += std::to_string(e) + ",1.5,2e6\n";
    write(out_ / r.rel_dir / "metrics" / "episodes_actor0.csv", csv);
  }
  ExpandedPlan x_;
  RunSpec run_;
  fs::path out_;
};

TEST_F(RunStateTest, NothingOnDiskIsNew) { EXPECT_EQ(inspect(out_, run_).state, DiskState::kNew); }

TEST_F(RunStateTest, AFinishedRunIsDone) {
  finish(run_);
  const Inspection i = inspect(out_, run_);
  EXPECT_EQ(i.state, DiskState::kDone) << i.why;
  EXPECT_DOUBLE_EQ(i.wall_s, 12.5);
  EXPECT_EQ(episodes_written(out_ / run_.rel_dir), run_.episodes);
  EXPECT_EQ(inspect(out_, x_.runs[1]).state, DiskState::kNew) << "another run is not affected";
}

TEST_F(RunStateTest, WithoutRunYamlItIsPartial) {
  finish(run_);
  fs::remove(out_ / run_.rel_dir / "run.yaml");
  const Inspection i = inspect(out_, run_);
  EXPECT_EQ(i.state, DiskState::kPartial);
  EXPECT_NE(i.why.find("run.yaml"), std::string::npos);
}

TEST_F(RunStateTest, OnlyTheLaunchFileIsPartial) {
  write(out_ / run_.rel_launch(), run_.launch_yaml);
  EXPECT_EQ(inspect(out_, run_).state, DiskState::kPartial);
}

TEST_F(RunStateTest, AnInterruptedRunIsPartial) {
  finish(run_, 130);
  const Inspection i = inspect(out_, run_);
  EXPECT_EQ(i.state, DiskState::kPartial);
  EXPECT_NE(i.why.find("130"), std::string::npos) << i.why;
}

TEST_F(RunStateTest, MissingEpisodesArePartial) {
  finish(run_, 0, run_.episodes - 1);
  const Inspection i = inspect(out_, run_);
  EXPECT_EQ(i.state, DiskState::kPartial);
  EXPECT_NE(i.why.find("episodes_actor0.csv"), std::string::npos) << i.why;
}

TEST_F(RunStateTest, EveryActorNeedsItsMetrics) {
  RunSpec two = run_;
  two.actors = 2;
  finish(two);
  EXPECT_EQ(inspect(out_, two).state, DiskState::kPartial);
  fs::copy_file(out_ / two.rel_dir / "metrics" / "episodes_actor0.csv", out_ / two.rel_dir / "metrics" / "episodes_actor1.csv");
  EXPECT_EQ(inspect(out_, two).state, DiskState::kDone);
}

TEST_F(RunStateTest, AnotherLaunchFileIsChanged) {
  finish(run_);
  RunSpec changed = run_;
  changed.launch_yaml += "# another base\n";
  EXPECT_EQ(inspect(out_, changed).state, DiskState::kChanged);
  fs::remove(out_ / run_.rel_launch());
  EXPECT_EQ(inspect(out_, run_).state, DiskState::kChanged);
}

TEST_F(RunStateTest, CleanRemovesOnlyThatRun) {
  finish(run_, 130);
  finish(x_.runs[1]);
  clean(out_, run_);
  EXPECT_FALSE(fs::exists(out_ / run_.rel_dir));
  EXPECT_FALSE(fs::exists(out_ / run_.rel_launch()));
  EXPECT_FALSE(fs::exists(out_ / run_.rel_log()));
  EXPECT_EQ(inspect(out_, run_).state, DiskState::kNew);
  EXPECT_EQ(inspect(out_, x_.runs[1]).state, DiskState::kDone);
}

TEST_F(RunStateTest, SweepYamlListsEveryRun) {
  std::vector<RunRecord> rec(x_.runs.size());
  rec[0].status = RunStatus::kSkipped;
  rec[0].wall_s = 3.5;
  rec[0].exit_code = 0;
  rec[1].status = RunStatus::kFailed;
  rec[1].exit_code = 1;
  rec[1].note = "env_node failed";
  const YAML::Node y = YAML::Load(sweep_yaml(x_, rec, "failed", 10.0));
  EXPECT_EQ(y["state"].as<std::string>(), "failed");
  EXPECT_EQ(y["runs_total"].as<int>(), 2);
  EXPECT_EQ(y["counts"]["skipped"].as<int>(), 1);
  EXPECT_EQ(y["counts"]["failed"].as<int>(), 1);
  EXPECT_EQ(y["runs"][0]["dir"].as<std::string>(), run_.rel_dir.string());
  EXPECT_EQ(y["runs"][0]["status"].as<std::string>(), "skipped");
  EXPECT_DOUBLE_EQ(y["runs"][0]["wall_s"].as<double>(), 3.5);
  EXPECT_EQ(y["runs"][1]["note"].as<std::string>(), "env_node failed");
}

// ---- ETA -------------------------------------------------------------------------

TEST(Eta, FromFinishedRunDurations) {
  // Mean 10 s; one running for 4 s (6 s left), 3 pending (30 s), two jobs.
  EXPECT_DOUBLE_EQ(eta_s({8.0, 12.0}, {RunningRun{4.0, 1, 10}}, 3, 2), (6.0 + 30.0) / 2);
  // A run past the mean counts as 0 left.
  EXPECT_DOUBLE_EQ(eta_s({10.0}, {RunningRun{25.0, 1, 10}}, 1, 1), 10.0);
  EXPECT_DOUBLE_EQ(eta_s({10.0}, {}, 0, 2), 0.0);
}

TEST(Eta, FromThePaceOfRunningRunsBeforeAnyFinished) {
  // 5 s for 1 of 4 episodes: 20 s per run, 15 s left, plus 2 pending runs.
  EXPECT_DOUBLE_EQ(eta_s({}, {RunningRun{5.0, 1, 4}}, 2, 1), 15.0 + 40.0);
  EXPECT_LT(eta_s({}, {RunningRun{5.0, 0, 4}}, 2, 1), 0.0) << "no episode yet: unknown";
  EXPECT_EQ(format_duration(-1), "?");
  EXPECT_EQ(format_duration(65), "1m05s");
  EXPECT_EQ(format_duration(3725), "1h02m");
}

// ---- statistics ----------------------------------------------------------------

// P(T <= q) for Student's t with df degrees of freedom, by Simpson's rule on the density.
double t_cdf(double q, int df) {
  const double nu = df;
  const double c = std::exp(std::lgamma((nu + 1) / 2) - std::lgamma(nu / 2)) / std::sqrt(nu * M_PI);
  const auto f = [&](double x) { return c * std::pow(1 + x * x / nu, -(nu + 1) / 2); };
  const int n = 20000;
  const double h = q / n;
  double s = f(0) + f(q);
  for (int i = 1; i < n; ++i) s += f(i * h) * (i % 2 == 1 ? 4 : 2);
  return 0.5 + s * h / 3;
}

TEST(Stats, TQuantileMatchesTheDensity) {
  for (int df : {1, 2, 3, 4, 5, 7, 10, 15, 20, 29, 30, 31, 40, 60, 100, 1000}) {
    EXPECT_NEAR(t_cdf(t_quantile_975(df), df), 0.975, 2e-6) << "df " << df;
  }
  EXPECT_NEAR(t_quantile_975(100000), 1.959963984540054, 1e-4);
}

TEST(Stats, EstimateIsMeanAndStudentHalfWidth) {
  const Estimate e = estimate({1.0, 3.0});
  EXPECT_EQ(e.n, 2);
  EXPECT_DOUBLE_EQ(e.mean, 2.0);
  EXPECT_NEAR(e.ci95, 12.706204736174698 * std::sqrt(2.0) / std::sqrt(2.0), 1e-12);  // s = sqrt(2)
  const Estimate one = estimate({4.0});
  EXPECT_EQ(one.n, 1);
  EXPECT_DOUBLE_EQ(one.ci95, 0.0);
  EXPECT_EQ(estimate({}).n, 0);
}

TEST(Stats, FinalWindow) {
  FinalWindow w;
  EXPECT_EQ(w.count(600), 10);
  EXPECT_EQ(w.count(3), 3);
  EXPECT_EQ(w.count(0), 0);
  w.last_percent = 10;
  EXPECT_EQ(w.count(600), 60);
  EXPECT_EQ(w.count(5), 1);
  EXPECT_EQ(w.count(15), 2);
}

TEST_F(RunStateTest, AggregatesFinishedRunsOverSeeds) {
  // Two schemes x one value x three seeds; scheme a's reward in episode e of
  // seed s is s + e, scheme b's is 10; seed 3 of b is unfinished.
  write(dir_ / "plans" / "agg.yaml",
        "base: ../launch/base.yaml\nepisodes: 4\nseeds: [1, 2, 3]\n"
        "sweep: {key: scenario.sizes.airs_elements, name: N_A, values: [16]}\n"
        "schemes: [{name: a}, {name: b}]\n");
  const ExpandedPlan x = expand(load_plan(dir_ / "plans" / "agg.yaml"), "");
  write(out_ / "plan.yaml", expanded_plan_yaml(x));
  for (const RunSpec& r : x.runs) {
    if (r.scheme == "b" && r.seed == 3) {
      write(out_ / r.rel_dir / "metrics" / "episodes_actor0.csv", "episode,reward,energy\n0,99,99\n");
      continue;
    }
    write(out_ / r.rel_dir / "run.yaml", "exit_code: 0\n");
    std::string csv = "episode,reward,energy\n";
    for (int e = 0; e < 4; ++e) {
      const double reward = r.scheme == "a" ? static_cast<double>(r.seed + e) : 10.0;
      csv += std::to_string(e) + "," + std::to_string(reward) + ",0.5\n";
    }
    write(out_ / r.rel_dir / "metrics" / "episodes_actor0.csv", csv);
  }
  AggregateOptions opt;
  opt.window.last_episodes = 2;
  const AggregateResult res = aggregate(out_, dir_ / "res", opt);
  EXPECT_EQ(res.runs_used, 5);
  ASSERT_EQ(res.runs_missing.size(), 1u);
  EXPECT_EQ(res.runs_missing[0], "b/N_A=16/seed3");
  EXPECT_EQ(res.metrics, (std::vector<std::string>{"reward", "energy"}));
  EXPECT_TRUE(res.numeric_values);

  // Curves: episode 1 of a: seeds give 2, 3, 4 -> mean 3, s = 1.
  std::ifstream curves(dir_ / "res" / "curves_reward_N_A=16.csv");
  std::string header, row0, row1;
  std::getline(curves, header);
  std::getline(curves, row0);
  std::getline(curves, row1);
  EXPECT_EQ(header, "episode,a_mean,a_ci95,a_n,b_mean,b_ci95,b_n");
  double ep, am, aci, an, bm, bci, bn;
  ASSERT_EQ(std::sscanf(row1.c_str(), "%lf,%lf,%lf,%lf,%lf,%lf,%lf", &ep, &am, &aci, &an, &bm, &bci, &bn), 7) << row1;
  EXPECT_EQ(ep, 1);
  EXPECT_NEAR(am, 3.0, 1e-9);
  EXPECT_NEAR(aci, t_quantile_975(2) * 1.0 / std::sqrt(3.0), 1e-8);
  EXPECT_EQ(an, 3);
  EXPECT_NEAR(bm, 10.0, 1e-9);
  EXPECT_NEAR(bci, 0.0, 1e-12);
  EXPECT_EQ(bn, 2);

  // Final: per run the mean of the last 2 episodes (s + 2.5), then over seeds: 4.5, s = 1.
  std::ifstream fin(dir_ / "res" / "final_reward.csv");
  std::getline(fin, header);
  std::getline(fin, row0);
  EXPECT_EQ(header, "N_A,a_mean,a_ci95,a_n,b_mean,b_ci95,b_n");
  double v;
  ASSERT_EQ(std::sscanf(row0.c_str(), "%lf,%lf,%lf,%lf,%lf,%lf,%lf", &v, &am, &aci, &an, &bm, &bci, &bn), 7) << row0;
  EXPECT_EQ(v, 16);
  EXPECT_NEAR(am, 4.5, 1e-9);
  EXPECT_NEAR(aci, t_quantile_975(2) / std::sqrt(3.0), 1e-8);
  EXPECT_NEAR(bm, 10.0, 1e-9);
  EXPECT_EQ(res.final_episodes, 2);
  EXPECT_TRUE(fs::exists(dir_ / "res" / "final_energy.csv"));
  EXPECT_TRUE(fs::exists(dir_ / "res" / "summary.csv"));
}

TEST_F(SweepTest, MalformedEpisodeCsvIsNamed) {
  write(dir_ / "e.csv", "episode,reward\n0,1\n1,x\n");
  try {
    read_episode_csv(dir_ / "e.csv");
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("e.csv:3"), std::string::npos) << e.what();
  }
  write(dir_ / "f.csv", "episode,reward\n0,1,2\n");
  EXPECT_THROW(read_episode_csv(dir_ / "f.csv"), std::runtime_error);
  write(dir_ / "g.csv", "reward\n1\n");
  EXPECT_THROW(read_episode_csv(dir_ / "g.csv"), std::runtime_error);
}

}  // namespace
