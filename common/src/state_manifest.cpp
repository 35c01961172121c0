#include "airs/state/manifest.hpp"

#include <algorithm>
#include <map>
#include <sstream>

namespace airs::state {

namespace fs = std::filesystem;

const std::vector<std::string>& resumable_keys() {
  static const std::vector<std::string> keys = {
      "launcher.episodes",      "env_node.episodes",    "launcher.domain",
      "launcher.start_timeout_s", "launcher.stop_timeout_s", "launcher.kill_timeout_s",
      "launcher.restart",       "launcher.max_restarts", "launcher.restart_heartbeat_timeout_s",
      "launcher.runs_dir",      "launcher.wait_for_readers"};
  return keys;
}

namespace {

bool resumable(const std::string& path) {
  const auto& k = resumable_keys();
  return std::find(k.begin(), k.end(), path) != k.end();
}

std::string join(const std::string& path, const std::string& key) { return path.empty() ? key : path + "." + key; }

// A map's entries by key text, sorted.
std::map<std::string, YAML::Node> entries(const YAML::Node& map) {
  std::map<std::string, YAML::Node> out;
  for (const auto& kv : map) out[kv.first.IsScalar() ? kv.first.Scalar() : YAML::Dump(kv.first)] = kv.second;
  return out;
}

// Unambiguous: every scalar carries its length.
void canonical(const YAML::Node& n, const std::string& path, std::string& out) {
  switch (n.Type()) {
    case YAML::NodeType::Scalar:
      out += "s" + std::to_string(n.Scalar().size()) + ":" + n.Scalar();
      return;
    case YAML::NodeType::Sequence: {
      out += "[";
      std::size_t i = 0;
      for (const auto& item : n) canonical(item, path + "[" + std::to_string(i++) + "]", out);
      out += "]";
      return;
    }
    case YAML::NodeType::Map:
      out += "{";
      for (const auto& [key, value] : entries(n)) {
        const std::string p = join(path, key);
        if (resumable(p)) continue;
        out += "k" + std::to_string(key.size()) + ":" + key;
        canonical(value, p, out);
      }
      out += "}";
      return;
    default:
      out += "~";
  }
}

std::string shown(const YAML::Node& n) {
  if (!n.IsDefined()) return "absent";
  if (n.IsScalar()) {
    const std::string& s = n.Scalar();
    return s.size() <= 40 ? s : s.substr(0, 37) + "...";
  }
  if (n.IsMap()) return "a mapping";
  if (n.IsSequence()) return "a list of " + std::to_string(n.size());
  return "null";
}

std::string differ(const std::string& path, const YAML::Node& run, const YAML::Node& now) {
  return (path.empty() ? std::string("the document") : path) + " (" + shown(run) + " in the run, " + shown(now) + " now)";
}

std::string diff(const YAML::Node& run, const YAML::Node& now, const std::string& path) {
  if (run.Type() != now.Type()) return differ(path, run, now);
  if (run.IsScalar()) return run.Scalar() == now.Scalar() ? std::string() : differ(path, run, now);
  if (run.IsSequence()) {
    for (std::size_t i = 0; i < std::min(run.size(), now.size()); ++i) {
      std::string d = diff(run[i], now[i], path + "[" + std::to_string(i) + "]");
      if (!d.empty()) return d;
    }
    return run.size() == now.size() ? std::string() : differ(path, run, now);
  }
  if (run.IsMap()) {
    const auto a = entries(run), b = entries(now);
    std::map<std::string, int> keys;
    for (const auto& kv : a) keys[kv.first] = 0;
    for (const auto& kv : b) keys[kv.first] = 0;
    for (const auto& kv : keys) {
      const std::string p = join(path, kv.first);
      if (resumable(p)) continue;
      const auto ia = a.find(kv.first), ib = b.find(kv.first);
      if (ia == a.end() || ib == b.end()) {
        return differ(p, ia == a.end() ? YAML::Node(YAML::NodeType::Undefined) : ia->second,
                      ib == b.end() ? YAML::Node(YAML::NodeType::Undefined) : ib->second);
      }
      std::string d = diff(ia->second, ib->second, p);
      if (!d.empty()) return d;
    }
  }
  return {};
}

// A scalar at `key` (operator[] of a missing key is an invalid node, which
// throws on anything but IsDefined()).
bool has_scalar(const YAML::Node& n, const char* key) { return n[key].IsDefined() && n[key].IsScalar(); }

std::uint64_t u64(const YAML::Node& n, const char* key, const std::string& what) {
  if (!has_scalar(n, key)) throw StateError(what + ": " + key + " missing");
  try {
    return n[key].as<std::uint64_t>();
  } catch (const YAML::Exception&) {
    throw StateError(what + ": " + key + ": not a count ('" + n[key].Scalar() + "')");
  }
}

std::string str(const YAML::Node& n, const char* key, const std::string& what) {
  if (!has_scalar(n, key)) throw StateError(what + ": " + key + " missing");
  return n[key].Scalar();
}

void verify_files(const CheckpointManifest& m, const fs::path& run_dir) {
  for (const FileCheck& f : m.files) {
    const fs::path p = run_dir / f.path;
    std::error_code ec;
    const auto size = fs::file_size(p, ec);
    if (ec) throw StateError(p.string() + ": missing (" + ec.message() + "), the checkpoint needs it");
    if (size < f.bytes || (!f.prefix && size != f.bytes)) {
      throw StateError(p.string() + ": " + std::to_string(size) + " bytes, the checkpoint recorded " +
                       std::to_string(f.bytes) + (size < f.bytes ? " (truncated)" : ""));
    }
    if (crc32_of_file(p, f.bytes) != f.crc) {
      throw StateError(p.string() + ": checksum mismatch (CRC-32 of its first " + std::to_string(f.bytes) +
                       " bytes differs from the checkpoint's): corrupt");
    }
  }
}

}  // namespace

std::string config_fingerprint(const YAML::Node& resolved) {
  std::string c;
  canonical(resolved, "", c);
  return hex32(crc32(c));
}

std::string config_fingerprint_of_text(const std::string& yaml, const std::string& what) {
  try {
    return config_fingerprint(YAML::Load(yaml));
  } catch (const YAML::Exception& e) {
    throw StateError(what + ": " + e.what());
  }
}

std::string first_difference(const YAML::Node& run, const YAML::Node& now) { return diff(run, now, ""); }

std::string mode_of(const YAML::Node& resolved) {
  const YAML::Node env = resolved.IsMap() && resolved["env_node"].IsDefined() ? resolved["env_node"] : YAML::Node();
  return env.IsMap() && has_scalar(env, "mode") ? env["mode"].Scalar() : std::string("lockstep");
}

std::string CheckpointManifest::to_text() const {
  std::ostringstream o;
  o << "# The state learner.ckpt holds, written with it by the learner. airs_launch --resume and\n"
       "# the learner verify this text (crc32: covers every line above it) and each file listed\n"
       "# before they use any of it; do not edit (docs/resume.md).\n"
    << "format: " << kFormat << "\nepisodes_done: " << episodes_done << "\nepisodes_per_actor: [";
  for (std::size_t i = 0; i < episodes_per_actor.size(); ++i) o << (i > 0 ? ", " : "") << episodes_per_actor[i];
  o << "]\nsteps: " << steps << "\nactors: " << run.actors << "\nmode: " << run.mode
    << "\nconfig_fingerprint: " << run.fingerprint << (files.empty() ? "\nfiles: []\n" : "\nfiles:\n");
  for (const FileCheck& f : files) {
    o << "  - {path: " << f.path << ", bytes: " << f.bytes << ", crc32: " << hex32(f.crc)
      << (f.prefix ? ", prefix: true" : "") << "}\n";
  }
  const std::string body = o.str();
  return body + "crc32: " + hex32(crc32(body)) + "\n";
}

CheckpointManifest CheckpointManifest::parse(const std::string& text, const std::string& what) {
  const std::string tag = "crc32: ";
  const std::size_t at = text.rfind("\n" + tag);
  if (text.empty() || text.back() != '\n' || at == std::string::npos || text.find('\n', at + 1) != text.size() - 1) {
    throw StateError(what + ": no crc32 line at the end (truncated, edited, or written before checkpoints were "
                            "checksummed): not trusted");
  }
  const std::string body = text.substr(0, at + 1);
  const std::uint32_t want = parse_hex32(text.substr(at + 1 + tag.size(), 8), what + ": crc32");
  if (text.size() != at + 1 + tag.size() + 9) throw StateError(what + ": malformed crc32 line");
  if (crc32(body) != want) throw StateError(what + ": checksum mismatch (the text was changed): not trusted");
  CheckpointManifest m;
  try {
    const YAML::Node n = YAML::Load(body);
    if (str(n, "format", what) != kFormat) throw StateError(what + ": format " + n["format"].Scalar() + ", expected " + kFormat);
    m.episodes_done = u64(n, "episodes_done", what);
    if (!n["episodes_per_actor"].IsDefined() || !n["episodes_per_actor"].IsSequence()) {
      throw StateError(what + ": episodes_per_actor missing");
    }
    for (const auto& e : n["episodes_per_actor"]) m.episodes_per_actor.push_back(e.as<std::uint64_t>());
    m.steps = u64(n, "steps", what);
    m.run.actors = static_cast<int>(u64(n, "actors", what));
    m.run.mode = str(n, "mode", what);
    m.run.fingerprint = str(n, "config_fingerprint", what);
    if (!n["files"].IsDefined() || !n["files"].IsSequence()) throw StateError(what + ": files missing");
    for (const auto& f : n["files"]) {
      FileCheck c;
      c.path = str(f, "path", what);
      c.bytes = u64(f, "bytes", what);
      c.crc = parse_hex32(str(f, "crc32", what), what + ": files: " + c.path);
      c.prefix = has_scalar(f, "prefix") && f["prefix"].as<bool>();
      if (c.path.empty() || c.path.front() == '/' || c.path.find("..") != std::string::npos) {
        throw StateError(what + ": files: " + c.path + ": not a path inside the run directory");
      }
      m.files.push_back(std::move(c));
    }
  } catch (const YAML::Exception& e) {
    throw StateError(what + ": " + e.what());
  }
  if (m.episodes_per_actor.size() != static_cast<std::size_t>(m.run.actors)) {
    throw StateError(what + ": episodes_per_actor has " + std::to_string(m.episodes_per_actor.size()) + " entries for " +
                     std::to_string(m.run.actors) + " actors");
  }
  return m;
}

std::uint64_t CheckpointManifest::whole_episodes() const {
  if (episodes_per_actor.empty()) return 0;
  return *std::min_element(episodes_per_actor.begin(), episodes_per_actor.end());
}

std::optional<CheckpointManifest> read_verified_manifest(const fs::path& run_dir, bool missing_ok) {
  const fs::path meta = run_dir / CheckpointManifest::kPath;
  const fs::path tmp = meta.string() + ".tmp";
  const auto load = [&run_dir](const fs::path& p) {
    CheckpointManifest m = CheckpointManifest::parse(read_file(p), p.string());
    verify_files(m, run_dir);
    m.source = p;
    return m;
  };
  if (!fs::exists(meta)) {
    if (fs::exists(tmp)) {
      try {
        return load(tmp);
      } catch (const StateError&) {
      }
    }
    if (missing_ok && !fs::exists(run_dir / "checkpoints" / "learner.ckpt")) return std::nullopt;
    throw StateError(meta.string() + ": no checkpoint manifest" +
                     (fs::exists(run_dir / "checkpoints" / "learner.ckpt") ? " beside learner.ckpt: not trusted" : ""));
  }
  try {
    return load(meta);
  } catch (const StateError&) {
    // Killed between the two renames: the new manifest is still PATH.tmp.
    if (fs::exists(tmp)) {
      try {
        return load(tmp);
      } catch (const StateError&) {
      }
    }
    throw;
  }
}

std::string identity_mismatch(const RunIdentity& run, const RunIdentity& now, const YAML::Node& now_config,
                              const std::optional<YAML::Node>& run_config) {
  if (run.actors != now.actors) {
    return "the run has " + std::to_string(run.actors) + (run.actors == 1 ? " actor" : " actors") + ", not " +
           std::to_string(now.actors) + " (--actors, launcher.actors)";
  }
  if (run.mode != now.mode) return "the run is " + run.mode + ", not " + now.mode + " (--mode, launcher.mode)";
  if (run.fingerprint == now.fingerprint) return {};
  const std::string prints = "fingerprint " + run.fingerprint + " in the run, " + now.fingerprint + " now";
  if (!run_config) {
    return "the configuration is not the run's (" + prints +
           "; the run's config.yaml no longer matches its checkpoint, so the key cannot be named)";
  }
  const std::string d = first_difference(*run_config, now_config);
  return d.empty() ? "the configuration is not the run's (" + prints + ")" : "the configuration differs from the run's at " + d;
}

}  // namespace airs::state
