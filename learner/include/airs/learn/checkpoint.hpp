// The learner's checkpoint: the file's framing, what its payload holds, when
// the learner takes one, how it is written beside its manifest, and how a
// resumed learner reads it back. No DDS, no LibTorch (the trainer's state is
// an opaque string here).
//
// checkpoints/learner.ckpt is "AIRSCKP2", the payload's length (u64), the
// payload and its CRC-32 (u32), little-endian (airs/state/archive.hpp). The payload is the intake's
// bytes (ledger.hpp) with their length (u64) in front, then the trainer's
// state (empty when no policy is learned). A checkpoint is always taken
// between two episodes of every actor, and written with its manifest
// checkpoints/learner.yaml (airs/state/manifest.hpp) as one pair: both files
// are written and synced before either is renamed, so a full disk leaves the
// previous pair, and a kill between the renames leaves a learner.yaml.tmp
// that matches the new learner.ckpt (docs/resume.md).
//
// Errors are state::StateError naming the file; a resume of another run is a
// config::ConfigError ("--resume: ..."). Not thread-safe.
#pragma once

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "airs/learn/ledger.hpp"
#include "airs/learn/learner_config.hpp"
#include "airs/state/files.hpp"
#include "airs/state/manifest.hpp"

namespace airs::learn {

struct CheckpointPayload {
  std::vector<std::uint8_t> intake;  // Intake::save()
  std::string trainer;               // Trainer::save(), or empty
  // Throws state::StateError for bytes that are not a payload.
  static CheckpointPayload from_bytes(const std::vector<std::uint8_t>& bytes);
};

// The checkpoint file around `payload`, written to `out` (committed by the
// caller, e.g. together with the manifest). The payload's pieces are written
// as they are, not joined first (the trainer's state is tens of MB).
void write_checkpoint(state::AtomicFile& out, const CheckpointPayload& payload);
// The file around raw payload bytes, to `out` or atomically to `path`
// (PATH.tmp, fsync, rename; no PATH.tmp left on failure).
void write_checkpoint(state::AtomicFile& out, const std::vector<std::uint8_t>& payload);
void write_checkpoint(const std::string& path, const std::vector<std::uint8_t>& payload);
// Reads and verifies a checkpoint file; its payload. A file of an older
// format (AIRSCKP1, which held raw states) is refused as such.
std::vector<std::uint8_t> read_checkpoint(const std::string& path);

// When the learner checkpoints, and the writing of the pair. Without a run
// directory it never does.
class Checkpointer {
 public:
  using Clock = std::chrono::steady_clock;
  // `episodes_done`: the episodes (over all actors) already checkpointed (a
  // resumed learner's), so the next checkpoint is due that many later.
  Checkpointer(const std::filesystem::path& run_dir, const LearnerConfig& cfg, state::RunIdentity run,
               std::uint64_t episodes_done = 0);

  bool enabled() const { return !run_dir_.empty(); }
  std::filesystem::path ckpt_path() const { return dir_ / "learner.ckpt"; }

  // After an input, with the intake's episodes_done(): true once per change
  // of the count (a boundary between episodes) when
  // learner.checkpoint_every_episodes more have completed since the last due
  // checkpoint and the last checkpoint of any kind is at least
  // learner.checkpoint_min_interval_s old. The caller then write()s.
  bool due(std::uint64_t episodes_done, Clock::time_point now);

  // Writes learner.ckpt and learner.yaml for `intake` (between episodes).
  // `trainer_state` gives the trainer's bytes; `synced_store` syncs the VAE
  // state store and gives its entry (path relative to the run directory), or
  // nullopt without one. Both are called inside, so their time is the
  // checkpoint's. Does nothing when !enabled().
  void write(const Intake& intake, const std::function<std::string()>& trainer_state,
             const std::function<std::optional<state::FileCheck>()>& synced_store);

  std::uint64_t written() const { return written_; }
  double ms_total() const { return ms_total_; }
  // The episodes of the last checkpoint due by the count (or the resumed one).
  std::uint64_t last_due_episodes() const { return last_due_; }

 private:
  std::filesystem::path run_dir_, dir_;
  LearnerConfig cfg_;
  state::RunIdentity run_;
  std::uint64_t last_due_ = 0, seen_ = 0;
  Clock::time_point last_at_{};  // long ago: the first episode is checkpointed
  std::uint64_t written_ = 0;
  double ms_total_ = 0.0;
};

// The run a learner's checkpoints belong to: the fingerprint of its
// configuration file's text, `actors` and the mode of `resolved` (that file,
// resolved). Throws state::StateError when the file cannot be read.
state::RunIdentity run_identity(const std::string& config_file, int actors, const YAML::Node& resolved);

// A checkpoint to resume from, verified.
struct ResumePoint {
  state::CheckpointManifest manifest;
  CheckpointPayload payload;
  std::filesystem::path ckpt;
  bool renamed_manifest = false;  // a learner.yaml.tmp (kill between the renames) was put in place
};

// Reads <run_dir>'s checkpoint for a learner of the run `now` (its resolved
// configuration `now_config`): the manifest and every file it lists, the run's
// identity, then learner.ckpt itself. Nothing is trusted unverified; the
// launcher checked the same, but a learner may be started by hand.
ResumePoint read_resume_point(const std::filesystem::path& run_dir, const state::RunIdentity& now,
                              const YAML::Node& now_config);

// Loads `point` into `intake` and, through `load_trainer` (null when no
// policy is learned), the trainer, and checks that they hold the episodes and
// steps the manifest says.
void restore(const ResumePoint& point, Intake& intake, const std::function<void(const std::string&)>& load_trainer);

}  // namespace airs::learn
