// The order in which a lockstep learner with a policy lag takes in an actor's
// inputs across an episode boundary. With learning.policy_lag > 0 the
// environment can run into episode e + 1 before the learner has every input
// of episode e (an outcome and the state that completes it travel on two
// topics, which DDS does not order). A checkpoint must hold episode e whole
// and nothing of e + 1 (a resumed run starts again at e + 1, and its lagging
// states ask for the weights of exactly that point, schedule.hpp), so the
// learner holds an input of episode e + 1 until the trainer has completed
// every transition of episode e. Nothing waits for it: the inputs that
// complete episode e were all written before any of e + 1. The trainer takes
// inputs in any order (trainer.hpp), so holding them changes no result.
//
// No DDS. Not thread-safe: the learner's one ingesting thread.
#pragma once

#include <cstdint>
#include <deque>
#include <functional>
#include <optional>
#include <utility>

namespace airs::learn {

template <typename Event>
class EpisodeGate {
 public:
  // `complete(actor)`: the episodes of `actor` whose every transition the
  // trainer has completed.
  explicit EpisodeGate(std::function<std::uint64_t(std::uint32_t)> complete) : complete_(std::move(complete)) {}

  // Whether an input of `actor`'s episode `episode` may be taken in now;
  // if not, `ev` is moved into the gate until release() gives it back.
  bool admit(std::uint32_t actor, std::uint64_t episode, Event& ev) {
    if (episode <= complete_(actor)) return true;
    held_.push_back({actor, episode, std::move(ev)});
    return false;
  }
  // The first held input (in arrival order) that may be taken in now.
  std::optional<Event> release() {
    for (auto it = held_.begin(); it != held_.end(); ++it) {
      if (it->episode <= complete_(it->actor)) {
        Event ev = std::move(it->ev);
        held_.erase(it);
        return ev;
      }
    }
    return std::nullopt;
  }
  std::size_t held() const { return held_.size(); }

 private:
  struct Held {
    std::uint32_t actor;
    std::uint64_t episode;
    Event ev;
  };
  std::function<std::uint64_t(std::uint32_t)> complete_;
  std::deque<Held> held_;
};

}  // namespace airs::learn
