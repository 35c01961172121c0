#include "airs/config/yaml_reader.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <sstream>

namespace airs::config {

using Vec3 = Eigen::Vector3d;

std::string describe(const YAML::Node& node) {
  if (!node.IsDefined() || node.IsNull()) return "null";
  if (node.IsScalar()) return "'" + node.Scalar() + "'";
  YAML::Emitter e;
  e << YAML::Flow << node;
  return e.c_str();
}

namespace {

std::string join_key(const std::string& path, const std::string& key) { return path.empty() ? key : path + "." + key; }

std::string line_of(const YAML::Node& n) {
  const YAML::Mark m = n.Mark();
  return m.line >= 0 ? std::to_string(m.line + 1) : std::string("?");
}

}  // namespace

void check_unique_keys(const YAML::Node& node, const std::string& path) {
  if (node.IsSequence()) {
    for (std::size_t i = 0; i < node.size(); ++i) check_unique_keys(node[i], path + "[" + std::to_string(i) + "]");
    return;
  }
  if (!node.IsMap()) return;
  std::map<std::string, YAML::Node> seen;
  for (const auto& kv : node) {
    const std::string key = kv.first.IsScalar() ? kv.first.Scalar() : describe(kv.first);
    const auto [it, inserted] = seen.emplace(key, kv.first);
    if (!inserted) {
      throw ConfigError(join_key(path, key) + ": given twice (lines " + line_of(it->second) + " and " + line_of(kv.first) +
                        "); yaml-cpp would silently keep one");
    }
    check_unique_keys(kv.second, join_key(path, key));
  }
}

YamlReader::YamlReader(const YAML::Node& node, std::string path)
    : node_(node.IsDefined() ? node : YAML::Node()), path_(std::move(path)) {
  if (node_.IsDefined() && !node_.IsNull() && !node_.IsMap()) {
    throw ConfigError(path_ + ": expected a mapping (got " + describe(node_) + ")");
  }
  if (node_.IsMap()) {
    std::set<std::string> keys;
    for (const auto& kv : node_) {
      const std::string key = kv.first.IsScalar() ? kv.first.Scalar() : describe(kv.first);
      if (!keys.insert(key).second) throw ConfigError(key_path(key) + ": given twice");
    }
  }
}

std::string expected_one_of(const std::vector<std::string>& names) {
  std::string s = "expected";
  for (std::size_t i = 0; i < names.size(); ++i) {
    s += i == 0 ? " " : i + 1 == names.size() ? " or " : ", ";
    s += names[i];
  }
  return s;
}

std::size_t YamlReader::choice_index(const std::string& key, const std::vector<std::string>& names) {
  if (!given(key)) return names.size();
  std::string name;
  read(key, name);
  const auto it = std::find(names.begin(), names.end(), name);
  if (it == names.end()) fail(key, expected_one_of(names));
  return static_cast<std::size_t>(it - names.begin());
}

void YamlReader::read_choice(const std::string& key, std::string& value, std::initializer_list<const char*> names) {
  const std::vector<std::string> all(names.begin(), names.end());
  const std::size_t i = choice_index(key, all);
  if (i < all.size()) value = all[i];
}

bool YamlReader::given(const std::string& key) {
  known_.insert(key);
  if (!node_.IsMap() || !node_[key].IsDefined()) return false;
  if (node_[key].IsNull()) fail(key, "must not be null (leave the key out for its default)");
  return true;
}

bool YamlReader::has(const std::string& key) const {
  return node_.IsMap() && node_[key].IsDefined() && !node_[key].IsNull();
}

std::string YamlReader::key_path(const std::string& key) const { return path_ + "." + key; }

void YamlReader::fail(const std::string& key, const std::string& reason) const {
  const YAML::Node v = node_.IsMap() ? node_[key] : YAML::Node();
  throw ConfigError(key_path(key) + ": " + reason + " (got " + describe(v) + ")");
}

namespace {
template <typename T>
bool convert_scalar(const YAML::Node& n, T& out) {
  if (!n.IsScalar()) return false;
  try {
    out = n.as<T>();
    return true;
  } catch (const YAML::Exception&) {
    return false;
  }
}
}  // namespace

void YamlReader::read(const std::string& key, double& value) {
  if (!given(key)) return;
  double v = 0.0;
  if (!convert_scalar(node_[key], v) || !std::isfinite(v)) fail(key, "expected a finite number");
  value = v;
}

void YamlReader::read(const std::string& key, int& value) {
  if (!given(key)) return;
  long long v = 0;
  if (!convert_scalar(node_[key], v) || v < std::numeric_limits<int>::min() ||
      v > std::numeric_limits<int>::max()) {
    fail(key, "expected an integer");
  }
  value = static_cast<int>(v);
}

void YamlReader::read(const std::string& key, std::uint64_t& value) {
  if (!given(key)) return;
  const YAML::Node n = node_[key];
  if (n.IsScalar() && !n.Scalar().empty() && n.Scalar()[0] == '-') fail(key, "expected a non-negative integer");
  std::uint64_t v = 0;
  if (!convert_scalar(n, v)) fail(key, "expected a non-negative integer");
  value = v;
}

void YamlReader::read(const std::string& key, bool& value) {
  if (!given(key)) return;
  bool v = false;
  if (!convert_scalar(node_[key], v)) fail(key, "expected true or false");
  value = v;
}

void YamlReader::read(const std::string& key, std::string& value) {
  if (!given(key)) return;
  if (!node_[key].IsScalar()) fail(key, "expected a string");
  value = node_[key].Scalar();
}

void YamlReader::read(const std::string& key, Vec3& value) {
  if (!given(key)) return;
  const YAML::Node n = node_[key];
  if (!n.IsSequence() || n.size() != 3) fail(key, "expected [x, y, z] in metres");
  Vec3 v;
  for (std::size_t i = 0; i < 3; ++i) {
    double c = 0.0;
    if (!convert_scalar(n[i], c) || !std::isfinite(c)) fail(key, "expected [x, y, z] in metres");
    v[static_cast<Eigen::Index>(i)] = c;
  }
  value = v;
}

void YamlReader::read(const std::string& key, std::vector<double>& value) {
  if (!given(key)) return;
  const YAML::Node n = node_[key];
  std::vector<double> out;
  if (n.IsScalar()) {
    double c = 0.0;
    if (!convert_scalar(n, c) || !std::isfinite(c)) fail(key, "expected a number or a list of numbers");
    out.push_back(c);
  } else if (n.IsSequence()) {
    if (n.size() == 0) fail(key, "expected a number or a non-empty list of numbers");
    for (std::size_t i = 0; i < n.size(); ++i) {
      double c = 0.0;
      if (!convert_scalar(n[i], c) || !std::isfinite(c)) fail(key, "expected a number or a list of numbers");
      out.push_back(c);
    }
  } else {
    fail(key, "expected a number or a list of numbers");
  }
  value = std::move(out);
}

void YamlReader::read(const std::string& key, std::vector<Vec3>& value) {
  if (!given(key)) return;
  const YAML::Node n = node_[key];
  if (!n.IsSequence()) fail(key, "expected a list of [x, y, z]");
  std::vector<Vec3> out;
  for (std::size_t i = 0; i < n.size(); ++i) {
    YAML::Node wrap;
    wrap["p"] = n[i];
    YamlReader one(wrap, key_path(key) + "[" + std::to_string(i) + "]");
    Vec3 p;
    one.read("p", p);
    out.push_back(p);
  }
  value = std::move(out);
}

YamlReader YamlReader::child(const std::string& key) {
  known_.insert(key);
  return YamlReader(node_.IsMap() ? node_[key] : YAML::Node(), key_path(key));
}

YAML::Node YamlReader::raw(const std::string& key) {
  known_.insert(key);
  return node_.IsMap() ? node_[key] : YAML::Node();
}

void YamlReader::finish() const {
  if (!node_.IsMap()) return;
  for (const auto& kv : node_) {
    const std::string key = kv.first.as<std::string>();
    if (known_.count(key) == 0) throw ConfigError(key_path(key) + ": unknown key");
  }
}

}  // namespace airs::config
