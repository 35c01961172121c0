#include "airs/config/launch_file.hpp"

#include <algorithm>
#include <vector>

#include "airs/config/yaml_reader.hpp"

namespace airs::config {

namespace fs = std::filesystem;

YAML::Node load_yaml_file(const fs::path& file) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(file.string());
  } catch (const YAML::BadFile&) {
    throw ConfigError(file.string() + ": cannot open");
  } catch (const YAML::Exception& e) {
    throw ConfigError(file.string() + ": " + e.what());
  }
  try {
    check_unique_keys(root, "");
  } catch (const ConfigError& e) {
    throw ConfigError(file.string() + ": " + e.what());
  }
  return root;
}

YAML::Node merge_yaml(const YAML::Node& base, const YAML::Node& over) {
  if (!base.IsMap() || !over.IsMap()) return YAML::Clone(over);
  YAML::Node out = YAML::Clone(base);
  for (const auto& kv : over) {
    const std::string key = kv.first.Scalar();
    const YAML::Node old = child_or_null(out, key);
    out[key] = old.IsNull() ? YAML::Clone(kv.second) : merge_yaml(old, kv.second);
  }
  return out;
}

YAML::Node child_or_null(const YAML::Node& map, const std::string& key) {
  const YAML::Node& m = map;  // const lookup: a missing key does not insert
  return m.IsMap() && m[key].IsDefined() ? m[key] : YAML::Node();
}

fs::path absolute_from(const fs::path& dir, const std::string& p) {
  const fs::path path(p);
  return (path.is_absolute() ? path : dir / path).lexically_normal();
}

bool valid_name(const std::string& s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-';
  });
}

namespace {

bool has_key(const YAML::Node& root, const char* key) {
  const YAML::Node& r = root;
  return r.IsMap() && r[key].IsDefined();
}

std::string chain_text(const std::vector<fs::path>& chain, const fs::path& last) {
  std::string out;
  for (const fs::path& f : chain) out += f.string() + " -> ";
  return out + last.string();
}

// The resolved scenario of `file` (already loaded as `root`); null when the
// file has neither scenario: nor scenario_from:. `chain` holds the files
// that named this one, for the cycle check.
YAML::Node scenario_of(const fs::path& file, const YAML::Node& root, std::vector<fs::path>& chain) {
  const std::string where = file.string();
  if (!root.IsMap()) throw ConfigError(where + ": expected a mapping of sections at the top level");
  const YAML::Node own = child_or_null(root, "scenario");
  if (!own.IsNull() && !own.IsMap()) throw ConfigError(where + ": scenario: expected a mapping (got " + describe(own) + ")");
  if (!has_key(root, "scenario_from")) {
    if (!has_key(root, "scenario")) return YAML::Node();
    return own.IsMap() ? YAML::Clone(own) : YAML::Node(YAML::NodeType::Map);
  }
  const YAML::Node from = child_or_null(root, "scenario_from");
  if (!from.IsScalar() || from.Scalar().empty()) {
    throw ConfigError(where + ": scenario_from: expected a file name (got " + describe(from) + ")");
  }
  const fs::path base = absolute_from(file.parent_path(), from.Scalar());
  chain.push_back(file);
  for (const fs::path& f : chain) {
    std::error_code a, b;
    if (fs::weakly_canonical(f, a) == fs::weakly_canonical(base, b)) {
      throw ConfigError(where + ": scenario_from: a cycle: " + chain_text(chain, base));
    }
  }
  const YAML::Node base_scenario = scenario_of(base, load_yaml_file(base), chain);
  chain.pop_back();
  if (base_scenario.IsNull()) throw ConfigError(where + ": scenario_from: " + base.string() + " has no scenario: section");
  return own.IsMap() ? merge_yaml(base_scenario, own) : base_scenario;
}

}  // namespace

YAML::Node resolve_scenario(const fs::path& file) {
  std::vector<fs::path> chain;
  return scenario_of(file, load_yaml_file(file), chain);
}

YAML::Node resolve_launch_file(const fs::path& file) {
  const YAML::Node root = load_yaml_file(file);
  std::vector<fs::path> chain;
  const YAML::Node scenario = scenario_of(file, root, chain);
  YAML::Node out(YAML::NodeType::Map);
  bool scenario_written = false;
  for (const auto& kv : root) {
    if (!kv.first.IsScalar()) throw ConfigError(file.string() + ": a section name must be a string (got " + describe(kv.first) + ")");
    const std::string key = kv.first.Scalar();
    if (key == "scenario" || key == "scenario_from") {
      if (!scenario_written && !scenario.IsNull()) out["scenario"] = scenario;
      scenario_written = true;
    } else {
      out[key] = YAML::Clone(kv.second);
    }
  }
  return out;
}

}  // namespace airs::config
