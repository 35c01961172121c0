#include "airs/dds/validate.hpp"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <sstream>

#include <spdlog/spdlog.h>

#include "airs/config/limits.hpp"
#include "airs/protocol/schedule.hpp"
#include "airs/state/files.hpp"
#include "airs/tensors/policy_format.hpp"

namespace airs::dds {

const char* reject_name(Reject r) {
  switch (r) {
    case Reject::kNone: return "none";
    case Reject::kContract: return "contract";
    case Reject::kRunId: return "run_id";
    case Reject::kSize: return "size";
    case Reject::kRange: return "range";
    case Reject::kNonFinite: return "non_finite";
    case Reject::kStale: return "stale";
    case Reject::kCount: break;
  }
  return "?";
}

namespace {

Verdict bad(Reject kind, const std::string& why) { return {kind, why}; }

template <typename Seq>
Verdict sized(const Seq& v, std::size_t n, const char* name) {
  if (v.size() != n) {
    std::ostringstream os;
    os << name << " has " << v.size() << " entries, expected " << n;
    return bad(Reject::kSize, os.str());
  }
  return {};
}

template <typename Seq>
Verdict finite(const Seq& v, const char* name) {
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (!std::isfinite(static_cast<double>(v[i]))) return bad(Reject::kNonFinite, std::string(name) + "[" + std::to_string(i) + "] is not finite");
  }
  return {};
}

template <typename Seq>
Verdict within(const Seq& v, double lo, double hi, const char* name) {
  for (std::size_t i = 0; i < v.size(); ++i) {
    const double x = static_cast<double>(v[i]);
    if (!(x >= lo && x <= hi)) {
      std::ostringstream os;
      os << name << "[" << i << "] = " << x << " is outside [" << lo << ", " << hi << "]";
      return bad(Reject::kRange, os.str());
    }
  }
  return {};
}

#define AIRS_CHECK(expr)       \
  do {                         \
    Verdict v_ = (expr);       \
    if (!v_.ok()) return v_;   \
  } while (false)

Verdict sizes(std::uint32_t k, std::uint32_t m, std::uint32_t na, const Expected& e) {
  if (k != e.num_ues || m != e.ap_antennas || na != e.airs_elements) {
    std::ostringstream os;
    os << "sizes K=" << k << " M=" << m << " N_A=" << na << ", expected K=" << e.num_ues << " M=" << e.ap_antennas
       << " N_A=" << e.airs_elements;
    return bad(Reject::kSize, os.str());
  }
  return {};
}

Verdict position(const std::array<double, 3>& p) {
  for (double c : p) {
    if (!std::isfinite(c)) return bad(Reject::kNonFinite, "airs_position_m is not finite");
  }
  return {};
}

Verdict grid_index(std::int32_t idx, const Expected& e) {
  if (idx < 0 || idx >= e.grid_size) {
    return bad(Reject::kRange, "airs_grid_index " + std::to_string(idx) + " outside [0, " + std::to_string(e.grid_size) + ")");
  }
  return {};
}

}  // namespace

Verdict check_header(const msg::SampleHeader& h, const Expected& e) {
  if (h.contract_version() != msg::AIRS_CONTRACT_VERSION) {
    return bad(Reject::kContract, "contract version " + std::to_string(h.contract_version()) + ", expected " +
                                      std::to_string(msg::AIRS_CONTRACT_VERSION));
  }
  if (h.run_id() != e.run_id) return bad(Reject::kRunId, "run id " + std::to_string(h.run_id()) + " is not ours");
  if (h.seq() == 0) return bad(Reject::kRange, "seq 0 (sequence numbers start at 1)");
  if (h.episode() < 0 || h.long_index() < 0 || h.long_index() >= e.long_per_episode || h.short_index() < 0 ||
      h.short_index() >= e.short_per_long) {
    std::ostringstream os;
    os << "clock (" << h.episode() << ", " << h.long_index() << ", " << h.short_index() << ") out of range";
    return bad(Reject::kRange, os.str());
  }
  return {};
}

Verdict check(const msg::ShortState& s, const Expected& e) {
  AIRS_CHECK(check_header(s.header(), e));
  AIRS_CHECK(sizes(s.num_ues(), s.ap_antennas(), s.airs_elements(), e));
  const std::size_t k = e.num_ues, m = e.ap_antennas, na = e.airs_elements;
  AIRS_CHECK(sized(s.workload_bits(), k, "workload_bits"));
  AIRS_CHECK(sized(s.h_as(), 2 * na * m, "h_as"));
  AIRS_CHECK(sized(s.h_ua(), 2 * na * k, "h_ua"));
  AIRS_CHECK(sized(s.prev_rate_bps(), k, "prev_rate_bps"));
  AIRS_CHECK(finite(s.workload_bits(), "workload_bits"));
  AIRS_CHECK(finite(s.h_as(), "h_as"));
  AIRS_CHECK(finite(s.h_ua(), "h_ua"));
  AIRS_CHECK(finite(s.prev_rate_bps(), "prev_rate_bps"));
  // The bounds the config parsers hold every scenario to (airs/config/limits.hpp).
  AIRS_CHECK(within(s.workload_bits(), 0.0, config::limits::kMaxWorkloadBits, "workload_bits"));
  AIRS_CHECK(within(s.prev_rate_bps(), 0.0, config::limits::kMaxRateBps, "prev_rate_bps"));
  AIRS_CHECK(position(s.airs_position_m()));
  AIRS_CHECK(grid_index(s.airs_grid_index(), e));
  return {};
}

Verdict check(const msg::ShortAction& a, const Expected& e) {
  AIRS_CHECK(check_header(a.header(), e));
  AIRS_CHECK(sized(a.offload_ratio(), e.num_ues, "offload_ratio"));
  AIRS_CHECK(sized(a.airs_phase(), e.airs_elements, "airs_phase"));
  AIRS_CHECK(finite(a.offload_ratio(), "offload_ratio"));
  AIRS_CHECK(finite(a.airs_phase(), "airs_phase"));
  AIRS_CHECK(within(a.offload_ratio(), 0.0, 1.0, "offload_ratio"));
  return {};
}

Verdict check(const msg::StepOutcome& o, const Expected& e) {
  AIRS_CHECK(check_header(o.header(), e));
  AIRS_CHECK(sizes(o.num_ues(), o.ap_antennas(), o.airs_elements(), e));
  const std::size_t k = e.num_ues, m = e.ap_antennas, na = e.airs_elements;
  AIRS_CHECK(sized(o.workload_bits(), k, "workload_bits"));
  AIRS_CHECK(sized(o.h_as(), 2 * na * m, "h_as"));
  AIRS_CHECK(sized(o.h_ua(), 2 * na * k, "h_ua"));
  AIRS_CHECK(sized(o.prev_rate_bps(), k, "prev_rate_bps"));
  AIRS_CHECK(sized(o.offload_ratio(), k, "offload_ratio"));
  AIRS_CHECK(sized(o.airs_phase(), na, "airs_phase"));
  for (const auto* v : {&o.sinr(), &o.rate_bps(), &o.energy_j(), &o.utility(), &o.r_out()}) AIRS_CHECK(sized(*v, k, "per-UE result"));
  AIRS_CHECK(sized(o.latency_s(), k, "latency_s"));
  AIRS_CHECK(finite(o.workload_bits(), "workload_bits"));
  AIRS_CHECK(finite(o.h_as(), "h_as"));
  AIRS_CHECK(finite(o.h_ua(), "h_ua"));
  AIRS_CHECK(finite(o.prev_rate_bps(), "prev_rate_bps"));
  AIRS_CHECK(finite(o.offload_ratio(), "offload_ratio"));
  AIRS_CHECK(finite(o.airs_phase(), "airs_phase"));
  AIRS_CHECK(finite(o.sinr(), "sinr"));
  AIRS_CHECK(finite(o.rate_bps(), "rate_bps"));
  AIRS_CHECK(finite(o.utility(), "utility"));
  AIRS_CHECK(finite(o.r_out(), "r_out"));
  AIRS_CHECK(within(o.offload_ratio(), 0.0, 1.0, "offload_ratio"));
  AIRS_CHECK(within(o.r_out(), -1.0, 0.0, "r_out"));
  if (!std::isfinite(o.reward())) return bad(Reject::kNonFinite, "reward is not finite");
  AIRS_CHECK(position(o.airs_position_m()));
  AIRS_CHECK(grid_index(o.airs_grid_index(), e));
  return {};
}

Verdict check(const msg::LongState& s, const Expected& e) {
  AIRS_CHECK(check_header(s.header(), e));
  if (s.num_ues() != e.num_ues || s.ap_antennas() != e.ap_antennas) return bad(Reject::kSize, "sizes K, M do not match");
  if (s.grid_size() != e.grid_size) return bad(Reject::kSize, "grid_size " + std::to_string(s.grid_size()) + " is not ours");
  AIRS_CHECK(sized(s.g_last(), 2 * std::size_t{e.ap_antennas} * e.num_ues, "g_last"));
  AIRS_CHECK(finite(s.g_last(), "g_last"));
  if (!std::isfinite(s.last_long_reward())) return bad(Reject::kNonFinite, "last_long_reward is not finite");
  AIRS_CHECK(position(s.airs_position_m()));
  AIRS_CHECK(grid_index(s.airs_grid_index(), e));
  return {};
}

Verdict check(const msg::LongAction& a, const Expected& e) {
  AIRS_CHECK(check_header(a.header(), e));
  AIRS_CHECK(grid_index(a.airs_grid_index(), e));
  return {};
}

Verdict check(const msg::LongOutcome& o, const Expected& e) {
  AIRS_CHECK(check_header(o.header(), e));
  AIRS_CHECK(grid_index(o.airs_grid_index(), e));
  AIRS_CHECK(sized(o.g_last(), 2 * std::size_t{e.ap_antennas} * e.num_ues, "g_last"));
  AIRS_CHECK(finite(o.g_last(), "g_last"));
  if (!std::isfinite(o.reward())) return bad(Reject::kNonFinite, "reward is not finite");
  return {};
}

std::uint32_t crc32_of(const std::vector<std::uint8_t>& bytes) { return state::crc32(bytes); }

Verdict check(const msg::PolicyWeights& w, const Expected& e) {
  AIRS_CHECK(check_header(w.header(), e));
  if (std::none_of(std::begin(learn::kPolicies), std::end(learn::kPolicies), [&](const char* p) { return w.policy() == p; })) {
    return bad(Reject::kRange, "unknown policy '" + w.policy() + "'");
  }
  if (w.format() != tensors::kPolicyFormat) {
    return bad(Reject::kRange, "weights format '" + w.format() + "', this build reads " + tensors::kPolicyFormat + " only");
  }
  if (crc32_of(w.blob()) != w.crc32()) return bad(Reject::kRange, "weights checksum mismatch");
  return {};
}

bool SeqTracker::accept(std::uint32_t actor, std::uint64_t seq) {
  auto [it, inserted] = last_.try_emplace(actor, 0);
  if (seq <= it->second) return false;
  it->second = seq;
  return true;
}

std::uint64_t SeqTracker::last(std::uint32_t actor) const {
  const auto it = last_.find(actor);
  return it == last_.end() ? 0 : it->second;
}

void RejectCounter::count(Reject kind, const std::string& topic, const std::string& why, spdlog::logger* log) {
  counts_[static_cast<int>(kind)].fetch_add(1);
  const std::string key = topic + "/" + reject_name(kind);
  if (log != nullptr && !logged_[key]) {
    logged_[key] = true;
    log->warn("dropped a sample on {} ({}): {} (further '{}' rejections on this topic are counted, not logged)", topic,
              reject_name(kind), why, reject_name(kind));
  }
}

std::uint64_t RejectCounter::total() const {
  std::uint64_t t = 0;
  for (const auto& c : counts_) t += c.load();
  return t;
}

}  // namespace airs::dds
