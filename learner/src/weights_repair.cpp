#include "airs/learn/weights_repair.hpp"

#include <stdexcept>

#include "airs/protocol/schedule.hpp"

namespace airs::learn {

WeightsRepair::WeightsRepair(std::size_t keep, std::chrono::milliseconds min_gap) : keep_(keep), min_gap_(min_gap) {
  if (keep_ == 0) throw std::invalid_argument("WeightsRepair: keep must be > 0");
}

void WeightsRepair::published(const std::string& policy, std::uint64_t version, const std::string& blob) {
  auto& q = held_[policy];
  if (!q.empty() && q.back().version == version) {
    q.back().blob = blob;  // the same version written again (a restarted learner's first publication)
    return;
  }
  q.push_back({policy, version, blob});
  while (q.size() > keep_) q.pop_front();
}

const WeightsRepair::Held* WeightsRepair::pick(const std::string& policy, std::uint64_t version, bool exact) const {
  const auto it = held_.find(policy);
  if (it == held_.end() || it->second.empty()) return nullptr;
  if (exact) {
    for (const auto& h : it->second) {
      if (h.version == version) return &h;
    }
  }
  return &it->second.back();
}

std::vector<const WeightsRepair::Held*> WeightsRepair::on_state(StateKind kind, std::uint32_t actor, std::uint64_t seq,
                                                                std::uint64_t min_version, Clock::time_point now) {
  const auto key = std::make_pair(static_cast<int>(kind), actor);
  const auto seen = last_seq_.find(key);
  const bool again = seen != last_seq_.end() && seq <= seen->second;
  if (!again) {
    last_seq_[key] = seq;
    return {};
  }
  if (kind == StateKind::kShort && min_version == 0) return {};
  const auto last = last_rewrite_.find(key);
  if (last != last_rewrite_.end() && now - last->second < min_gap_) return {};
  std::vector<const Held*> out;
  if (kind == StateKind::kShort) {
    if (const Held* h = pick(kShortEncoderPolicy, 0, false)) out.push_back(h);
    if (const Held* h = pick(kShortActorPolicy, min_version, true)) out.push_back(h);
  } else if (const Held* h = pick(kLongPolicy, min_version, true)) {
    out.push_back(h);
  }
  if (!out.empty()) {
    last_rewrite_[key] = now;
    rewritten_ += out.size();
  }
  return out;
}

}  // namespace airs::learn
