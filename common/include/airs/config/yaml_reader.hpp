// Strict reading of a YAML mapping into typed values.
//
// A YamlReader walks one mapping, remembers which keys were read and, in
// finish(), rejects every key that was not: a typo in a launch file is an
// error, never a silently ignored setting. A key given twice in the mapping
// (yaml-cpp keeps both and looks up the first) and a key given as null
// (`episodes: ~`, which would otherwise keep the default unnoticed) are errors
// too. Each error is a ConfigError naming the full key path (for example
// `scenario.radio.bandwidth_hz`) and the offending value. A null or absent
// mapping reads as an empty one (an empty section: every default).
// Not thread-safe; short-lived, used only while parsing.
#pragma once

#include <cstdint>
#include <initializer_list>
#include <set>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <yaml-cpp/yaml.h>

#include "airs/config/error.hpp"

namespace airs::config {

// "expected a", "expected a or b", "expected a, b or c".
std::string expected_one_of(const std::vector<std::string>& names);

class YamlReader {
 public:
  // `node` must be a mapping (or null / undefined, read as an empty mapping)
  // with no key given twice.
  YamlReader(const YAML::Node& node, std::string path);

  // The key is given with a non-null value.
  bool has(const std::string& key) const;
  const std::string& path() const { return path_; }
  std::string key_path(const std::string& key) const;

  // Each read marks the key as known; a missing key keeps `value` unchanged,
  // a null one is an error.
  void read(const std::string& key, double& value);  // finite
  void read(const std::string& key, int& value);
  void read(const std::string& key, std::uint64_t& value);
  void read(const std::string& key, bool& value);
  void read(const std::string& key, std::string& value);
  void read(const std::string& key, Eigen::Vector3d& value);  // [x, y, z], finite
  // Accepts a scalar (broadcast later) or a sequence of numbers.
  void read(const std::string& key, std::vector<double>& value);
  // A (possibly empty) sequence of [x, y, z]; each bad entry is named key[i].
  void read(const std::string& key, std::vector<Eigen::Vector3d>& value);

  // One of `choices`, given by name: `value` becomes the named one's; a
  // missing key keeps it. Any other name fails, listing every choice:
  // "expected grid or branching (got 'x')".
  template <typename T>
  void read_choice(const std::string& key, T& value, std::initializer_list<std::pair<const char*, T>> choices) {
    std::vector<std::string> names;
    for (const auto& c : choices) names.emplace_back(c.first);
    const std::size_t i = choice_index(key, names);
    if (i < names.size()) value = (choices.begin() + i)->second;
  }

  // The same for a string that must be one of `names`.
  void read_choice(const std::string& key, std::string& value, std::initializer_list<const char*> names);

  // A nested mapping (null: an empty one); the child must be finished by the caller.
  YamlReader child(const std::string& key);
  // The raw node, marked as known (null when absent; an explicit null is the
  // caller's to judge).
  YAML::Node raw(const std::string& key);

  // Throws ConfigError for the first key that was never read.
  void finish() const;

  [[noreturn]] void fail(const std::string& key, const std::string& reason) const;

 private:
  // False when absent; throws when given as null.
  bool given(const std::string& key);
  // The index in `names` of the key's value; names.size() when absent.
  // Throws, listing `names`, for any other value.
  std::size_t choice_index(const std::string& key, const std::vector<std::string>& names);

  YAML::Node node_;
  std::string path_;
  std::set<std::string> known_;
};

// Text of a node for error messages.
std::string describe(const YAML::Node& node);

// Throws ConfigError("<path>.<key>: given twice (...)") for the first key
// that appears twice in any mapping of `node`, at any depth.
void check_unique_keys(const YAML::Node& node, const std::string& path);

}  // namespace airs::config
