#include "sample_json.hpp"

#include <algorithm>
#include <array>
#include <vector>

namespace airs::ops {

using Json = nlohmann::ordered_json;

namespace {

template <typename V>
Json seq(const V& v, const JsonOptions& o) {
  if (o.full || v.size() <= o.max_inline) return Json(std::vector<typename V::value_type>(v.begin(), v.end()));
  double lo = static_cast<double>(v[0]), hi = lo, sum = 0.0;
  for (const auto& x : v) {
    const double d = static_cast<double>(x);
    lo = std::min(lo, d);
    hi = std::max(hi, d);
    sum += d;
  }
  Json head = Json::array();
  for (std::size_t i = 0; i < 4 && i < v.size(); ++i) head.push_back(v[i]);
  return Json{{"len", v.size()}, {"min", lo}, {"max", hi}, {"mean", sum / static_cast<double>(v.size())}, {"head", head}};
}

Json arr3(const std::array<double, 3>& a) { return Json::array({a[0], a[1], a[2]}); }

const char* command_name(msg::RunCommand c) {
  switch (c) {
    case msg::RUN_START: return "RUN_START";
    case msg::RUN_STOP: return "RUN_STOP";
    case msg::RUN_CHECKPOINT: return "RUN_CHECKPOINT";
  }
  return "UNKNOWN";
}

}  // namespace

Json to_json(const msg::SampleHeader& h) {
  return Json{{"contract_version", h.contract_version()}, {"run_id", h.run_id()}, {"actor_id", h.actor_id()},
              {"episode", h.episode()},  {"long_index", h.long_index()}, {"short_index", h.short_index()},
              {"seq", h.seq()},          {"stamp_ns", h.stamp_ns()}};
}

Json to_json(const msg::ShortState& s, const JsonOptions& o) {
  return Json{{"header", to_json(s.header())},
              {"num_ues", s.num_ues()},
              {"ap_antennas", s.ap_antennas()},
              {"airs_elements", s.airs_elements()},
              {"workload_bits", seq(s.workload_bits(), o)},
              {"h_as", seq(s.h_as(), o)},
              {"h_ua", seq(s.h_ua(), o)},
              {"prev_rate_bps", seq(s.prev_rate_bps(), o)},
              {"airs_position_m", arr3(s.airs_position_m())},
              {"airs_grid_index", s.airs_grid_index()},
              {"min_policy_version", s.min_policy_version()}};
}

Json to_json(const msg::ShortAction& s, const JsonOptions& o) {
  return Json{{"header", to_json(s.header())},
              {"state_seq", s.state_seq()},
              {"offload_ratio", seq(s.offload_ratio(), o)},
              {"airs_phase", seq(s.airs_phase(), o)},
              {"policy_version", s.policy_version()},
              {"decide_ns", s.decide_ns()}};
}

Json to_json(const msg::StepOutcome& s, const JsonOptions& o) {
  return Json{{"header", to_json(s.header())},
              {"num_ues", s.num_ues()},
              {"ap_antennas", s.ap_antennas()},
              {"airs_elements", s.airs_elements()},
              {"workload_bits", seq(s.workload_bits(), o)},
              {"h_as", seq(s.h_as(), o)},
              {"h_ua", seq(s.h_ua(), o)},
              {"prev_rate_bps", seq(s.prev_rate_bps(), o)},
              {"airs_position_m", arr3(s.airs_position_m())},
              {"airs_grid_index", s.airs_grid_index()},
              {"offload_ratio", seq(s.offload_ratio(), o)},
              {"airs_phase", seq(s.airs_phase(), o)},
              {"policy_version", s.policy_version()},
              {"sinr", seq(s.sinr(), o)},
              {"rate_bps", seq(s.rate_bps(), o)},
              {"latency_s", seq(s.latency_s(), o)},
              {"energy_j", seq(s.energy_j(), o)},
              {"utility", seq(s.utility(), o)},
              {"r_out", seq(s.r_out(), o)},
              {"reward", s.reward()},
              {"episode_end", s.episode_end()}};
}

Json to_json(const msg::LongState& s, const JsonOptions& o) {
  return Json{{"header", to_json(s.header())},
              {"num_ues", s.num_ues()},
              {"ap_antennas", s.ap_antennas()},
              {"airs_position_m", arr3(s.airs_position_m())},
              {"airs_grid_index", s.airs_grid_index()},
              {"grid_size", s.grid_size()},
              {"g_last", seq(s.g_last(), o)},
              {"last_long_reward", s.last_long_reward()},
              {"min_policy_version", s.min_policy_version()}};
}

Json to_json(const msg::LongAction& s, const JsonOptions&) {
  return Json{{"header", to_json(s.header())},
              {"state_seq", s.state_seq()},
              {"airs_grid_index", s.airs_grid_index()},
              {"policy_version", s.policy_version()}};
}

Json to_json(const msg::LongOutcome& s, const JsonOptions& o) {
  return Json{{"header", to_json(s.header())},
              {"airs_grid_index", s.airs_grid_index()},
              {"airs_position_m", arr3(s.airs_position_m())},
              {"g_last", seq(s.g_last(), o)},
              {"reward", s.reward()},
              {"episode_end", s.episode_end()}};
}

Json to_json(const msg::PolicyWeights& s, const JsonOptions& o) {
  return Json{{"header", to_json(s.header())}, {"policy", s.policy()}, {"version", s.version()},
              {"format", s.format()},          {"blob", seq(s.blob(), o)}, {"crc32", s.crc32()}};
}

Json to_json(const msg::RunControl& s, const JsonOptions&) {
  return Json{{"header", to_json(s.header())}, {"command", command_name(s.command())}, {"target", s.target()}};
}

Json to_json(const msg::Heartbeat& s, const JsonOptions&) {
  return Json{{"header", to_json(s.header())},
              {"node", s.node()},
              {"state", s.state()},
              {"received", s.received()},
              {"rejected", s.rejected()},
              {"published", s.published()},
              {"lag", s.lag()},
              {"steps_per_s", s.steps_per_s()},
              {"rss_kb", s.rss_kb()},
              {"steps", s.steps()},
              {"episodes_done", s.episodes_done()},
              {"last_episode_reward", s.last_episode_reward()}};
}

}  // namespace airs::ops
