// What a checkpoint is of, and what it vouches for: the manifest
// checkpoints/learner.yaml that the learner writes with learner.ckpt, and the
// identity of the run (a fingerprint of its resolved configuration, its actor
// count and mode) that `airs_launch --resume` compares before anything in the
// run directory is touched.
//
// The manifest lists every file the checkpoint depends on with its length and
// CRC-32 (learner.ckpt, the first bytes of the VAE state store) and ends in a
// CRC-32 of its own text: an edited, truncated or stale manifest, or a file
// that no longer matches it, is refused with one line naming the file.
// docs/resume.md describes the checks. No DDS; throws StateError.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "airs/state/files.hpp"

namespace airs::state {

// Key paths of config.yaml a resume may change: the episode count (a run is
// extended by resuming it with a larger --episodes) and the launcher's
// supervision settings (DDS domain, timeouts, restart policy, runs_dir), which
// change nothing the nodes compute. Every other key is part of the run.
const std::vector<std::string>& resumable_keys();

// CRC-32 (8 hex digits) of the canonical form of `resolved` without
// resumable_keys(): map keys sorted, scalars as written. Comments, key order
// and layout do not count.
std::string config_fingerprint(const YAML::Node& resolved);
// The same of YAML text (config.yaml); throws StateError naming `what` when it
// does not parse.
std::string config_fingerprint_of_text(const std::string& yaml, const std::string& what);

// The first key path (in sorted order) where `run` and `now` differ, outside
// resumable_keys(), as "learning.seed (9 in the run, 10 now)"; empty when
// they do not differ.
std::string first_difference(const YAML::Node& run, const YAML::Node& now);

// The run a checkpoint belongs to.
struct RunIdentity {
  std::string fingerprint;     // config_fingerprint() of its config.yaml
  int actors = 1;
  std::string mode = "lockstep";  // env_node.mode: lockstep | async
};
// env_node.mode of a resolved configuration ("lockstep" when absent).
std::string mode_of(const YAML::Node& resolved);

// A file the checkpoint depends on: its first `bytes` bytes have CRC-32 `crc`.
struct FileCheck {
  std::string path;  // relative to the run directory
  std::uint64_t bytes = 0;
  std::uint32_t crc = 0;
  bool prefix = false;  // the file may have grown since (an append-only store); else exactly `bytes` long
};

struct CheckpointManifest {
  static constexpr const char* kFormat = "airs-checkpoint-manifest/1";
  static constexpr const char* kPath = "checkpoints/learner.yaml";
  std::uint64_t episodes_done = 0;                // over all actors
  std::vector<std::uint64_t> episodes_per_actor;  // index = actor id
  std::uint64_t steps = 0;
  RunIdentity run;
  std::vector<FileCheck> files;
  // Not in the text: the file read_verified_manifest() took it from
  // (learner.yaml, or learner.yaml.tmp after a kill between the renames).
  std::filesystem::path source;

  // The text of learner.yaml, ending in its own "crc32: " line.
  std::string to_text() const;
  // Parses and verifies the text's own CRC. Throws StateError naming `what`.
  static CheckpointManifest parse(const std::string& text, const std::string& what);
  // Episodes every actor has completed (the minimum over the actors).
  std::uint64_t whole_episodes() const;
};

// Reads <run_dir>/checkpoints/learner.yaml and verifies it and every file it
// lists. A learner killed between renaming learner.ckpt and learner.yaml
// leaves a complete learner.yaml.tmp that matches the new learner.ckpt: that
// one is taken (nothing is renamed here). Throws StateError naming the file;
// `missing_ok` returns an empty optional when there is no checkpoint at all.
std::optional<CheckpointManifest> read_verified_manifest(const std::filesystem::path& run_dir, bool missing_ok = false);

// Why `run` (of a checkpoint) is not the run `now` describes, in one line
// ("the run has 1 actor, not 2 (--actors)"); empty when it is the same. The
// configuration is compared by fingerprint; `run_config` (the run's own
// config.yaml, when it still matches the checkpoint) names the key that differs.
std::string identity_mismatch(const RunIdentity& run, const RunIdentity& now, const YAML::Node& now_config,
                              const std::optional<YAML::Node>& run_config);

}  // namespace airs::state
