// Where a run continues from, and whether it may: what `airs_launch --resume`
// and a full restart (restart: on-failure) check in a run directory before
// they touch anything in it (docs/resume.md).
//
// The learner's checkpoint manifest (checkpoints/learner.yaml) must verify,
// with every file it lists (learner.ckpt, the VAE state store); it must be of
// the same run (the fingerprint of the resolved configuration, the actor
// count, the mode); and each actor's metrics files must hold exactly the rows
// of the episodes it counts. Only reads; no DDS, no processes.
#pragma once

#include <chrono>
#include <filesystem>
#include <optional>
#include <string>

#include "airs/state/manifest.hpp"
#include "launch_config.hpp"

namespace airs::launch {

struct ResumePoint {
  int episode = 0;  // per actor: the first episode to run (env_node --start-episode)
  state::CheckpointManifest manifest;
};

// --resume: the checkpoint of `run_dir`, checked against the run `config`
// (resolved into `resolved_text`, the config.yaml this launch would write).
// Throws airs::env::ConfigError, one line starting "--resume: " that names
// the file or the key that differs.
ResumePoint check_resume(const std::filesystem::path& run_dir, const LaunchConfig& config, const std::string& resolved_text);

// A full restart of the run in progress: its last checkpoint, verified, or
// nullopt when none was written yet (the run starts again from episode 0).
// Throws state::StateError naming the file.
std::optional<ResumePoint> restart_point(const std::filesystem::path& run_dir, const LaunchConfig& config);

// The lock on a run directory held by this launcher (and, inherited, by its
// nodes), so that a second launcher cannot use it at the same time. Throws
// airs::env::ConfigError when another process holds it.
state::DirLock lock_run_dir(const std::filesystem::path& run_dir);

// The run directory of a launch, made (with its logs/ folder), locked and,
// for --resume, checked.
struct RunDir {
  std::filesystem::path path;  // canonical
  std::optional<state::DirLock> lock;  // held
  int resume_episode = 0;  // --resume: episodes per actor already done
};
// `run_dir`: --run-dir (empty: <runs_dir>/<UTC stamp of `start`>_<launch
// file stem>, with _2, _3, ... while taken); it must be new or empty, unless
// `resume`, when it must hold a checkpoint check_resume() accepts (its
// run.yaml is kept as run.until_episode_<N>.yaml). Throws
// airs::env::ConfigError naming the directory.
RunDir open_run_dir(const std::string& run_dir, bool resume, const LaunchConfig& config,
                    std::chrono::system_clock::time_point start);

}  // namespace airs::launch
