// learn::Learner (learner.hpp), the learner node's cores together, without a
// trainer (no LibTorch is run): set-up from a launch file, the intake of each
// input once, checkpoints between episodes only, the summary, and a resume.
#include <gtest/gtest.h>
#include <spdlog/logger.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "airs/config/error.hpp"
#include "airs/config/launch_file.hpp"
#include "airs/learn/learner.hpp"

namespace {

using namespace airs::learn;
namespace fs = std::filesystem;

class LearnerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("airs_learner_test_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    file_ = (dir_ / "launch.yaml").string();
    std::ofstream(file_) << "launcher: {actors: 1}\nenv_node: {mode: lockstep}\n"
                            "learner: {checkpoint_every_episodes: 1, checkpoint_min_interval_s: 0}\n";
    root_ = airs::config::resolve_launch_file(file_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  Learner::Options options(int actors, bool resume) const { return {file_, dir_.string(), actors, resume}; }

  // Feeds episode `e` of actor 0 up to (not including) short interval
  // `stop` of its last long interval (stop == J: the whole episode), calling
  // after_input() after each input as the node does.
  void feed(Learner& l, int e, int stop) {
    const int J = sc_.config().short_per_long, I = sc_.config().long_per_episode;
    for (int i = 0; i < I; ++i) {
      for (int j = 0; j < J; ++j) {
        if (i == I - 1 && j == stop) return;
        ShortStepIn in;
        in.state.assign(4, 0.25f * static_cast<float>(j));
        in.action = {0.5f};
        in.reward = -1.0f;
        in.episode_end = i == I - 1 && j == J - 1;
        const SampleKey k{0, static_cast<std::uint64_t>((e * I + i) * J + j) + 1, e, i, j};
        ASSERT_TRUE(l.step_outcome(k, in));
        EXPECT_FALSE(l.step_outcome(k, in)) << "a duplicate must not be taken";
        EXPECT_TRUE(l.after_input(std::chrono::steady_clock::now()).empty()) << "nothing is trained";
      }
      LongStepIn lin;
      lin.action = i;
      lin.reward = -2.0f;
      lin.episode_end = i == I - 1;
      ASSERT_TRUE(l.long_outcome({0, static_cast<std::uint64_t>(e * I + i) + 1, e, i, 0}, lin));
      l.after_input(std::chrono::steady_clock::now());
    }
  }

  fs::path dir_;
  std::string file_;
  YAML::Node root_;
  const airs::env::Scenario sc_{airs::env::ScenarioConfig{}};
  spdlog::logger log_{"learner_test"};  // no sinks
};

TEST_F(LearnerTest, TakesInputsOnceAndCheckpointsBetweenEpisodes) {
  Learner l(options(1, false), root_, sc_, log_);
  EXPECT_FALSE(l.training());
  EXPECT_FALSE(l.gated()) << "no trainer: nothing to wait for";
  EXPECT_EQ(l.training_label(), "");
  EXPECT_TRUE(l.current_publications().empty());
  EXPECT_EQ(l.config().checkpoint_every_episodes, 1);

  feed(l, 0, sc_.config().short_per_long);
  EXPECT_EQ(l.episodes_done(), 1u);
  EXPECT_EQ(l.checkpoints().written(), 1u) << "due at the first episode boundary";
  EXPECT_TRUE(l.between_episodes(0));
  EXPECT_FALSE(l.between_episodes(1)) << "an input held in the gate";

  feed(l, 1, 2);  // into episode 1
  EXPECT_EQ(l.episodes_done(), 1u);
  EXPECT_FALSE(l.between_episodes(0));
  EXPECT_EQ(l.checkpoints().written(), 1u) << "none inside an episode";

  const auto fields = l.summary_fields(1.0);
  std::vector<std::string> keys;
  for (const auto& f : fields) keys.push_back(f.first);
  EXPECT_EQ(keys, (std::vector<std::string>{"actors", "checkpoints", "weights_rewritten"}));
  EXPECT_EQ(fields[1].second.rfind("{written: 1, ms_total: ", 0), 0u) << fields[1].second;
  EXPECT_EQ(fields[2].second, "0");
}

TEST_F(LearnerTest, ResumesTheIntakeOfItsOwnRunOnly) {
  const int J = sc_.config().short_per_long, I = sc_.config().long_per_episode;
  {
    Learner l(options(1, false), root_, sc_, log_);
    feed(l, 0, J);
    feed(l, 1, 3);  // not in the checkpoint
  }
  Learner r(options(1, true), root_, sc_, log_);
  EXPECT_EQ(r.intake().episodes_done(), 1u);
  EXPECT_EQ(r.intake().total_steps(), static_cast<std::uint64_t>(I * J));
  EXPECT_TRUE(r.between_episodes(0));
  ShortStepIn in;
  in.state.assign(4, 0.0f);
  in.action = {0.5f};
  EXPECT_FALSE(r.step_outcome({0, 1, 0, 0, 0}, in)) << "episode 0 was taken before the checkpoint";
  EXPECT_TRUE(r.step_outcome({0, static_cast<std::uint64_t>(I * J) + 1, 1, 0, 0}, in));
  EXPECT_THROW({ Learner other(options(2, true), root_, sc_, log_); }, airs::config::ConfigError)
      << "another run (2 actors)";
}

}  // namespace
