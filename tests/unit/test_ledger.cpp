// The learner's sequence ledger: counts of unique, duplicate and missing
// sequence numbers per actor, against a direct count of a random arrival
// order, and kept across a save/load round trip.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <random>
#include <set>
#include <vector>

#include "airs/learn/replay.hpp"

namespace airs::learn {
namespace {

TEST(SeqLedger, CountsMatchADirectCountOfShuffledArrivalsWithDuplicatesAndGaps) {
  std::mt19937_64 rng(7);
  SeqLedger ledger;
  for (std::uint32_t actor = 0; actor < 3; ++actor) {
    std::vector<std::uint64_t> arrivals;
    for (std::uint64_t s = 1; s <= 5000; ++s) {
      if (rng() % 10 == 0) continue;                 // lost
      arrivals.push_back(s);
      if (rng() % 7 == 0) arrivals.push_back(s);     // delivered twice
    }
    std::shuffle(arrivals.begin(), arrivals.end(), rng);
    std::set<std::uint64_t> seen;
    std::uint64_t duplicates = 0;
    for (const std::uint64_t s : arrivals) {
      const bool fresh = seen.insert(s).second;
      duplicates += fresh ? 0 : 1;
      EXPECT_EQ(ledger.record(actor, s), fresh) << "seq " << s;
    }
    const SeqLedger::Counts c = ledger.counts(actor);
    EXPECT_EQ(c.received, arrivals.size());
    EXPECT_EQ(c.unique, seen.size());
    EXPECT_EQ(c.duplicates, duplicates);
    EXPECT_EQ(c.max_seq, *seen.rbegin());
    EXPECT_EQ(c.missing, *seen.rbegin() - seen.size());
  }
  EXPECT_EQ(ledger.counts(9).received, 0U);  // an actor never heard from

  std::vector<std::uint8_t> bytes;
  ledger.save(bytes);
  SeqLedger back;
  const std::uint8_t* p = bytes.data();
  back.load(p, bytes.data() + bytes.size());
  for (std::uint32_t actor = 0; actor < 3; ++actor) {
    const auto a = ledger.counts(actor), b = back.counts(actor);
    EXPECT_EQ(a.received, b.received);
    EXPECT_EQ(a.unique, b.unique);
    EXPECT_EQ(a.duplicates, b.duplicates);
    EXPECT_EQ(a.max_seq, b.max_seq);
    EXPECT_EQ(a.missing, b.missing);
  }
  EXPECT_FALSE(back.record(0, ledger.counts(0).max_seq));  // still known after the round trip
}

}  // namespace
}  // namespace airs::learn
