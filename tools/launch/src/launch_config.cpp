#include "launch_config.hpp"

#include <unistd.h>

#include <algorithm>
#include <ctime>
#include <fstream>
#include <iterator>
#include <set>
#include <sstream>

#include "airs/agent/long_policy.hpp"
#include "airs/agent/short_policy.hpp"
#include "airs/config/launch_file.hpp"
#include "airs/config/limits.hpp"
#include "airs/config/yaml_reader.hpp"
#include "airs/env/config.hpp"
#include "airs/env/node_config.hpp"
#include "airs/env/scenario.hpp"
#include "airs/learn/learner_config.hpp"
#include "airs/learn/learning.hpp"
#include "physics_config.hpp"

namespace airs::launch {

namespace fs = std::filesystem;
using airs::config::ConfigError;
using airs::config::YamlReader;
using airs::config::absolute_from;
using airs::config::valid_name;
namespace limits = airs::config::limits;

namespace {

// Every section the nodes read, parsed by the parser the node uses, on the
// resolved copy they will read: a bad value fails here, before anything
// starts, naming its key.
void check_sections(const YAML::Node& resolved) {
  const YAML::Node scenario = config::child_or_null(resolved, "scenario");
  env::ScenarioConfig sc_cfg;
  if (scenario.IsMap()) {
    sc_cfg = env::parse_scenario(scenario);
  } else {
    sc_cfg.finalize();
  }
  const env::Scenario sc(sc_cfg);
  env::parse_env_node_config(config::child_or_null(resolved, "env_node"));
  agent::parse_short_policy_config(config::child_or_null(resolved, "short_agent_node"), sc_cfg.seed);
  agent::parse_long_policy_config(config::child_or_null(resolved, "long_agent_node"), sc_cfg.seed);
  learn::parse_learning_config(config::child_or_null(resolved, "learning"), sc);
  learn::parse_learner_config(config::child_or_null(resolved, "learner"));
  if (resolved["physics"]) experiments::parse_physics_config(resolved["physics"], sc_cfg);  // airs_physics's section
}

NodeSpec parse_node(const YAML::Node& entry, const std::string& path, const fs::path& launch_dir) {
  NodeSpec n;
  auto set_defaults = [&n, &path] {
    if (!valid_name(n.name)) throw ConfigError(path + ".name: expected letters, digits, '_' or '-' (got '" + n.name + "')");
    n.subcommand = n.name == "env_node" ? "serve" : "";
    n.pass_actors = n.name == "learner";
  };
  if (entry.IsScalar()) {  // shorthand: just the name
    n.name = entry.Scalar();
    set_defaults();
    return n;
  }
  YamlReader r(entry, path);
  if (!r.has("name")) throw ConfigError(path + ".name: missing");
  r.read("name", n.name);
  set_defaults();
  std::string exe;
  r.read("exe", exe);
  if (!exe.empty()) n.exe = absolute_from(launch_dir, exe).string();
  r.read("subcommand", n.subcommand);
  r.read("per_actor", n.per_actor);
  r.read("pass_actors", n.pass_actors);
  r.read("nice", n.nice);
  if (n.nice < 0 || n.nice > 19) r.fail("nice", "must be 0 to 19 (a node may only be given a lower priority)");
  const YAML::Node args = r.raw("args");
  if (args.IsDefined() && !args.IsNull()) {
    if (!args.IsSequence()) r.fail("args", "expected a list of arguments");
    for (std::size_t i = 0; i < args.size(); ++i) {
      if (!args[i].IsScalar()) r.fail("args", "expected a list of arguments");
      n.args.push_back(args[i].Scalar());
    }
  }
  r.finish();
  return n;
}

YAML::Node node_entry_yaml(const NodeSpec& n) {
  YAML::Node e;
  e["name"] = n.name;
  if (!n.exe.empty()) e["exe"] = n.exe;
  if (!n.subcommand.empty()) e["subcommand"] = n.subcommand;
  e["per_actor"] = n.per_actor;
  e["pass_actors"] = n.pass_actors;
  if (n.nice != 0) e["nice"] = n.nice;
  YAML::Node args(YAML::NodeType::Sequence);
  for (const auto& a : n.args) args.push_back(a);
  e["args"] = args;
  e["args"].SetStyle(YAML::EmitterStyle::Flow);
  return e;
}

}  // namespace

LaunchConfig load_launch(const fs::path& file, const Overrides& o) {
  LaunchConfig c;
  c.launch_file = fs::weakly_canonical(fs::absolute(file));
  const fs::path dir = c.launch_file.parent_path();
  // The file with its scenario_from chain resolved (scenario inlined).
  const YAML::Node root = config::resolve_launch_file(c.launch_file);
  const auto section = [&root](const char* key) { return config::child_or_null(root, key); };
  YamlReader r(section("launcher"), "launcher");
  r.read("domain", c.domain);
  r.read("actors", c.actors);
  const bool mode_given = r.has("mode"), episodes_given = r.has("episodes");
  r.read("mode", c.mode);
  r.read("episodes", c.episodes);
  r.read("start_timeout_s", c.start_timeout_s);
  r.read("stop_timeout_s", c.stop_timeout_s);
  r.read("kill_timeout_s", c.kill_timeout_s);
  r.read("restart", c.restart);
  r.read("max_restarts", c.max_restarts);
  r.read("restart_heartbeat_timeout_s", c.restart_heartbeat_timeout_s);
  std::string runs_dir = c.runs_dir.string();
  r.read("runs_dir", runs_dir);
  c.runs_dir = runs_dir;
  std::string profiles = "dds_profiles.xml";
  r.read("profiles", profiles);
  r.read("security", c.security);
  std::string certificates = "certs";
  r.read("certificates", certificates);
  c.wait_for_readers = config::parse_wait_for_readers(r.raw("wait_for_readers"), r.key_path("wait_for_readers"));
  const YAML::Node nodes = r.raw("nodes");
  if (!nodes.IsDefined() || nodes.IsNull()) throw ConfigError("launcher.nodes: missing (the list of nodes to start)");
  if (!nodes.IsSequence() || nodes.size() == 0) r.fail("nodes", "expected a non-empty list of {name, per_actor, args}");
  std::set<std::string> names;
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    const std::string path = "launcher.nodes[" + std::to_string(i) + "]";
    c.nodes.push_back(parse_node(nodes[i], path, dir));
    if (!names.insert(c.nodes.back().name).second) throw ConfigError(path + ".name: '" + c.nodes.back().name + "' appears twice");
  }
  r.finish();
  if (!c.wait_for_readers.empty() && names.count("env_node") == 0) {
    throw ConfigError("launcher.wait_for_readers: no env_node in launcher.nodes (its writers are what the run waits on)");
  }

  // Values the env_node section may carry when the launcher section does not.
  const YAML::Node env = section("env_node");
  const env::EnvNodeConfig env_cfg = env::parse_env_node_config(env);
  if (!mode_given && !config::child_or_null(env, "mode").IsNull()) c.mode = env_cfg.mode;
  if (!episodes_given && !config::child_or_null(env, "episodes").IsNull()) c.episodes = env_cfg.episodes;
  if (o.domain) c.domain = *o.domain;
  if (o.actors) c.actors = *o.actors;
  if (o.mode) c.mode = *o.mode;
  if (o.episodes) c.episodes = *o.episodes;
  if (c.domain < 0 || c.domain > 232) r.fail("domain", "expected a DDS domain id in [0, 232]");
  if (c.actors < 1 || c.actors > limits::kMaxActors) r.fail("actors", "expected 1 to " + std::to_string(limits::kMaxActors));
  if (c.mode != "lockstep" && c.mode != "async") r.fail("mode", "expected lockstep or async");
  if (c.episodes < 1 || c.episodes > limits::kMaxEpisodes) {
    r.fail("episodes", "must be in [1, " + std::to_string(limits::kMaxEpisodes) + "]");
  }
  for (auto [key, s] : {std::pair{"start_timeout_s", c.start_timeout_s}, std::pair{"stop_timeout_s", c.stop_timeout_s},
                        std::pair{"kill_timeout_s", c.kill_timeout_s},
                        std::pair{"restart_heartbeat_timeout_s", c.restart_heartbeat_timeout_s}}) {
    if (!(s > 0.0 && s <= 1e6)) r.fail(key, "must be in (0, 1e6] seconds");
  }
  if (c.restart != "never" && c.restart != "on-failure") r.fail("restart", "expected never or on-failure");
  if (c.max_restarts < 0 || c.max_restarts > 1000) r.fail("max_restarts", "expected 0 to 1000");
  c.profiles = absolute_from(dir, profiles);
  if (!fs::is_regular_file(c.profiles)) {
    throw ConfigError("launcher.profiles: " + c.profiles.string() + " does not exist (Fast DDS XML profiles)");
  }

  c.certificates = absolute_from(dir, certificates);
  if (c.security) {
    std::vector<std::string> needed = {"ca.pem", "governance.p7s", "permissions.p7s"};
    for (const auto& n : c.nodes) {
      needed.push_back(n.name + ".pem");
      needed.push_back(n.name + ".key");
    }
    needed.push_back(std::string(kLauncherIdentity) + ".pem");
    needed.push_back(std::string(kLauncherIdentity) + ".key");
    for (const auto& f : needed) {
      if (!fs::is_regular_file(c.certificates / f)) {
        throw ConfigError("launcher.certificates: " + (c.certificates / f).string() +
                          " does not exist (security: on; scripts/security/make_certs.sh DIR writes it)");
      }
    }
  }

  // The other sections: the sections every program accepts, or sections
  // named like a node.
  for (const auto& kv : root) {
    const std::string key = kv.first.Scalar();
    if (key == "scenario" || names.count(key) != 0 ||
        std::find(env::kLaunchFileSections.begin(), env::kLaunchFileSections.end(), key) != env::kLaunchFileSections.end()) {
      continue;
    }
    throw ConfigError(key + ": unknown section (expected launcher, scenario, scenario_from, physics, learning or a node name)");
  }

  const YAML::Node scenario = section("scenario");
  if (scenario.IsMap()) {
    const airs::env::ScenarioConfig sc = airs::env::parse_scenario(scenario);  // fails early, naming the key
    c.short_per_long = sc.short_per_long;
    c.long_per_episode = sc.long_per_episode;
  } else if (names.count("env_node") != 0) {
    throw ConfigError("scenario: missing (give scenario: or scenario_from: FILE)");
  }

  // The resolved copy, in the launch file's order.
  YAML::Node launcher;
  launcher["domain"] = c.domain;
  launcher["actors"] = c.actors;
  launcher["mode"] = c.mode;
  launcher["episodes"] = c.episodes;
  launcher["start_timeout_s"] = c.start_timeout_s;
  launcher["stop_timeout_s"] = c.stop_timeout_s;
  launcher["kill_timeout_s"] = c.kill_timeout_s;
  launcher["restart"] = c.restart;
  launcher["max_restarts"] = c.max_restarts;
  launcher["restart_heartbeat_timeout_s"] = c.restart_heartbeat_timeout_s;
  launcher["runs_dir"] = c.runs_dir.string();
  launcher["profiles"] = c.profiles.string();
  launcher["security"] = c.security;
  if (c.security) launcher["certificates"] = c.certificates.string();
  if (!c.wait_for_readers.empty()) {
    for (const auto& [topic, n] : c.wait_for_readers) launcher["wait_for_readers"][topic] = n;
    launcher["wait_for_readers"].SetStyle(YAML::EmitterStyle::Flow);
  }
  for (const auto& n : c.nodes) launcher["nodes"].push_back(node_entry_yaml(n));

  YAML::Node out(YAML::NodeType::Map);
  bool env_written = false;
  for (const auto& kv : root) {
    const std::string key = kv.first.as<std::string>();
    if (key == "launcher") {
      out["launcher"] = launcher;
    } else if (key == "env_node") {
      YAML::Node e = env.IsMap() ? YAML::Clone(env) : YAML::Node(YAML::NodeType::Map);
      e["mode"] = c.mode;
      e["episodes"] = c.episodes;
      out["env_node"] = e;
      env_written = true;
    } else {
      out[key] = YAML::Clone(kv.second);
    }
  }
  if (!out["launcher"].IsDefined()) out["launcher"] = launcher;
  if (!env_written && names.count("env_node") != 0) {
    out["env_node"]["mode"] = c.mode;
    out["env_node"]["episodes"] = c.episodes;
  }
  check_sections(out);
  c.resolved = out;
  return c;
}

void resolve_executables(LaunchConfig& c, const fs::path& build_root) {
  for (auto& n : c.nodes) {
    if (n.exe.empty()) n.exe = (build_root / n.name / n.name).string();
  }
}

std::string secure_profiles_xml(const std::string& base_xml, const fs::path& certificates, const std::string& identity) {
  const auto file = [&certificates](const std::string& name) { return "file://" + (certificates / name).string(); };
  const std::vector<std::pair<std::string, std::string>> props = {
      {"dds.sec.auth.plugin", "builtin.PKI-DH"},
      {"dds.sec.auth.builtin.PKI-DH.identity_ca", file("ca.pem")},
      {"dds.sec.auth.builtin.PKI-DH.identity_certificate", file(identity + ".pem")},
      {"dds.sec.auth.builtin.PKI-DH.private_key", file(identity + ".key")},
      {"dds.sec.access.plugin", "builtin.Access-Permissions"},
      {"dds.sec.access.builtin.Access-Permissions.permissions_ca", file("ca.pem")},
      {"dds.sec.access.builtin.Access-Permissions.governance", file("governance.p7s")},
      {"dds.sec.access.builtin.Access-Permissions.permissions", file("permissions.p7s")},
      {"dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC"},
  };
  std::string policy = "\n        <propertiesPolicy><properties>";
  for (const auto& [k, v] : props) policy += "\n          <property><name>" + k + "</name><value>" + v + "</value></property>";
  policy += "\n        </properties></propertiesPolicy>";
  // Only participant profiles have an <rtps> element.
  std::string out;
  std::size_t from = 0, count = 0;
  for (std::size_t at; (at = base_xml.find("<rtps>", from)) != std::string::npos; from = at + 6, ++count) {
    out += base_xml.substr(from, at + 6 - from) + policy;
  }
  if (count == 0) throw ConfigError("launcher.profiles: no participant profile (<rtps>) to add the security properties to");
  return out + base_xml.substr(from);
}

long long expected_steps(const LaunchConfig& c) {
  return static_cast<long long>(c.actors) * c.episodes * c.short_per_long * c.long_per_episode;
}

std::string resolved_yaml(const LaunchConfig& c, std::uint64_t run_id) {
  YAML::Emitter e;
  e << c.resolved;
  std::ostringstream out;
  out << "# Resolved by airs_launch from " << c.launch_file.string() << " (run id " << run_id << ").\n"
      << "# Every node of the run reads this file; it is itself a valid launch file.\n"
      << e.c_str() << "\n";
  return out.str();
}

void write_secure_profiles(const LaunchConfig& config, const std::filesystem::path& dir, const std::string& launcher_identity) {
  std::ifstream in(config.profiles);
  const std::string base((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::filesystem::create_directories(dir);
  std::set<std::string> identities = {launcher_identity};
  for (const auto& n : config.nodes) identities.insert(n.name);
  for (const auto& id : identities) {
    const std::filesystem::path path = secure_profiles_path(dir, id);
    std::ofstream out(path);
    out << secure_profiles_xml(base, config.certificates, id);
    if (!out) throw airs::env::ConfigError("cannot write " + path.string());
  }
}

std::vector<std::string> missing_executables(const LaunchConfig& config) {
  std::vector<std::string> out;
  for (const auto& n : config.nodes) {
    if (::access(n.exe.c_str(), X_OK) == 0 && std::filesystem::is_regular_file(n.exe)) continue;
    out.push_back("launcher.nodes: " + n.name + ": no executable " + n.exe +
                  (n.exe.find("/" + n.name + "/" + n.name) != std::string::npos
                       ? " (build the target " + n.name + ", or give exe: in the node entry)"
                       : ""));
  }
  return out;
}

}  // namespace airs::launch
