// Run state on disk (airs_state, the resume checks of airs_launch, the
// metrics and checkpoint writers): CRC-32 of any length, whole-or-nothing
// writes on a full disk, the checkpoint manifest and what it vouches for, the
// run's fingerprint, the metrics files against a checkpoint, the run
// directory lock, and the exit codes that keep the launcher from restarting
// a node into the same deterministic failure. No process is started.
#include <fcntl.h>
#include <sys/mount.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <random>
#include <system_error>

#include <gtest/gtest.h>

#include "airs/config/exit_codes.hpp"
#include "airs/dds/node.hpp"
#include "airs/env/config.hpp"
#include "airs/env/metrics.hpp"
#include "airs/learn/checkpoint.hpp"
#include "airs/state/files.hpp"
#include "airs/state/manifest.hpp"
#include "resume.hpp"
#include "run_report.hpp"

namespace {

namespace fs = std::filesystem;
using airs::state::StateError;

std::string slurp(const fs::path& p) { return airs::state::read_file(p); }
void put(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary) << text;
}

// A fresh directory under the system temp dir, removed afterwards.
class TempDir {
 public:
  TempDir() {
    std::random_device rd;
    path_ = fs::temp_directory_path() / ("airs_state_test_" + std::to_string(::getpid()) + "_" + std::to_string(rd()));
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

// Every file below `dir` with its bytes (a directory byte-identical = equal maps).
std::map<std::string, std::string> snapshot(const fs::path& dir) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    out[fs::relative(e.path(), dir).string()] = e.is_regular_file() ? slurp(e.path()) : "<dir>";
  }
  return out;
}

bool has_tmp_files(const fs::path& dir) {
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (e.path().extension() == ".tmp") return true;
  }
  return false;
}

// ---- CRC-32 ---------------------------------------------------------------

TEST(Crc32, CheckValueAndIncremental) {
  const std::string s = "123456789";
  EXPECT_EQ(airs::state::crc32(s), 0xcbf43926u);  // the CRC-32/ISO-HDLC check value
  const std::uint32_t part = airs::state::crc32(airs::state::ByteSpan(s.data(), 4));
  EXPECT_EQ(airs::state::crc32(airs::state::ByteSpan(s.data() + 4, 5), part), 0xcbf43926u);
  EXPECT_EQ(airs::state::crc32(std::string()), 0u);
}

TEST(Crc32, OfFilePrefix) {
  TempDir t;
  put(t.path() / "f", "123456789tail");
  EXPECT_EQ(airs::state::crc32_of_file(t.path() / "f", 9), 0xcbf43926u);
  EXPECT_THROW(airs::state::crc32_of_file(t.path() / "f", 100), StateError);
  EXPECT_THROW(airs::state::crc32_of_file(t.path() / "missing", 1), StateError);
}

TEST(AtomicFile, TracksTheLengthAndCrcOfWhatItWrote) {
  TempDir t;
  const fs::path p = t.path() / "learner.ckpt";
  {
    airs::state::AtomicFile f(p);
    f.write(std::string("head"));
    const std::string payload(10000, 'p');
    f.write(payload, airs::state::crc32(payload));  // a CRC computed by the caller
    f.write(std::string("tail"));
    EXPECT_FALSE(fs::exists(p));  // nothing until commit()
    f.commit();
    EXPECT_EQ(f.bytes(), 10008u);
    EXPECT_EQ(f.crc(), airs::state::crc32(slurp(p)));
  }
  EXPECT_FALSE(has_tmp_files(t.path()));
  {
    airs::state::AtomicFile f(p);
    f.write(std::string("never committed"));
  }
  EXPECT_EQ(slurp(p).size(), 10008u);
  EXPECT_FALSE(has_tmp_files(t.path()));
}

// ---- writers on a full disk -------------------------------------------------

TEST(Writers, DevFullGivesEnospcNamingTheFile) {
  const int fd = ::open("/dev/full", O_WRONLY | O_CLOEXEC);
  if (fd < 0) GTEST_SKIP() << "no /dev/full";
  try {
    airs::state::write_all(fd, std::string(100, 'x'), "run.yaml");
    ADD_FAILURE() << "no error";
  } catch (const StateError& e) {
    EXPECT_STREQ(e.what(), "cannot write run.yaml: No space left on device");
  }
  ::close(fd);
}

// A 256 kB tmpfs (root only: skipped otherwise), filled up on request.
class FullDisk : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = tmp_.path() / "disk";
    fs::create_directories(dir_);
    if (::mount("tmpfs", dir_.c_str(), "tmpfs", 0, "size=256k") != 0) {
      GTEST_SKIP() << "cannot mount a tmpfs (needs root): " << std::strerror(errno);
    }
    mounted_ = true;
  }
  void TearDown() override {
    if (mounted_) ::umount2(dir_.c_str(), MNT_DETACH);
  }
  // Writes a filler file until the tmpfs is full.
  void fill() {
    std::FILE* f = std::fopen((dir_ / "filler").c_str(), "wb");
    ASSERT_NE(f, nullptr);
    const std::string block(4096, 'f');
    while (std::fwrite(block.data(), 1, block.size(), f) == block.size() && std::fflush(f) == 0) {
    }
    std::fclose(f);
  }
  void expect_enospc(const std::function<void()>& write, const std::string& file, bool no_tmp_left = true) {
    try {
      write();
      ADD_FAILURE() << "writing " << file << " on a full disk did not fail";
    } catch (const StateError& e) {
      EXPECT_EQ(std::string(e.what()), "cannot write " + (dir_ / file).string() + ": No space left on device");
    }
    if (no_tmp_left) {
      EXPECT_FALSE(has_tmp_files(dir_)) << "a .tmp file was left behind";
    }
  }
  TempDir tmp_;
  fs::path dir_;
  bool mounted_ = false;
};

TEST_F(FullDisk, AtomicWritersLeaveThePreviousFile) {
  // Each writer of run state: the previous good file stays as it was.
  const std::vector<std::uint8_t> payload(1000, 7);
  airs::launch::RunReport report;
  const std::vector<std::pair<std::string, std::function<void()>>> writers = {
      {"config.yaml", [&] { airs::state::write_file_atomic(dir_ / "config.yaml", std::string(50000, 'c')); }},
      {"learner.ckpt", [&] { airs::learn::write_checkpoint((dir_ / "learner.ckpt").string(), payload); }},
      {"run.yaml", [&] { airs::launch::write_run_yaml(dir_ / "run.yaml", report, {}); }},
      {"learner_summary.yaml", [&] {
         airs::dds::write_summary((dir_ / "learner_summary.yaml").string(), {{"filler", std::string(300000, 's')}},
                                  airs::dds::RejectCounter());
       }},
  };
  for (const auto& [file, write] : writers) put(dir_ / file, "previous " + file);
  fill();
  for (const auto& [file, write] : writers) {
    SCOPED_TRACE(file);
    expect_enospc(write, file);
    EXPECT_EQ(slurp(dir_ / file), "previous " + file);
  }
}

TEST_F(FullDisk, MetricsRowsFailLoudly) {
  airs::env::RunMetrics m;
  m.open((dir_ / "metrics").string(), 0);
  fill();
  airs::env::Clock c;
  airs::env::ShortAction a;
  a.offload_ratio = Eigen::VectorXd::Constant(2, 0.5);
  airs::env::Outcome out;
  for (auto* v : {&out.utility, &out.energy_j, &out.sinr, &out.rate_bps, &out.penalty}) *v = Eigen::VectorXd::Ones(2);
  try {
    for (int i = 0; i < 2000; ++i) m.step(c, 0, a, out, 0);  // more than the stdio buffer
    m.end_episode(0);
    ADD_FAILURE() << "metrics rows on a full disk did not fail";
  } catch (const StateError& e) {
    EXPECT_NE(std::string(e.what()).find("metrics/steps_actor0.csv: No space left on device"), std::string::npos) << e.what();
  }
}

TEST_F(FullDisk, CheckpointPairKeepsThePreviousPair) {
  // learner.ckpt and learner.yaml are written and synced before either is
  // renamed: a full disk while writing the manifest leaves both old files.
  put(dir_ / "learner.ckpt", "old ckpt");
  put(dir_ / "learner.yaml", "old manifest");
  std::optional<airs::state::AtomicFile> ck;
  ck.emplace(dir_ / "learner.ckpt");
  airs::learn::write_checkpoint(*ck, std::vector<std::uint8_t>(100, 1));
  fill();
  expect_enospc([&] {
    airs::state::AtomicFile meta(dir_ / "learner.yaml");
    meta.write(std::string(300000, 'm'));
    ck->sync();
    meta.sync();
    ck->commit();
    meta.commit();
  }, "learner.yaml", /*no_tmp_left=*/false);
  ck.reset();  // the checkpoint's own .tmp goes with it
  EXPECT_EQ(slurp(dir_ / "learner.ckpt"), "old ckpt");
  EXPECT_EQ(slurp(dir_ / "learner.yaml"), "old manifest");
  EXPECT_FALSE(has_tmp_files(dir_));
}

TEST(Writers, NodeSummaryIsWholeAndLeavesNoTmp) {
  TempDir t;
  const fs::path p = t.path() / "env_node_0_summary.yaml";
  airs::dds::write_summary(p.string(), {{"steps", "10"}, {"wall_s", "1.5"}}, airs::dds::RejectCounter());
  const std::string text = slurp(p);
  EXPECT_EQ(text.rfind("steps: 10\nwall_s: 1.5\nrejected: 0\nrejected_by_kind: {", 0), 0u) << text;
  EXPECT_NE(text.find("\npeak_rss_kb: "), std::string::npos) << text;
  EXPECT_FALSE(has_tmp_files(t.path()));
  // A directory that does not exist: one line naming the file.
  try {
    airs::dds::write_summary((t.path() / "nope" / "s.yaml").string(), {}, airs::dds::RejectCounter());
    ADD_FAILURE() << "no error";
  } catch (const StateError& e) {
    EXPECT_EQ(std::string(e.what()), "cannot write " + (t.path() / "nope" / "s.yaml").string() + ": No such file or directory");
  }
}

// ---- exit codes: what the launcher restarts -----------------------------------

TEST(ExitCodes, DeterministicFailuresAreNotRestartable) {
  namespace cfg = airs::config;
  const auto fs_error = [](int err) {
    return fs::filesystem_error("create_directories", "RUN/metrics", std::error_code(err, std::generic_category()));
  };
  struct Case {
    const char* what;
    std::function<void()> raise;
    int code;
  };
  const std::vector<Case> cases = {
      {"ConfigError", [] { throw airs::config::ConfigError("learning.exploration_states: must be >= 1"); }, cfg::kExitUsage},
      {"StateError (ENOSPC)", [] { throw StateError("cannot write RUN/run.yaml: No space left on device"); }, cfg::kExitNoRestart},
      {"StateError (corrupt)", [] { throw StateError("RUN/checkpoints/learner.yaml: checksum mismatch"); }, cfg::kExitNoRestart},
      {"filesystem_error ENOSPC", [&] { throw fs_error(ENOSPC); }, cfg::kExitNoRestart},
      {"filesystem_error EDQUOT", [&] { throw fs_error(EDQUOT); }, cfg::kExitNoRestart},
      {"system_error ENOSPC", [] { throw std::system_error(ENOSPC, std::system_category(), "write"); }, cfg::kExitNoRestart},
      {"filesystem_error EIO", [&] { throw fs_error(EIO); }, cfg::kExitFailed},
      {"filesystem_error ENOENT", [&] { throw fs_error(ENOENT); }, cfg::kExitFailed},
      {"runtime_error", [] { throw std::runtime_error("no short action within 30 s"); }, cfg::kExitFailed},
      {"bad_alloc", [] { throw std::bad_alloc(); }, cfg::kExitFailed},
  };
  for (const Case& c : cases) {
    try {
      c.raise();
      ADD_FAILURE() << c.what << ": nothing thrown";
    } catch (const std::exception& e) {
      EXPECT_EQ(airs::dds::exit_code_for(e), c.code) << c.what;
    }
  }
  // The codes the launcher does not restart are exactly these two.
  EXPECT_EQ(cfg::kExitUsage, 2);
  EXPECT_EQ(cfg::kExitNoRestart, 3);
}

// ---- the checkpoint manifest -------------------------------------------------

// A run directory with a checkpoint as the learner writes it: learner.ckpt,
// the VAE store (2 rows of 4 floats, then 1 more written after the
// checkpoint), the manifest, config.yaml and the metrics of `episodes`
// episodes (+ a partial row of the next, as a killed env leaves it).
struct RunDir {
  static constexpr int kJ = 2, kI = 3;
  explicit RunDir(const fs::path& root, int episodes = 2) : dir(root / "run") {
    fs::create_directories(dir / "checkpoints");
    const std::vector<std::uint8_t> payload(333, 5);
    airs::learn::write_checkpoint((dir / "checkpoints" / "learner.ckpt").string(), payload);
    std::string store(2 * 4 * sizeof(float), '\x11');
    put(dir / "learner" / "vae_states.f32", store + std::string(16, '\x22'));
    config = "launcher: {actors: 1, mode: lockstep, episodes: 2, domain: 3}\n"
             "scenario: {seed: 9, radio: {bandwidth_hz: 2.0e6}}\n"
             "env_node: {mode: lockstep, episodes: 2}\nlearning: {exploration_states: 30}\n";
    put(dir / "config.yaml", "# Resolved by airs_launch (run id 1).\n" + config);
    m.episodes_done = static_cast<std::uint64_t>(episodes);
    m.episodes_per_actor = {static_cast<std::uint64_t>(episodes)};
    m.steps = static_cast<std::uint64_t>(episodes * kI * kJ);
    m.run = {airs::state::config_fingerprint_of_text(config, "config"), 1, "lockstep"};
    const auto ckpt = dir / "checkpoints" / "learner.ckpt";
    m.files = {{"checkpoints/learner.ckpt", fs::file_size(ckpt), airs::state::crc32(slurp(ckpt)), false},
               {"learner/vae_states.f32", store.size(), airs::state::crc32(store), true}};
    put(dir / "checkpoints" / "learner.yaml", m.to_text());
    std::string steps = "episode,long_index,short_index,airs_grid_index,reward,sum_utility,sum_energy_j,mean_sinr,"
                        "mean_rate_bps,mean_offload_ratio,deadline_met,policy_version\n";
    std::string eps = "episode,reward,mean_step_reward,mean_sum_utility,mean_sum_energy_j,mean_sinr,deadline_met_fraction\n";
    for (int e = 0; e < episodes; ++e) {
      for (int k = 0; k < kI * kJ; ++k) {
        steps += std::to_string(e) + "," + std::to_string(k / kJ) + "," + std::to_string(k % kJ) + ",7,0.5,1,2,3,4,0.5,1,0\n";
      }
      eps += std::to_string(e) + ",3,0.5,1,2,3,1\n";
    }
    put(dir / "metrics" / "steps_actor0.csv", steps + std::to_string(episodes) + ",0,0,7,0.");
    put(dir / "metrics" / "episodes_actor0.csv", eps);
  }
  airs::launch::LaunchConfig launch(const std::string& cfg) const {
    airs::launch::LaunchConfig c;
    c.episodes = 4;
    c.nodes.push_back({"env_node", "", "serve", true, false, {}, 0});
    c.short_per_long = kJ;
    c.long_per_episode = kI;
    const YAML::Node n = YAML::Load(cfg);
    c.actors = n["launcher"]["actors"].as<int>();
    c.mode = n["launcher"]["mode"].as<std::string>();
    return c;
  }
  fs::path dir;
  std::string config;
  airs::state::CheckpointManifest m;
};

TEST(Manifest, RoundTrip) {
  TempDir t;
  RunDir r(t.path());
  const auto got = airs::state::read_verified_manifest(r.dir);
  ASSERT_TRUE(got.has_value());
  EXPECT_EQ(got->episodes_done, 2u);
  EXPECT_EQ(got->whole_episodes(), 2u);
  EXPECT_EQ(got->run.fingerprint, r.m.run.fingerprint);
  EXPECT_EQ(got->files.size(), 2u);
  EXPECT_EQ(got->to_text(), r.m.to_text());
  EXPECT_NE(r.m.to_text().find("episodes_done: 2\n"), std::string::npos);
}

// One change to a run directory and the line that must refuse it.
struct Corruption {
  const char* what;
  std::function<void(const fs::path&)> change;
  const char* expected;
};

std::string flip_at(std::string s, std::size_t at) {
  s[at % s.size()] = static_cast<char>(s[at % s.size()] ^ 0x10);
  return s;
}
void rewrite(const fs::path& p, const std::function<std::string(std::string)>& f) { put(p, f(slurp(p))); }
std::string replace_once(std::string s, const std::string& a, const std::string& b) {
  const auto at = s.find(a);
  if (at != std::string::npos) s.replace(at, a.size(), b);
  return s;
}

const std::vector<Corruption>& checkpoint_corruptions() {
  static const std::vector<Corruption> v = {
      {"episodes_done edited", [](const fs::path& d) {
         rewrite(d / "checkpoints/learner.yaml", [](std::string s) { return replace_once(s, "episodes_done: 2", "episodes_done: 1"); });
       }, "learner.yaml: checksum mismatch"},
      {"manifest of an older version", [](const fs::path& d) {
         put(d / "checkpoints/learner.yaml", "# The state learner.ckpt holds (written with it).\nepisodes_done: 2\nsteps: 12\n");
       }, "learner.yaml: no crc32 line at the end"},
      {"manifest cut", [](const fs::path& d) {
         rewrite(d / "checkpoints/learner.yaml", [](std::string s) { return s.substr(0, s.size() / 2); });
       }, "learner.yaml: no crc32 line"},
      {"no manifest beside learner.ckpt", [](const fs::path& d) { fs::remove(d / "checkpoints/learner.yaml"); },
       "no checkpoint manifest beside learner.ckpt"},
      {"a byte of learner.ckpt flipped", [](const fs::path& d) {
         rewrite(d / "checkpoints/learner.ckpt", [](std::string s) { return flip_at(s, 100); });
       }, "learner.ckpt: checksum mismatch"},
      {"learner.ckpt cut", [](const fs::path& d) {
         rewrite(d / "checkpoints/learner.ckpt", [](std::string s) { return s.substr(0, 200); });
       }, "learner.ckpt: 200 bytes, the checkpoint recorded"},
      {"a byte of the VAE store flipped", [](const fs::path& d) {
         rewrite(d / "learner/vae_states.f32", [](std::string s) { return flip_at(s, 5); });
       }, "vae_states.f32: checksum mismatch"},
      {"the VAE store cut", [](const fs::path& d) {
         rewrite(d / "learner/vae_states.f32", [](std::string s) { return s.substr(0, 20); });
       }, "vae_states.f32: 20 bytes, the checkpoint recorded 32 (truncated)"},
      {"the VAE store gone", [](const fs::path& d) { fs::remove(d / "learner/vae_states.f32"); },
       "vae_states.f32: missing"},
  };
  return v;
}

TEST(Manifest, EveryCorruptionIsRefusedNamingTheFile) {
  for (const Corruption& c : checkpoint_corruptions()) {
    SCOPED_TRACE(c.what);
    TempDir t;
    RunDir r(t.path());
    c.change(r.dir);
    try {
      airs::state::read_verified_manifest(r.dir);
      ADD_FAILURE() << "accepted";
    } catch (const StateError& e) {
      EXPECT_NE(std::string(e.what()).find(c.expected), std::string::npos) << e.what();
      EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << "more than one line";
    }
  }
}

TEST(Manifest, AStoreThatGrewAfterTheCheckpointIsFine) {
  TempDir t;
  RunDir r(t.path());  // the store holds 16 bytes more than the manifest counts
  EXPECT_NO_THROW(airs::state::read_verified_manifest(r.dir));
}

TEST(Manifest, KilledBetweenTheRenamesTakesTheNewManifest) {
  TempDir t;
  RunDir r(t.path());
  // A new learner.ckpt was renamed into place; its manifest is still learner.yaml.tmp.
  const fs::path ck = r.dir / "checkpoints" / "learner.ckpt";
  airs::learn::write_checkpoint(ck.string(), std::vector<std::uint8_t>(500, 6));
  airs::state::CheckpointManifest next = r.m;
  next.episodes_done = next.episodes_per_actor[0] = 3;
  next.files[0] = {"checkpoints/learner.ckpt", fs::file_size(ck), airs::state::crc32(slurp(ck)), false};
  put(r.dir / "checkpoints" / "learner.yaml.tmp", next.to_text());
  const auto got = airs::state::read_verified_manifest(r.dir);
  EXPECT_EQ(got->episodes_done, 3u);
  EXPECT_EQ(got->source, r.dir / "checkpoints" / "learner.yaml.tmp");
  // A partial .tmp (killed while writing it) is not taken.
  put(r.dir / "checkpoints" / "learner.yaml.tmp", next.to_text().substr(0, 40));
  EXPECT_THROW(airs::state::read_verified_manifest(r.dir), StateError);
}

TEST(Manifest, NoCheckpointAtAll) {
  TempDir t;
  EXPECT_FALSE(airs::state::read_verified_manifest(t.path(), /*missing_ok=*/true).has_value());
  EXPECT_THROW(airs::state::read_verified_manifest(t.path()), StateError);
}

// ---- the run's fingerprint ---------------------------------------------------

const char* kConfig =
    "launcher: {domain: 3, actors: 1, mode: lockstep, episodes: 2, start_timeout_s: 60, restart: never,\n"
    "           nodes: [{name: env_node, per_actor: true}]}\n"
    "scenario:\n  seed: 9\n  radio: {bandwidth_hz: 2.0e6, noise_dbm: -80}\n"
    "env_node: {mode: lockstep, episodes: 2, action_timeout_s: 30}\n"
    "learning:\n  exploration_states: 30\n  td3: {actor_hidden: [32, 32]}\n";

TEST(Fingerprint, ChangedByEveryKeyOfTheRunNamedByPath) {
  const YAML::Node base = YAML::Load(kConfig);
  const std::string fp = airs::state::config_fingerprint(base);
  struct Edit {
    std::string from, to, named;
  };
  const std::vector<Edit> edits = {
      {"seed: 9", "seed: 10", "scenario.seed (9 in the run, 10 now)"},
      {"bandwidth_hz: 2.0e6", "bandwidth_hz: 1.0e6", "scenario.radio.bandwidth_hz (2.0e6 in the run, 1.0e6 now)"},
      {"exploration_states: 30", "exploration_states: 500", "learning.exploration_states (30 in the run, 500 now)"},
      {"env_node: {mode: lockstep", "env_node: {mode: async", "env_node.mode (lockstep in the run, async now)"},
      {"actors: 1", "actors: 2", "launcher.actors (1 in the run, 2 now)"},
      {"actor_hidden: [32, 32]", "actor_hidden: [32, 64]", "learning.td3.actor_hidden[1] (32 in the run, 64 now)"},
      {"actor_hidden: [32, 32]", "actor_hidden: [32]", "learning.td3.actor_hidden (a list of 2 in the run, a list of 1 now)"},
      {", noise_dbm: -80", "", "scenario.radio.noise_dbm (-80 in the run, absent now)"},
      {"action_timeout_s: 30", "action_timeout_s: 31", "env_node.action_timeout_s (30 in the run, 31 now)"},
      {"per_actor: true", "per_actor: false", "launcher.nodes[0].per_actor (true in the run, false now)"},
  };
  for (const Edit& e : edits) {
    SCOPED_TRACE(e.to);
    const std::string text = replace_once(kConfig, e.from, e.to);
    ASSERT_NE(text, kConfig);
    const YAML::Node now = YAML::Load(text);
    EXPECT_NE(airs::state::config_fingerprint(now), fp);
    EXPECT_EQ(airs::state::first_difference(base, now), e.named);
  }
}

TEST(Fingerprint, KeysAResumeMayChangeAndLayoutDoNotCount) {
  const std::string fp = airs::state::config_fingerprint(YAML::Load(kConfig));
  const std::vector<std::pair<std::string, std::string>> edits = {
      {"episodes: 2, start", "episodes: 5, start"},        // launcher.episodes: extending the run
      {"episodes: 2, action_timeout_s", "episodes: 5, action_timeout_s"},  // env_node.episodes
      {"domain: 3", "domain: 7"},
      {"start_timeout_s: 60", "start_timeout_s: 90"},
      {"restart: never", "restart: on-failure"},
      {"seed: 9\n  radio: {bandwidth_hz: 2.0e6, noise_dbm: -80}", "radio: {noise_dbm: -80, bandwidth_hz: 2.0e6}\n  seed: 9"},
      {"learning:\n", "# a comment\nlearning:   \n"},
  };
  for (const auto& [from, to] : edits) {
    SCOPED_TRACE(to);
    const std::string text = replace_once(kConfig, from, to);
    ASSERT_NE(text, kConfig);
    EXPECT_EQ(airs::state::config_fingerprint(YAML::Load(text)), fp);
    EXPECT_EQ(airs::state::first_difference(YAML::Load(kConfig), YAML::Load(text)), "");
  }
}

TEST(Fingerprint, IdentityMismatchSaysWhatDiffers) {
  const YAML::Node cfg = YAML::Load(kConfig);
  const airs::state::RunIdentity run{airs::state::config_fingerprint(cfg), 1, "lockstep"};
  EXPECT_EQ(airs::state::identity_mismatch(run, run, cfg, cfg), "");
  EXPECT_EQ(airs::state::identity_mismatch(run, {run.fingerprint, 2, "lockstep"}, cfg, cfg),
            "the run has 1 actor, not 2 (--actors, launcher.actors)");
  EXPECT_EQ(airs::state::identity_mismatch(run, {run.fingerprint, 1, "async"}, cfg, cfg),
            "the run is lockstep, not async (--mode, launcher.mode)");
  const YAML::Node other = YAML::Load(replace_once(kConfig, "seed: 9", "seed: 10"));
  const airs::state::RunIdentity now{airs::state::config_fingerprint(other), 1, "lockstep"};
  EXPECT_EQ(airs::state::identity_mismatch(run, now, other, cfg),
            "the configuration differs from the run's at scenario.seed (9 in the run, 10 now)");
  EXPECT_NE(airs::state::identity_mismatch(run, now, other, std::nullopt).find("cannot be named"), std::string::npos);
}

// ---- metrics files against the checkpoint -------------------------------------

TEST(Metrics, ResumableRowsAreExactlyTheCheckpointedEpisodes) {
  TempDir t;
  RunDir r(t.path(), 3);
  const fs::path steps = r.dir / "metrics" / "steps_actor0.csv";
  const airs::env::EpisodeShape shape{RunDir::kJ, RunDir::kI};
  // Resuming at episode 2: the header and 12 rows; episode 2's rows and the partial line dropped.
  const std::string kept = airs::env::resumable_steps(steps.string(), 2, shape);
  EXPECT_EQ(std::count(kept.begin(), kept.end(), '\n'), 13);
  EXPECT_EQ(kept, slurp(steps).substr(0, kept.size()));
  EXPECT_NO_THROW(airs::env::resumable_steps(steps.string(), 3, shape));  // the partial line of episode 3 goes
  EXPECT_NO_THROW(airs::env::check_resumable_metrics((r.dir / "metrics").string(), 0, 3, shape));

  struct Case {
    const char* what;
    std::function<std::string(std::string)> change;
    const char* expected;
  };
  const std::vector<Case> cases = {
      {"cut", [](std::string s) { return s.substr(0, s.find("1,1,0,")); }, "8 complete rows, the checkpoint needs 18 (truncated)"},
      {"a row missing", [](std::string s) { return replace_once(s, "1,1,0,7,0.5,1,2,3,4,0.5,1,0\n", ""); },
       "row 9 is episode 1, long 1, short 1, expected episode 1, long 1, short 0"},
      {"a row doubled", [](std::string s) { return replace_once(s, "1,1,0,", "1,0,1,7,0.5,1,2,3,4,0.5,1,0\n1,1,0,"); },
       "row 9 is episode 1, long 0, short 1, expected episode 1, long 1, short 0"},
      {"a row garbled", [](std::string s) { return replace_once(s, "1,1,0,", "x,1,0,"); }, "row 9 is malformed"},
      {"another header", [](std::string s) { return "episode,long_index\n" + s.substr(s.find('\n') + 1); },
       "another header"},
  };
  const std::string original = slurp(steps);
  for (const Case& c : cases) {
    SCOPED_TRACE(c.what);
    put(steps, c.change(original));
    try {
      airs::env::resumable_steps(steps.string(), 3, shape);
      ADD_FAILURE() << "accepted";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(c.expected), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("steps_actor0.csv"), std::string::npos) << e.what();
    }
  }
  put(steps, original);
  // Rows of an earlier episode after the kept ones: not the file of this checkpoint.
  const fs::path eps = r.dir / "metrics" / "episodes_actor0.csv";
  put(eps, slurp(eps) + "1,3,0.5,1,2,3,1\n");
  EXPECT_THROW(airs::env::resumable_episodes(eps.string(), 3), std::runtime_error);
  EXPECT_THROW(airs::env::resumable_episodes(eps.string(), 4), std::runtime_error);  // and too few
}

TEST(Metrics, ResumedOpenKeepsTheRowsAndAppends) {
  TempDir t;
  RunDir r(t.path(), 3);
  const std::string before = slurp(r.dir / "metrics" / "episodes_actor0.csv");
  {
    airs::env::RunMetrics m;
    m.open((r.dir / "metrics").string(), 0, 2, {RunDir::kJ, RunDir::kI});
  }
  EXPECT_EQ(slurp(r.dir / "metrics" / "episodes_actor0.csv"), before.substr(0, before.find("\n2,") + 1));
  airs::env::RunMetrics bad;
  EXPECT_THROW(bad.open((r.dir / "metrics").string(), 0, 3, {RunDir::kJ, RunDir::kI}), std::runtime_error);
  EXPECT_FALSE(has_tmp_files(r.dir));
}

// ---- airs_launch --resume -------------------------------------------------------

TEST(Resume, RefusalsLeaveTheRunDirectoryByteIdentical) {
  struct Case {
    const char* what;
    std::function<void(const fs::path&)> change;  // to the run directory
    std::function<std::string(std::string)> config;  // to the configuration of this launch
    const char* expected;
  };
  const auto same = [](std::string s) { return s; };
  std::vector<Case> cases = {
      {"another seed", nullptr, [](std::string s) { return replace_once(s, "seed: 9", "seed: 10"); },
       "--resume: the configuration differs from the run's at scenario.seed (9 in the run, 10 now)"},
      {"another bandwidth", nullptr, [](std::string s) { return replace_once(s, "2.0e6", "1.0e6"); },
       "--resume: the configuration differs from the run's at scenario.radio.bandwidth_hz (2.0e6 in the run, 1.0e6 now)"},
      {"another exploration_states", nullptr, [](std::string s) { return replace_once(s, ": 30", ": 500"); },
       "--resume: the configuration differs from the run's at learning.exploration_states (30 in the run, 500 now)"},
      {"two actors", nullptr, [](std::string s) { return replace_once(s, "actors: 1", "actors: 2"); },
       "--resume: the run has 1 actor, not 2 (--actors, launcher.actors)"},
      {"async", nullptr,
       [](std::string s) { return replace_once(replace_once(s, "mode: lockstep", "mode: async"), "mode: lockstep", "mode: async"); },
       "--resume: the run is lockstep, not async (--mode, launcher.mode)"},
      {"config.yaml edited too", [](const fs::path& d) {
         rewrite(d / "config.yaml", [](std::string s) { return replace_once(s, "seed: 9", "seed: 11"); });
       }, [](std::string s) { return replace_once(s, "seed: 9", "seed: 10"); }, "so the key cannot be named"},
      {"the metrics cut", [](const fs::path& d) {
         rewrite(d / "metrics/episodes_actor0.csv", [](std::string s) { return s.substr(0, s.rfind("1,3")); });
       }, same, "episodes_actor0.csv: 1 complete rows, the checkpoint needs 2 (truncated)"},
      {"the steps file gone", [](const fs::path& d) { fs::remove(d / "metrics/steps_actor0.csv"); }, same,
       "steps_actor0.csv: no such file"},
  };
  for (const Corruption& c : checkpoint_corruptions()) {
    cases.push_back({c.what, c.change, same, c.expected});
  }
  for (const Case& c : cases) {
    SCOPED_TRACE(c.what);
    TempDir t;
    RunDir r(t.path());
    if (c.change) c.change(r.dir);
    const auto before = snapshot(r.dir);
    const std::string now = c.config(r.config);
    try {
      airs::launch::check_resume(r.dir, r.launch(now), now);
      ADD_FAILURE() << "accepted";
    } catch (const airs::env::ConfigError& e) {
      const std::string msg = e.what();
      EXPECT_EQ(msg.rfind("--resume: ", 0), 0u) << msg;
      EXPECT_NE(msg.find(c.expected), std::string::npos) << msg;
      EXPECT_EQ(msg.find('\n'), std::string::npos) << "more than one line";
    }
    EXPECT_EQ(snapshot(r.dir), before);
  }
}

TEST(Resume, TheSameRunResumesAtItsCheckpoint) {
  TempDir t;
  RunDir r(t.path());
  // Allowed to differ: the episode count (extending the run), the domain.
  const std::string now = replace_once(replace_once(r.config, "episodes: 2, domain: 3", "episodes: 4, domain: 5"),
                                       "mode: lockstep, episodes: 2", "mode: lockstep, episodes: 4");
  const auto before = snapshot(r.dir);
  const airs::launch::ResumePoint p = airs::launch::check_resume(r.dir, r.launch(now), now);
  EXPECT_EQ(p.episode, 2);
  EXPECT_EQ(snapshot(r.dir), before);
  auto done = r.launch(now);
  done.episodes = 2;
  EXPECT_THROW(airs::launch::check_resume(r.dir, done, now), airs::env::ConfigError);
}

TEST(Resume, TheRunDirectoryLockKeepsASecondLauncherOut) {
  TempDir t;
  const auto before = snapshot(t.path());
  {
    airs::state::DirLock held = airs::launch::lock_run_dir(t.path());
    try {
      airs::launch::lock_run_dir(t.path());
      ADD_FAILURE() << "locked twice";
    } catch (const airs::env::ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find("is in use by another airs_launch"), std::string::npos) << e.what();
    }
  }
  EXPECT_NO_THROW(airs::launch::lock_run_dir(t.path()));  // released with its holder
  EXPECT_EQ(snapshot(t.path()), before);                   // nothing written
}

}  // namespace
