// An experiment plan and its expansion into runs.
//
// A plan (YAML, format in experiments/sweep/README.md) names a base launch
// file, schemes (each a name and launch-YAML overrides by key path), an
// optional sweep parameter (a key path and its values), seeds, episodes and
// profiles that override seeds, episodes, values and common overrides.
// expand() turns it into one RunSpec per (seed, value, scheme), each with the
// text of its derived launch file: the base with its scenario inlined and its
// file paths made absolute, then the plan's overrides, the profile's, the
// sweep value, the scheme's and the seed, in that order.
//
// Pure: no processes, no writes. Errors throw airs::config::ConfigError naming
// the plan key (`schemes[1].name: ...`). Not thread-safe (yaml-cpp nodes).
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

namespace airs::sweep {

// A scheme: launch-YAML overrides of the same nodes, e.g.
// {short_agent_node.policy: random, long_agent_node.policy: fixed}.
struct Scheme {
  std::string name;    // directory name: letters, digits, '_' or '-'
  YAML::Node overrides;  // mapping: key path -> value (may be empty)
};

// The swept launch key and its values.
struct SweepParam {
  std::string key;                 // key path, e.g. scenario.sizes.airs_elements
  std::string name;                // directory label (default: the last component of key)
  std::vector<YAML::Node> values;  // each written at `key`
};

// What a profile may change; unset keeps the plan's value.
struct Profile {
  std::optional<int> episodes;
  std::optional<std::vector<std::uint64_t>> seeds;
  std::optional<std::vector<YAML::Node>> values;
  YAML::Node overrides;  // applied after the plan's overrides (null: none)
};

struct Plan {
  std::filesystem::path file;                          // the plan file (absolute)
  std::filesystem::path base;                          // base launch file (absolute)
  int episodes = 0;                                    // per run (>= 1 after load)
  std::vector<std::uint64_t> seeds;                    // one run per seed
  std::vector<std::string> seed_keys{"scenario.seed"};  // key paths that receive the seed
  YAML::Node overrides;                                // common to every run (null: none)
  std::optional<SweepParam> sweep;                     // none: one point
  std::vector<Scheme> schemes;
  std::map<std::string, Profile> profiles;
};

// One run of the expanded plan.
struct RunSpec {
  std::string scheme;
  std::string value;               // the sweep value as text ("" without a sweep)
  std::string point;               // "<name>=<value>" directory component ("" without a sweep)
  std::uint64_t seed = 0;
  int episodes = 0;
  int actors = 1;                  // launcher.actors of the derived file
  std::filesystem::path rel_dir;   // <scheme>/<point>/seed<k>, relative to the output directory
  std::string launch_yaml;         // text of the derived launch file

  // Beside the run directory: the derived launch file and the launcher's output.
  std::filesystem::path rel_launch() const { return rel_dir.string() + ".yaml"; }
  std::filesystem::path rel_log() const { return rel_dir.string() + ".log"; }
};

struct ExpandedPlan {
  Plan plan;            // with the profile applied
  std::string profile;  // "" when none
  std::vector<RunSpec> runs;  // seed-major: every scheme and value of seed 1, then of seed 2, ...
};

// Reads and checks a plan file; `base` is resolved against the plan's folder.
Plan load_plan(const std::filesystem::path& file);
// Parses a plan from a node (for tests); relative paths resolve against `dir`.
Plan parse_plan(const YAML::Node& root, const std::filesystem::path& file);

// The plan with profile `name` applied ("" = none). Throws for an unknown name.
Plan apply_profile(const Plan& plan, const std::string& name);

// Expands `plan` after applying `profile`.
ExpandedPlan expand(const Plan& plan, const std::string& profile);

// The base launch file as a self-contained launch YAML: scenario_from
// inlined (with the file's own scenario: merged on top), launcher.profiles
// and relative node `exe:` paths made absolute.
YAML::Node resolve_base(const std::filesystem::path& launch_file);

// `root` with `value` written at the dotted `key_path`: missing mappings are
// created, a mapping value merges key by key into a mapping, anything else
// replaces. Throws ConfigError when a component on the way is not a mapping.
YAML::Node with_override(const YAML::Node& root, const std::string& key_path, const YAML::Node& value);

// Every entry of a mapping of key paths -> values, in order.
YAML::Node with_overrides(const YAML::Node& root, const YAML::Node& overrides);

// A YAML value as a directory-safe label: a scalar's text, else its flow
// form, with characters other than letters, digits and ._+- replaced by '_'.
std::string value_label(const YAML::Node& value);

// The text of DIR/plan.yaml: the plan after the profile, and every run.
std::string expanded_plan_yaml(const ExpandedPlan& expanded);

// Emits a node in block style (the derived launch files, plan.yaml).
std::string emit(const YAML::Node& node);

}  // namespace airs::sweep
