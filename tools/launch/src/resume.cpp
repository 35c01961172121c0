#include "resume.hpp"

#include <algorithm>

#include "airs/env/config.hpp"
#include "airs/env/metrics.hpp"
#include "run_report.hpp"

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

RunDir open_run_dir(const std::string& run_dir, bool resume, const LaunchConfig& config,
                    std::chrono::system_clock::time_point start) {
  namespace fs = std::filesystem;
  RunDir d;
  std::optional<state::DirLock> lock;
  if (resume) {
    // Continue a run from the learner's last checkpoint (the state between
    // two episodes): the env starts at the next episode, the learner loads.
    // Locked, then checked, before anything in it is touched.
    d.path = fs::absolute(run_dir);
    if (!fs::is_directory(d.path)) throw airs::env::ConfigError("--resume: " + d.path.string() + ": no such run directory");
    lock.emplace(lock_run_dir(d.path));
    d.resume_episode = check_resume(d.path, config, resolved_yaml(config, 0)).episode;
    std::error_code ec;
    if (fs::exists(d.path / "run.yaml")) {
      fs::rename(d.path / "run.yaml", d.path / ("run.until_episode_" + std::to_string(d.resume_episode) + ".yaml"), ec);
    }
  } else if (!run_dir.empty()) {
    d.path = fs::absolute(run_dir);
    if (fs::exists(d.path) && !fs::is_empty(d.path)) {
      if (fs::is_directory(d.path)) lock_run_dir(d.path);  // names a launcher that holds it
      throw airs::env::ConfigError("--run-dir: " + d.path.string() + " exists and is not empty");
    }
  } else {
    const fs::path base = fs::absolute(config.runs_dir) / (utc_stamp(start) + "_" + config.launch_file.stem().string());
    d.path = base;
    for (int i = 2; fs::exists(d.path); ++i) d.path = base.string() + "_" + std::to_string(i);
  }
  std::error_code ec;
  fs::create_directories(d.path / "logs", ec);
  if (ec) throw airs::env::ConfigError("cannot create " + (d.path / "logs").string() + ": " + ec.message());
  d.path = fs::canonical(d.path);
  if (lock) {
    d.lock = std::move(lock);
  } else {
    d.lock.emplace(lock_run_dir(d.path));
  }
  return d;
}

}  // namespace airs::launch
