// A launch file resolved into what the launcher runs.
//
// A launch YAML holds a `launcher:` section (read strictly here) and one
// section per node (scenario, env_node, short_agent_node, long_agent_node,
// learner, physics, ...), which the launcher copies through untouched except
// for env_node.mode and env_node.episodes, which it overrides with its own
// resolved values so that every node reads the same file. `scenario_from:
// FILE` (relative to the launch file) inlines FILE's scenario: section; a
// `scenario:` given beside it is merged on top, key by key.
//
// load_launch() throws airs::env::ConfigError naming the bad key. No DDS, no
// processes: pure parsing, safe to unit-test.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "airs/config/reader_wait.hpp"

namespace airs::launch {

// One entry of launcher.nodes.
struct NodeSpec {
  std::string name;               // heartbeat `node` name, log file stem, build target
  std::string exe;                // executable (absolute); empty until resolve_executables()
  std::string subcommand;         // leading argument: "serve" for env_node, else none
  bool per_actor = true;          // one process per actor, each with --actor a
  bool pass_actors = false;       // add --actors N (default: true for the learner)
  std::vector<std::string> args;  // extra arguments, appended after the standard ones
  int nice = 0;                   // added to the launcher's niceness (as nice -n), 0 to 19
};

// Command-line overrides; unset keeps the launch file's value.
struct Overrides {
  std::optional<int> domain;
  std::optional<int> actors;
  std::optional<int> episodes;
  std::optional<std::string> mode;
};

struct LaunchConfig {
  std::filesystem::path launch_file;  // absolute
  int domain = 0;                     // DDS domain id
  int actors = 1;                     // env/agent pairs
  std::string mode = "lockstep";      // lockstep | async (written to env_node.mode)
  int episodes = 2;                   // per actor (written to env_node.episodes)
  double start_timeout_s = 60.0;      // every node ready within this, seconds
  double stop_timeout_s = 30.0;       // after RUN_STOP, nodes exit within this before SIGTERM, seconds
  double kill_timeout_s = 5.0;        // after SIGTERM, before SIGKILL, seconds
  std::string restart = "never";      // never | on-failure: a node that dies is restarted (launcher --help)
  int max_restarts = 3;               // on-failure: restarts in all, over the whole run
  double restart_heartbeat_timeout_s = 15.0;  // on-failure: a restarted node silent this long is killed and restarted
  std::filesystem::path runs_dir = "runs";  // parent of the default run directory (relative: to the cwd)
  std::filesystem::path profiles;     // Fast DDS XML (absolute)
  bool security = false;              // DDS-Security for every participant (docs/security.md)
  std::filesystem::path certificates; // security: ca.pem, governance.p7s, permissions.p7s, <node>.pem/.key (absolute)
  std::vector<NodeSpec> nodes;
  // topic -> readers each env_node's writer of it must have matched before it
  // reports ready, so before RUN_START (airs/config/reader_wait.hpp); empty: none.
  config::ReaderMinimums wait_for_readers;
  // Scenario clock, for the progress total (0 when there is no scenario).
  int short_per_long = 0;             // J
  int long_per_episode = 0;           // I
  YAML::Node resolved;                // the config.yaml every node reads
};

// Reads and resolves `file`. Node executables are left unresolved.
LaunchConfig load_launch(const std::filesystem::path& file, const Overrides& overrides);

// Fills NodeSpec::exe: an `exe:` from the launch file (relative paths against
// the launch file's folder) or <build_root>/<name>/<name>.
void resolve_executables(LaunchConfig& config, const std::filesystem::path& build_root);

// The identity (certificate stem in `certificates`) of the participant named
// `node`: the node name; the launcher's own is "airs_launch".
inline constexpr const char* kLauncherIdentity = "airs_launch";

// The text of `base_xml` (a Fast DDS profiles file) with DDS-Security
// properties (PKI-DH authentication, Access-Permissions, AES-GCM-GMAC) added to
// every participant profile, for the identity `identity` in `certificates`.
std::string secure_profiles_xml(const std::string& base_xml, const std::filesystem::path& certificates,
                                const std::string& identity);

// One profiles file per identity (every node name and `launcher_identity`)
// in `dir`: `config.profiles` with that identity's DDS-Security properties.
// Throws airs::env::ConfigError naming a file it cannot write.
void write_secure_profiles(const LaunchConfig& config, const std::filesystem::path& dir, const std::string& launcher_identity);
// The profiles file of `identity` that write_secure_profiles() writes in `dir`.
inline std::filesystem::path secure_profiles_path(const std::filesystem::path& dir, const std::string& identity) {
  return dir / (identity + ".xml");
}

// One line per node whose executable is missing or not executable, with the
// target to build.
std::vector<std::string> missing_executables(const LaunchConfig& config);

// Total short intervals of the run over all actors (0 when unknown).
long long expected_steps(const LaunchConfig& config);

// The text of config.yaml (a header comment, then `resolved`).
std::string resolved_yaml(const LaunchConfig& config, std::uint64_t run_id);

}  // namespace airs::launch
