#include "resume.hpp"

#include <algorithm>

#include "airs/env/config.hpp"
#include "airs/env/metrics.hpp"

namespace airs::launch {

namespace fs = std::filesystem;
using airs::env::ConfigError;

namespace {

bool has_env_nodes(const LaunchConfig& c) {
  return std::any_of(c.nodes.begin(), c.nodes.end(), [](const NodeSpec& n) { return n.name == "env_node" && n.per_actor; });
}

// The checkpoint's files are verified by read_verified_manifest; what is left
// is each actor's metrics against the episodes it counts.
ResumePoint point_of(const fs::path& run_dir, const LaunchConfig& config, state::CheckpointManifest m) {
  ResumePoint p;
  p.episode = static_cast<int>(m.whole_episodes());
  if (has_env_nodes(config) && p.episode > 0) {
    for (int a = 0; a < config.actors; ++a) {
      airs::env::check_resumable_metrics((run_dir / "metrics").string(), static_cast<std::uint32_t>(a), p.episode,
                                         {config.short_per_long, config.long_per_episode});
    }
  }
  p.manifest = std::move(m);
  return p;
}

}  // namespace

ResumePoint check_resume(const fs::path& run_dir, const LaunchConfig& config, const std::string& resolved_text) {
  const auto refuse = [](const std::string& why) { return ConfigError("--resume: " + why); };
  if (!fs::is_directory(run_dir)) throw refuse(run_dir.string() + ": no such run directory");
  try {
    state::CheckpointManifest m = *state::read_verified_manifest(run_dir);
    const YAML::Node now_config = YAML::Load(resolved_text);
    const state::RunIdentity now{state::config_fingerprint(now_config), config.actors, state::mode_of(now_config)};
    // The run's own config.yaml names the key that differs, if it still is
    // the configuration the checkpoint was taken with.
    std::optional<YAML::Node> run_config;
    const fs::path own = run_dir / "config.yaml";
    if (fs::is_regular_file(own)) {
      try {
        const YAML::Node n = YAML::Load(state::read_file(own));
        if (state::config_fingerprint(n) == m.run.fingerprint) run_config = n;
      } catch (const std::exception&) {  // then the key cannot be named; the fingerprints still differ
      }
    }
    const std::string other = state::identity_mismatch(m.run, now, now_config, run_config);
    if (!other.empty()) throw refuse(other);
    ResumePoint p = point_of(run_dir, config, std::move(m));
    if (p.episode >= config.episodes) {
      throw refuse("the checkpoint already holds " + std::to_string(p.episode) + " episodes per actor (asked for " +
                   std::to_string(config.episodes) + "; give the total with --episodes)");
    }
    return p;
  } catch (const ConfigError&) {
    throw;
  } catch (const std::exception& e) {  // StateError, a metrics file, YAML
    throw refuse(e.what());
  }
}

std::optional<ResumePoint> restart_point(const fs::path& run_dir, const LaunchConfig& config) {
  std::optional<state::CheckpointManifest> m = state::read_verified_manifest(run_dir, /*missing_ok=*/true);
  if (!m) return std::nullopt;
  try {
    return point_of(run_dir, config, std::move(*m));
  } catch (const std::runtime_error& e) {
    throw state::StateError(e.what());
  }
}

state::DirLock lock_run_dir(const fs::path& run_dir) {
  try {
    std::optional<state::DirLock> lock = state::DirLock::try_lock(run_dir);
    if (!lock) {
      throw ConfigError("--run-dir: " + run_dir.string() +
                        " is in use by another airs_launch (or a node it started still runs): its lock is held");
    }
    lock->inherit(true);  // a node that outlives this launcher keeps the directory locked
    return std::move(*lock);
  } catch (const state::StateError& e) {
    throw ConfigError(std::string("--run-dir: ") + e.what());
  }
}

}  // namespace airs::launch
