#include "launch_config.hpp"

#include <algorithm>
#include <ctime>
#include <set>
#include <sstream>

#include "airs/env/config.hpp"
#include "airs/env/yaml_reader.hpp"

namespace airs::launch {

namespace fs = std::filesystem;
using airs::env::ConfigError;
using airs::env::YamlReader;

namespace {

// Sections the launcher knows belong to nodes; a section named like an entry
// of launcher.nodes is accepted too.
const std::vector<std::string> kNodeSections = {"scenario", "physics", "env_node", "learning", "short_agent_node",
                                                "long_agent_node", "learner"};

YAML::Node load_yaml(const fs::path& file) {
  try {
    return YAML::LoadFile(file.string());
  } catch (const YAML::BadFile&) {
    throw ConfigError(file.string() + ": cannot open");
  } catch (const YAML::Exception& e) {
    throw ConfigError(file.string() + ": " + e.what());
  }
}

bool valid_name(const std::string& s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-';
  });
}

fs::path absolute_from(const fs::path& base_dir, const std::string& p) {
  const fs::path path(p);
  return (path.is_absolute() ? path : base_dir / path).lexically_normal();
}

// `over` on top of `base`: mappings merge key by key, anything else replaces.
YAML::Node merge(const YAML::Node& base, const YAML::Node& over) {
  if (!base.IsMap() || !over.IsMap()) return YAML::Clone(over);
  YAML::Node out = YAML::Clone(base);
  for (const auto& kv : over) {
    const std::string key = kv.first.as<std::string>();
    out[key] = out[key].IsDefined() ? merge(out[key], kv.second) : YAML::Clone(kv.second);
  }
  return out;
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
  const std::string where = c.launch_file.string();
  const YAML::Node root = load_yaml(c.launch_file);
  if (!root.IsMap()) throw ConfigError(where + ": expected a mapping of sections at the top level");

  // launcher: the only section read here, strictly.
  // (A missing key yields an invalid node, which yaml-cpp throws on: use a null one.)
  const auto section = [&root](const char* key) { return root[key].IsDefined() ? root[key] : YAML::Node(); };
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

  // Values a node section may carry when the launcher section does not.
  const YAML::Node env = section("env_node");
  if (env.IsDefined() && !env.IsNull() && !env.IsMap()) throw ConfigError("env_node: expected a mapping");
  const auto env_scalar = [&env](const char* key) { return env.IsMap() && env[key].IsDefined() && env[key].IsScalar(); };
  if (!mode_given && env_scalar("mode")) c.mode = env["mode"].Scalar();
  if (!episodes_given && env_scalar("episodes")) {
    YamlReader er(env, "env_node");
    er.read("episodes", c.episodes);
  }
  if (o.domain) c.domain = *o.domain;
  if (o.actors) c.actors = *o.actors;
  if (o.mode) c.mode = *o.mode;
  if (o.episodes) c.episodes = *o.episodes;
  if (c.domain < 0 || c.domain > 232) r.fail("domain", "expected a DDS domain id in [0, 232]");
  if (c.actors < 1 || c.actors > 256) r.fail("actors", "expected 1 to 256");
  if (c.mode != "lockstep" && c.mode != "async") r.fail("mode", "expected lockstep or async");
  if (c.episodes < 1) r.fail("episodes", "must be >= 1");
  if (!(c.start_timeout_s > 0.0)) r.fail("start_timeout_s", "must be > 0");
  if (!(c.stop_timeout_s > 0.0)) r.fail("stop_timeout_s", "must be > 0");
  if (!(c.kill_timeout_s > 0.0)) r.fail("kill_timeout_s", "must be > 0");
  if (c.restart != "never" && c.restart != "on-failure") r.fail("restart", "expected never or on-failure");
  if (c.max_restarts < 0 || c.max_restarts > 1000) r.fail("max_restarts", "expected 0 to 1000");
  if (!(c.restart_heartbeat_timeout_s > 0.0)) r.fail("restart_heartbeat_timeout_s", "must be > 0");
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

  // The other sections: known node sections or sections named like a node.
  for (const auto& kv : root) {
    const std::string key = kv.first.as<std::string>();
    if (key == "launcher" || key == "scenario_from" || names.count(key) != 0 ||
        std::find(kNodeSections.begin(), kNodeSections.end(), key) != kNodeSections.end()) {
      continue;
    }
    throw ConfigError(key + ": unknown section (expected launcher, scenario, scenario_from, physics, learning or a node name)");
  }

  // scenario_from: inline the other file's scenario, then merge ours on top.
  const YAML::Node own_scenario = section("scenario");
  const bool has_own = own_scenario.IsDefined() && !own_scenario.IsNull();
  const YAML::Node scenario = [&] {
    if (!root["scenario_from"].IsDefined()) return has_own ? YAML::Clone(own_scenario) : YAML::Node();
    if (!root["scenario_from"].IsScalar()) throw ConfigError("scenario_from: expected a file name");
    const fs::path from = absolute_from(dir, root["scenario_from"].Scalar());
    const YAML::Node other = load_yaml(from);
    if (!other.IsMap() || !other["scenario"].IsDefined() || !other["scenario"].IsMap()) throw ConfigError("scenario_from: " + from.string() + " has no scenario: section");
    return has_own ? merge(other["scenario"], own_scenario) : YAML::Clone(other["scenario"]);
  }();
  if (scenario.IsDefined() && !scenario.IsNull()) {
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
  for (const auto& n : c.nodes) launcher["nodes"].push_back(node_entry_yaml(n));

  YAML::Node out(YAML::NodeType::Map);
  bool scenario_written = false;
  auto put_scenario = [&] {
    if (!scenario_written && scenario.IsDefined() && !scenario.IsNull()) out["scenario"] = scenario;
    scenario_written = true;
  };
  bool env_written = false;
  for (const auto& kv : root) {
    const std::string key = kv.first.as<std::string>();
    if (key == "launcher") {
      out["launcher"] = launcher;
    } else if (key == "scenario" || key == "scenario_from") {
      put_scenario();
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

}  // namespace airs::launch
