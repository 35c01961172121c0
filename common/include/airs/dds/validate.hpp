// Validation of every sample a node receives (DESIGN §2.1): the contract
// version and run id are ours, sizes match the configured K, M, N_A, values
// are finite and in range, sequence numbers are fresh. A failed check names
// its kind and reason; the node drops the sample, counts it and logs the
// first of each kind. Pure functions, no DDS entities; thread-safe except
// SeqTracker and RejectCounter, which are used from one listener each.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <map>
#include <string>

#include "airs/protocol/sample_sizes.hpp"
#include "airs_mec.h"

namespace spdlog {
class logger;
}

namespace airs::dds {

// What a receiver expects of every sample: the run's sizes, grid and clock
// (expected_for in node.hpp fills it) and its run id.
struct Expected : protocol::SampleSizes {
  std::uint64_t run_id = 0;
};

enum class Reject : int { kNone = 0, kContract, kRunId, kSize, kRange, kNonFinite, kStale, kCount };
const char* reject_name(Reject r);

struct Verdict {
  Reject kind = Reject::kNone;
  std::string why;
  bool ok() const { return kind == Reject::kNone; }
};

Verdict check_header(const msg::SampleHeader& h, const Expected& e);
Verdict check(const msg::ShortState& s, const Expected& e);
Verdict check(const msg::ShortAction& a, const Expected& e);
Verdict check(const msg::StepOutcome& o, const Expected& e);
Verdict check(const msg::LongState& s, const Expected& e);
Verdict check(const msg::LongAction& a, const Expected& e);
Verdict check(const msg::LongOutcome& o, const Expected& e);
Verdict check(const msg::PolicyWeights& w, const Expected& e);

// CRC-32 (zlib) of a byte sequence.
std::uint32_t crc32_of(const std::vector<std::uint8_t>& bytes);

// Strictly increasing sequence numbers per actor.
class SeqTracker {
 public:
  // True (and remembered) if seq is newer than every seq seen from `actor`.
  bool accept(std::uint32_t actor, std::uint64_t seq);
  std::uint64_t last(std::uint32_t actor) const;

 private:
  std::map<std::uint32_t, std::uint64_t> last_;
};

// Counts rejected samples by kind; logs the first of each kind per topic.
class RejectCounter {
 public:
  void count(Reject kind, const std::string& topic, const std::string& why, spdlog::logger* log);
  std::uint64_t total() const;
  std::uint64_t of(Reject kind) const { return counts_[static_cast<int>(kind)].load(); }

 private:
  std::array<std::atomic<std::uint64_t>, static_cast<int>(Reject::kCount)> counts_{};
  std::map<std::string, bool> logged_;
};

}  // namespace airs::dds
