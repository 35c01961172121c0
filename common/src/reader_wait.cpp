#include "airs/config/reader_wait.hpp"

#include <algorithm>

#include "airs/config/error.hpp"
#include "airs/config/launch_file.hpp"
#include "airs/config/yaml_reader.hpp"

namespace airs::config {

ReaderMinimums parse_wait_for_readers(const YAML::Node& node, const std::string& path) {
  ReaderMinimums out;
  if (!node.IsDefined()) return out;
  if (!node.IsMap()) {
    throw ConfigError(path + ": expected a mapping {topic: minimum readers} (got " + config::describe(node) + ")");
  }
  YamlReader r(node, path);  // rejects a topic given twice
  for (const auto& kv : node) {
    const std::string topic = kv.first.IsScalar() ? kv.first.Scalar() : config::describe(kv.first);
    if (std::none_of(kWaitableTopics.begin(), kWaitableTopics.end(), [&](const char* t) { return topic == t; })) {
      std::string topics;
      for (std::size_t i = 0; i < kWaitableTopics.size(); ++i) {
        topics += std::string(i == 0 ? "" : i + 1 == kWaitableTopics.size() ? " or " : ", ") + kWaitableTopics[i];
      }
      throw ConfigError(r.key_path(topic) + ": not a topic env_node writes (expected " + topics + ")");
    }
    int n = 0;
    r.read(topic, n);
    if (n < 1 || n > kMaxWaitReaders) r.fail(topic, "expected 1 to " + std::to_string(kMaxWaitReaders) + " readers");
    out[topic] = n;
  }
  r.finish();
  return out;
}

ReaderMinimums wait_for_readers_of(const YAML::Node& root) {
  const YAML::Node launcher = child_or_null(root, "launcher");
  if (!launcher.IsMap()) return {};
  for (const auto& kv : launcher) {
    if (kv.first.IsScalar() && kv.first.Scalar() == "wait_for_readers") {
      return parse_wait_for_readers(kv.second, "launcher.wait_for_readers");
    }
  }
  return {};
}

std::string describe(const ReaderMinimums& minimums) {
  std::string s = "{";
  for (const auto& [topic, n] : minimums) s += (s.size() > 1 ? ", " : "") + topic + ": " + std::to_string(n);
  return s + "}";
}

}  // namespace airs::config
