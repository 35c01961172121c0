// The rules of a launch file that every program shares: how it is read, how
// `scenario_from:` resolves, how two YAML trees merge. One place, so that the
// env, the agents, the learner, the launcher, the sweep and the experiment
// tools can never disagree about what a file means.
//
// A launch file is a YAML mapping of sections. `scenario_from: FILE` (relative
// to the file that names it) takes FILE's resolved scenario; a `scenario:`
// beside it is merged on top of it ("ours on top": mappings merge key by key,
// anything else - a scalar, a list, a null - replaces). FILE may itself have
// `scenario_from:`, so scenarios chain (paper.yaml <- paper_calibrated.yaml <-
// local_calibrated.yaml); a cycle is an error naming the chain. Only the
// scenario is inherited: every other section is the file's own.
//
// Every function throws ConfigError naming the file and the key. Pure
// functions of the files they read; thread-compatible.
#pragma once

#include <filesystem>
#include <string>

#include <yaml-cpp/yaml.h>

#include "airs/config/error.hpp"

namespace airs::config {

// Parses `file` as YAML: a missing file, a syntax error or a key given twice
// in any mapping is a ConfigError naming the file (and the key, with lines).
YAML::Node load_yaml_file(const std::filesystem::path& file);

// `over` on top of `base`: when both are mappings, key by key (recursively);
// otherwise a clone of `over`. Neither input is modified.
YAML::Node merge_yaml(const YAML::Node& base, const YAML::Node& over);

// The scenario of `file` after its scenario_from chain: a mapping (a null
// `scenario:` counts as an empty one), or an undefined node when the file has
// neither `scenario:` nor `scenario_from:`. A base named by scenario_from must
// have a scenario.
YAML::Node resolve_scenario(const std::filesystem::path& file);

// `file`'s top-level sections in their order, with its scenario resolved: the
// `scenario:` (written where the file's first `scenario:` or
// `scenario_from:` was) and no `scenario_from:`. The top level must be a
// mapping. The result is a fresh tree (safe to modify).
YAML::Node resolve_launch_file(const std::filesystem::path& file);

// `p` as an absolute, normalised path: relative paths against `dir`.
std::filesystem::path absolute_from(const std::filesystem::path& dir, const std::string& p);

// A node, scheme or profile name: letters, digits, '_' or '-', not empty.
bool valid_name(const std::string& s);

// The child `key` of a mapping, or a null node when `map` is not a mapping
// or has no such key (yaml-cpp throws on the invalid node a missing key yields).
YAML::Node child_or_null(const YAML::Node& map, const std::string& key);

}  // namespace airs::config
