// The learner's repair of lost policy weights (no DDS, no LibTorch).
//
// env_node writes a state again while its agent has not answered it (see
// env_node/src/serve.cpp). When the agent waits for weights, that means the
// weights it needs did not reach it. The weights topic is reliable, but Fast
// DDS 2.9.1 has been seen to leave such a sample unrepaired for good: after
// SIGKILLed peers left shared-memory buffers pinned, the learner's segment
// ran full, a weights sample to a restarted agent was invalidated in flight,
// and no heartbeat ever brought it back (the agent waited 60 s for version 29
// while the learner, idle, held it). So the learner keeps the last few
// publications of each policy and, when a state arrives a second time, writes
// the ones it needs again: the version the state asks for if held, else the
// newest. The blob is the same bytes, so a lockstep run stays bit-identical.
#pragma once

#include <chrono>
#include <cstdint>
#include <deque>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace airs::learn {

class WeightsRepair {
 public:
  struct Held {
    std::string policy;
    std::uint64_t version = 0;
    std::string blob;
  };
  enum class StateKind { kShort, kLong };
  using Clock = std::chrono::steady_clock;

  // `keep`: publications held per policy (> 0); `min_gap`: the least time
  // between two rewrites for one actor's states of one kind.
  explicit WeightsRepair(std::size_t keep = 4, std::chrono::milliseconds min_gap = std::chrono::milliseconds(200));

  // The learner wrote `version` of `policy`.
  void published(const std::string& policy, std::uint64_t version, const std::string& blob);

  // A state of `kind` from `actor` with sample seq `seq` that needs weights of
  // `min_version`. Returns what to write again: nothing for a state seen for
  // the first time, nor within `min_gap` of the last rewrite for the same
  // actor and kind, nor for a short state that needs no weights (version 0:
  // exploration); else, for each policy the state's agent loads (short: the
  // encoder and the actor; long: the placement Q network), the held
  // publication of `min_version` (the encoder's newest), or the newest held.
  std::vector<const Held*> on_state(StateKind kind, std::uint32_t actor, std::uint64_t seq, std::uint64_t min_version,
                                    Clock::time_point now);

  // Publications written again so far.
  std::uint64_t rewritten() const { return rewritten_; }

 private:
  const Held* pick(const std::string& policy, std::uint64_t version, bool exact) const;

  std::size_t keep_;
  std::chrono::milliseconds min_gap_;
  std::map<std::string, std::deque<Held>> held_;
  std::map<std::pair<int, std::uint32_t>, std::uint64_t> last_seq_;
  std::map<std::pair<int, std::uint32_t>, Clock::time_point> last_rewrite_;
  std::uint64_t rewritten_ = 0;
};

}  // namespace airs::learn
