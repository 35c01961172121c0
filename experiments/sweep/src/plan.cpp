#include "plan.hpp"

#include <algorithm>
#include <set>

#include "airs/config/launch_file.hpp"
#include "airs/config/limits.hpp"
#include "airs/config/yaml_reader.hpp"

namespace airs::sweep {

namespace fs = std::filesystem;
using airs::config::ConfigError;
using airs::config::YamlReader;
using airs::config::absolute_from;
using airs::config::describe;
using airs::config::valid_name;

namespace {

bool defined(const YAML::Node& n) { return n.IsDefined() && !n.IsNull(); }

YAML::Node child(const YAML::Node& map, const std::string& key) { return config::child_or_null(map, key); }

std::vector<std::string> split_path(const std::string& key_path, const std::string& where) {
  std::vector<std::string> parts;
  std::size_t start = 0;
  while (true) {
    const std::size_t dot = key_path.find('.', start);
    parts.push_back(key_path.substr(start, dot == std::string::npos ? std::string::npos : dot - start));
    if (parts.back().empty()) throw ConfigError(where + ": '" + key_path + "' is not a key path like section.key");
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  return parts;
}

YAML::Node set_path(const YAML::Node& node, const std::vector<std::string>& keys, std::size_t i,
                    const YAML::Node& value, const std::string& key_path) {
  if (i == keys.size()) return config::merge_yaml(node, value);
  YAML::Node out = defined(node) ? YAML::Clone(node) : YAML::Node(YAML::NodeType::Map);
  if (!out.IsMap()) {
    std::string prefix;
    for (std::size_t k = 0; k < i; ++k) prefix += (k ? "." : "") + keys[k];
    throw ConfigError(key_path + ": " + prefix + " is not a mapping (got " + describe(node) + ")");
  }
  out[keys[i]] = set_path(child(out, keys[i]), keys, i + 1, value, key_path);
  return out;
}

// A mapping of key paths -> values (null: empty), checked.
YAML::Node read_overrides(const YAML::Node& n, const std::string& where) {
  if (!defined(n)) return YAML::Node(YAML::NodeType::Map);
  if (!n.IsMap()) throw ConfigError(where + ": expected a mapping of key paths to values (got " + describe(n) + ")");
  for (const auto& kv : n) {
    if (!kv.first.IsScalar()) throw ConfigError(where + ": keys must be key paths like short_agent_node.policy");
    split_path(kv.first.Scalar(), where + "." + kv.first.Scalar());
  }
  return YAML::Clone(n);
}

std::vector<std::uint64_t> read_seeds(const YAML::Node& n, const std::string& where) {
  std::vector<std::uint64_t> seeds;
  auto one = [&](const YAML::Node& s, const std::string& at) {
    std::uint64_t v = 0;
    try {
      if (!s.IsScalar() || s.Scalar().empty() || s.Scalar()[0] == '-') throw YAML::Exception(YAML::Mark(), "");
      v = s.as<std::uint64_t>();
    } catch (const YAML::Exception&) {
      throw ConfigError(at + ": expected a non-negative integer seed (got " + describe(s) + ")");
    }
    return v;
  };
  if (n.IsScalar()) {  // a count: seeds 1..N
    const std::uint64_t count = one(n, where);
    if (count < 1 || count > 10000) throw ConfigError(where + ": a seed count must be in [1, 10000] (got " + n.Scalar() + ")");
    for (std::uint64_t s = 1; s <= count; ++s) seeds.push_back(s);
    return seeds;
  }
  if (!n.IsSequence() || n.size() == 0) throw ConfigError(where + ": expected a count or a non-empty list of seeds (got " + describe(n) + ")");
  std::set<std::uint64_t> seen;
  for (std::size_t i = 0; i < n.size(); ++i) {
    const std::string at = where + "[" + std::to_string(i) + "]";
    seeds.push_back(one(n[i], at));
    if (!seen.insert(seeds.back()).second) throw ConfigError(at + ": seed " + std::to_string(seeds.back()) + " appears twice");
  }
  return seeds;
}

std::vector<YAML::Node> read_values(const YAML::Node& n, const std::string& where) {
  if (!n.IsDefined() || !n.IsSequence() || n.size() == 0) {
    throw ConfigError(where + ": expected a non-empty list of values (got " + describe(n) + ")");
  }
  std::vector<YAML::Node> values;
  std::set<std::string> labels;
  for (std::size_t i = 0; i < n.size(); ++i) {
    if (!defined(n[i])) throw ConfigError(where + "[" + std::to_string(i) + "]: a value must not be null");
    values.push_back(YAML::Clone(n[i]));
    const std::string label = value_label(n[i]);
    if (!labels.insert(label).second) {
      throw ConfigError(where + "[" + std::to_string(i) + "]: " + describe(n[i]) + " gives the same directory name '" + label + "' as an earlier value");
    }
  }
  return values;
}

int read_episodes(const YAML::Node& n, const std::string& where) {
  long long v = 0;
  try {
    v = n.as<long long>();
  } catch (const YAML::Exception&) {
    throw ConfigError(where + ": expected an integer >= 1 (got " + describe(n) + ")");
  }
  if (v < 1 || v > config::limits::kMaxEpisodes) {
    throw ConfigError(where + ": expected an integer in [1, " + std::to_string(config::limits::kMaxEpisodes) + "] (got " +
                      describe(n) + ")");
  }
  return static_cast<int>(v);
}

Profile parse_profile(const YAML::Node& n, const std::string& where) {
  Profile p;
  YamlReader r(n, where);
  if (r.has("episodes")) p.episodes = read_episodes(r.raw("episodes"), r.key_path("episodes"));
  if (r.has("seeds")) p.seeds = read_seeds(r.raw("seeds"), r.key_path("seeds"));
  if (r.has("values")) p.values = read_values(r.raw("values"), r.key_path("values"));
  p.overrides = read_overrides(r.raw("overrides"), r.key_path("overrides"));
  r.finish();
  return p;
}

std::string join(const std::vector<std::string>& v, const std::string& sep) {
  std::string out;
  for (const auto& s : v) out += (out.empty() ? "" : sep) + s;
  return out;
}

}  // namespace

std::string emit(const YAML::Node& node) {
  YAML::Emitter e;
  e << node;
  return std::string(e.c_str()) + "\n";
}

std::string value_label(const YAML::Node& value) {
  std::string text;
  if (value.IsScalar()) {
    text = value.Scalar();
  } else {
    YAML::Emitter e;
    e << YAML::Flow << value;
    text = e.c_str();
  }
  for (char& c : text) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' ||
                    c == '_' || c == '+' || c == '-';
    if (!ok) c = '_';
  }
  return text.empty() ? "_" : text;
}

YAML::Node with_override(const YAML::Node& root, const std::string& key_path, const YAML::Node& value) {
  return set_path(root, split_path(key_path, key_path), 0, value, key_path);
}

YAML::Node with_overrides(const YAML::Node& root, const YAML::Node& overrides) {
  YAML::Node out = YAML::Clone(root);
  if (!defined(overrides)) return out;
  for (const auto& kv : overrides) out = with_override(out, kv.first.Scalar(), kv.second);
  return out;
}

namespace {

Plan parse_plan_sections(const YAML::Node& root, const fs::path& file) {
  Plan p;
  p.file = fs::absolute(file).lexically_normal();
  const fs::path dir = p.file.parent_path();
  if (!root.IsMap()) throw ConfigError(p.file.string() + ": expected a mapping (base, schemes, seeds, ...)");
  YamlReader r(root, "");  // top-level keys come out as ".key"; parse_plan strips the dot
  const auto at = [](const std::string& k) { return k; };
  std::string description;
  r.read("description", description);
  if (!r.has("base")) throw ConfigError("base: missing (the launch file every run derives from, relative to the plan)");
  std::string base;
  r.read("base", base);
  p.base = absolute_from(dir, base);
  if (!fs::is_regular_file(p.base)) throw ConfigError("base: " + p.base.string() + " does not exist");
  if (r.has("episodes")) p.episodes = read_episodes(r.raw("episodes"), at("episodes"));
  if (r.has("seeds")) p.seeds = read_seeds(r.raw("seeds"), at("seeds"));
  if (r.has("seed_keys")) {
    const YAML::Node k = r.raw("seed_keys");
    if (!k.IsSequence()) throw ConfigError("seed_keys: expected a list of key paths (got " + describe(k) + ")");
    p.seed_keys.clear();
    for (std::size_t i = 0; i < k.size(); ++i) {
      const std::string where = "seed_keys[" + std::to_string(i) + "]";
      if (!k[i].IsScalar()) throw ConfigError(where + ": expected a key path");
      split_path(k[i].Scalar(), where);
      p.seed_keys.push_back(k[i].Scalar());
    }
  }
  p.overrides = read_overrides(r.raw("overrides"), at("overrides"));

  if (r.has("sweep")) {
    YamlReader s = r.child("sweep");
    SweepParam sp;
    if (!s.has("key")) throw ConfigError("sweep.key: missing (a key path such as scenario.sizes.airs_elements)");
    s.read("key", sp.key);
    const std::vector<std::string> parts = split_path(sp.key, "sweep.key");
    sp.name = parts.back();
    s.read("name", sp.name);
    if (!valid_name(sp.name)) throw ConfigError("sweep.name: expected letters, digits, '_' or '-' (got '" + sp.name + "')");
    if (!s.has("values")) throw ConfigError("sweep.values: missing (the list of values of " + sp.key + ")");
    sp.values = read_values(s.raw("values"), "sweep.values");
    s.finish();
    p.sweep = std::move(sp);
  }

  const YAML::Node schemes = r.raw("schemes");
  if (!defined(schemes)) throw ConfigError("schemes: missing (a list of {name, overrides})");
  if (!schemes.IsSequence() || schemes.size() == 0) throw ConfigError("schemes: expected a non-empty list of {name, overrides}");
  std::set<std::string> names;
  for (std::size_t i = 0; i < schemes.size(); ++i) {
    const std::string where = "schemes[" + std::to_string(i) + "]";
    YamlReader s(schemes[i], where);
    Scheme sc;
    if (!s.has("name")) throw ConfigError(where + ".name: missing");
    s.read("name", sc.name);
    if (!valid_name(sc.name)) throw ConfigError(where + ".name: expected letters, digits, '_' or '-' (got '" + sc.name + "')");
    if (!names.insert(sc.name).second) throw ConfigError(where + ".name: '" + sc.name + "' appears twice");
    std::string scheme_description;
    s.read("description", scheme_description);
    sc.overrides = read_overrides(s.raw("overrides"), where + ".overrides");
    s.finish();
    p.schemes.push_back(std::move(sc));
  }

  const YAML::Node profiles = r.raw("profiles");
  if (defined(profiles)) {
    if (!profiles.IsMap()) throw ConfigError("profiles: expected a mapping of profile name -> {episodes, seeds, values, overrides}");
    for (const auto& kv : profiles) {
      const std::string name = kv.first.as<std::string>();
      if (!valid_name(name)) throw ConfigError("profiles." + name + ": a profile name is letters, digits, '_' or '-'");
      p.profiles[name] = parse_profile(kv.second, "profiles." + name);
      if (p.profiles[name].values && !p.sweep) throw ConfigError("profiles." + name + ".values: the plan has no sweep:");
    }
  }
  try {
    r.finish();
  } catch (const ConfigError& e) {
    throw ConfigError(std::string(e.what()) + " (expected base, episodes, seeds, seed_keys, overrides, sweep, schemes, profiles, description)");
  }
  return p;
}

}  // namespace

Plan parse_plan(const YAML::Node& root, const fs::path& file) {
  try {
    return parse_plan_sections(root, file);
  } catch (const ConfigError& e) {
    std::string msg = e.what();
    if (!msg.empty() && msg[0] == '.') msg.erase(0, 1);
    throw ConfigError(fs::absolute(file).lexically_normal().string() + ": " + msg);
  }
}

Plan load_plan(const fs::path& file) {
  const fs::path abs = fs::absolute(file).lexically_normal();
  try {
    return parse_plan(config::load_yaml_file(abs), abs);
  } catch (const YAML::Exception& e) {
    throw ConfigError(abs.string() + ": " + e.what());
  }
}

Plan apply_profile(const Plan& plan, const std::string& name) {
  Plan p = plan;
  p.overrides = YAML::Clone(plan.overrides);
  if (!name.empty()) {
    const auto it = plan.profiles.find(name);
    if (it == plan.profiles.end()) {
      std::vector<std::string> known;
      for (const auto& kv : plan.profiles) known.push_back(kv.first);
      throw ConfigError("--profile: no profile '" + name + "' in " + plan.file.string() +
                        (known.empty() ? " (it defines none)" : " (it defines " + join(known, ", ") + ")"));
    }
    const Profile& pr = it->second;
    if (pr.episodes) p.episodes = *pr.episodes;
    if (pr.seeds) p.seeds = *pr.seeds;
    if (pr.values) p.sweep->values = *pr.values;
    if (defined(pr.overrides)) {
      for (const auto& kv : pr.overrides) p.overrides[kv.first.Scalar()] = YAML::Clone(kv.second);
    }
  }
  const std::string from = name.empty() ? "" : " (nor in profiles." + name + ")";
  if (p.episodes < 1) throw ConfigError("episodes: missing" + from + "; give the episodes per run");
  if (p.seeds.empty()) throw ConfigError("seeds: missing" + from + "; give a count or a list of seeds");
  return p;
}

YAML::Node resolve_base(const fs::path& launch_file) {
  const fs::path file = fs::absolute(launch_file).lexically_normal();
  const fs::path dir = file.parent_path();
  YAML::Node out = config::resolve_launch_file(file);
  const YAML::Node& resolved = out;
  if (!resolved["launcher"].IsDefined()) return out;  // launcher paths made absolute: the run's file lives elsewhere
  const YAML::Node given = child(out, "launcher");
  YAML::Node l = defined(given) ? YAML::Clone(given) : YAML::Node(YAML::NodeType::Map);
  if (!l.IsMap()) throw ConfigError(file.string() + ": launcher: expected a mapping");
  const YAML::Node profiles = child(l, "profiles");
  l["profiles"] = absolute_from(dir, profiles.IsScalar() ? profiles.Scalar() : "dds_profiles.xml").string();
  const YAML::Node nodes = child(l, "nodes");
  if (nodes.IsSequence()) {
    for (std::size_t i = 0; i < nodes.size(); ++i) {
      YAML::Node entry = nodes[i];
      const YAML::Node exe = entry.IsMap() ? child(entry, "exe") : YAML::Node();
      if (exe.IsScalar() && !exe.Scalar().empty()) entry["exe"] = absolute_from(dir, exe.Scalar()).string();
    }
  }
  out["launcher"] = l;
  return out;
}

ExpandedPlan expand(const Plan& plan, const std::string& profile) {
  ExpandedPlan x;
  x.plan = apply_profile(plan, profile);
  x.profile = profile;
  const Plan& p = x.plan;
  const YAML::Node common = with_overrides(resolve_base(p.base), p.overrides);
  const std::vector<YAML::Node> points = p.sweep ? p.sweep->values : std::vector<YAML::Node>{YAML::Node()};
  for (std::uint64_t seed : p.seeds) {
    for (const YAML::Node& value : points) {
      for (const Scheme& scheme : p.schemes) {
        RunSpec run;
        run.scheme = scheme.name;
        run.seed = seed;
        run.episodes = p.episodes;
        YAML::Node launch = YAML::Clone(common);  // a copy: the runs after this one must not see its overrides
        fs::path rel = scheme.name;
        if (p.sweep) {
          run.value = value.IsScalar() ? value.Scalar() : value_label(value);
          run.point = p.sweep->name + "=" + value_label(value);
          launch = with_override(launch, p.sweep->key, value);
          rel /= run.point;
        }
        launch = with_overrides(launch, scheme.overrides);
        for (const std::string& key : p.seed_keys) launch = with_override(launch, key, YAML::Node(seed));
        launch = with_override(launch, "launcher.episodes", YAML::Node(p.episodes));
        if (child(child(launch, "env_node"), "episodes").IsDefined()) {  // the launcher overwrites it; say so here too
          launch = with_override(launch, "env_node.episodes", YAML::Node(p.episodes));
        }
        const YAML::Node actors = child(child(launch, "launcher"), "actors");
        if (actors.IsScalar()) {
          try {
            run.actors = std::max(1, actors.as<int>());
          } catch (const YAML::Exception&) {
            throw ConfigError("launcher.actors: expected an integer (got " + describe(actors) + ")");
          }
        }
        run.rel_dir = rel / ("seed" + std::to_string(seed));
        // The header names no plan file: a renamed plan with the same content keeps its runs.
        run.launch_yaml = "# Derived by airs_sweep for run " + run.rel_dir.string() + "; a launch file for airs_launch.\n" +
                          emit(launch);
        x.runs.push_back(std::move(run));
      }
    }
  }
  return x;
}

std::string expanded_plan_yaml(const ExpandedPlan& x) {
  const Plan& p = x.plan;
  YAML::Node n(YAML::NodeType::Map);
  n["plan_file"] = p.file.string();
  n["profile"] = x.profile;
  n["base"] = p.base.string();
  n["episodes"] = p.episodes;
  for (std::uint64_t s : p.seeds) n["seeds"].push_back(s);
  n["seeds"].SetStyle(YAML::EmitterStyle::Flow);
  for (const auto& k : p.seed_keys) n["seed_keys"].push_back(k);
  n["seed_keys"].SetStyle(YAML::EmitterStyle::Flow);
  n["overrides"] = defined(p.overrides) ? YAML::Clone(p.overrides) : YAML::Node(YAML::NodeType::Map);
  if (p.sweep) {
    n["sweep"]["key"] = p.sweep->key;
    n["sweep"]["name"] = p.sweep->name;
    for (const auto& v : p.sweep->values) n["sweep"]["values"].push_back(YAML::Clone(v));
    n["sweep"]["values"].SetStyle(YAML::EmitterStyle::Flow);
  } else {
    n["sweep"] = YAML::Node(YAML::NodeType::Null);
  }
  for (const Scheme& s : p.schemes) {
    YAML::Node e;
    e["name"] = s.name;
    e["overrides"] = defined(s.overrides) ? YAML::Clone(s.overrides) : YAML::Node(YAML::NodeType::Map);
    n["schemes"].push_back(e);
  }
  for (const RunSpec& r : x.runs) {
    YAML::Node e;
    e["dir"] = r.rel_dir.string();
    e["scheme"] = r.scheme;
    e["value"] = r.value;
    e["point"] = r.point;
    e["seed"] = r.seed;
    e["episodes"] = r.episodes;
    e["actors"] = r.actors;
    e["launch"] = r.rel_launch().string();
    e.SetStyle(YAML::EmitterStyle::Flow);
    n["runs"].push_back(e);
  }
  return "# Expanded by airs_sweep: the plan after its profile, and every run (seed-major, the order they run in).\n"
         "# Each run: <dir>/ is its airs_launch run directory, <dir>.yaml its launch file, <dir>.log the launcher's output.\n" +
         emit(n);
}

}  // namespace airs::sweep
