// What an agent does with a state it reads a second time: env_node writes a
// state again when its answer is late or lost (the agents read states
// best-effort, docs/topics.md). A state answered already gets the same
// answer again; one still waiting for weights gets none (its answer follows).
#pragma once

#include <cstdint>

#include "airs/dds/validate.hpp"

namespace airs::dds {

class RepeatedStates {
 public:
  // True if `seq` is the last state accepted from `actor`, a copy: admit it
  // without the freshness check and pass it to answer_again().
  static bool is_repeat(const SeqTracker& fresh, std::uint32_t actor, std::uint64_t seq) {
    return seq != 0 && seq == fresh.last(actor);
  }

  // Writes `last_answer` again if it answers `seq`. The caller holds the lock
  // that guards `last_answer`.
  template <typename Writer, typename Answer>
  void answer_again(std::uint64_t seq, Writer& writer, Answer& last_answer) {
    ++repeats_;
    if (last_answer.state_seq() != seq) return;
    writer.write(last_answer);
    ++answers_resent_;
  }

  std::uint64_t repeats() const { return repeats_; }
  std::uint64_t answers_resent() const { return answers_resent_; }

 private:
  std::uint64_t repeats_ = 0, answers_resent_ = 0;
};

}  // namespace airs::dds
