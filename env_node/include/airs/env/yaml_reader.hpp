// Strict reading of a YAML mapping into typed values.
//
// A YamlReader walks one mapping, remembers which keys were read and, in
// finish(), rejects every key that was not: a typo in a launch file is an
// error, never a silently ignored setting. Each error names the full key path
// (for example `scenario.radio.bandwidth_hz`) and the offending value.
// Not thread-safe; short-lived, used only while parsing.
#pragma once

#include <set>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "airs/env/config.hpp"

namespace airs::env {

class YamlReader {
 public:
  // `node` must be a mapping (or null, read as an empty mapping).
  YamlReader(const YAML::Node& node, std::string path);

  bool has(const std::string& key) const;
  const std::string& path() const { return path_; }
  std::string key_path(const std::string& key) const;

  // Each read marks the key as known; a missing key keeps `value` unchanged.
  void read(const std::string& key, double& value);
  void read(const std::string& key, int& value);
  void read(const std::string& key, std::uint64_t& value);
  void read(const std::string& key, bool& value);
  void read(const std::string& key, std::string& value);
  void read(const std::string& key, Vec3& value);
  // Accepts a scalar (broadcast later) or a sequence of numbers.
  void read(const std::string& key, std::vector<double>& value);
  // A (possibly empty) sequence of [x, y, z]; each bad entry is named key[i].
  void read(const std::string& key, std::vector<Vec3>& value);

  // A nested mapping; the child must be finished by the caller.
  YamlReader child(const std::string& key);
  // The raw node, marked as known.
  YAML::Node raw(const std::string& key);

  // Throws ConfigError for the first key that was never read.
  void finish() const;

  [[noreturn]] void fail(const std::string& key, const std::string& reason) const;

 private:
  YAML::Node node_;
  std::string path_;
  std::set<std::string> known_;
};

// Text of a node for error messages.
std::string describe(const YAML::Node& node);

}  // namespace airs::env
