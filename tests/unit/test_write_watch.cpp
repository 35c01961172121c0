// The watchdog's record of DataWriter::write calls in progress
// (airs::dds::WriteWatch, runtime.hpp): ages, release, concurrent writers and
// more writers than slots. No DDS entity: a Scope stands for a write.
#include <gtest/gtest.h>

#include <chrono>
#include <deque>
#include <memory>
#include <thread>
#include <vector>

#include "airs/dds/runtime.hpp"

namespace airs::dds {
namespace {

TEST(WriteWatch, AgesTheOldestWriteInProgressAndForgetsFinishedOnes) {
  EXPECT_EQ(WriteWatch::oldest_age_ns(now_ns()), 0u);
  std::uint64_t t_outer = 0;
  {
    t_outer = now_ns();
    WriteWatch::Scope outer;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    WriteWatch::Scope inner;  // a younger write at the same time
    const std::uint64_t now = now_ns();
    const std::uint64_t age = WriteWatch::oldest_age_ns(now);
    EXPECT_GE(age, 20'000'000u);      // the outer one, not the inner one
    EXPECT_LE(age, now - t_outer);    // started no earlier than t_outer
  }
  EXPECT_EQ(WriteWatch::oldest_age_ns(now_ns()), 0u);
  // A later `now` than every start only; an earlier one counts as no age.
  WriteWatch::Scope s;
  EXPECT_EQ(WriteWatch::oldest_age_ns(1), 0u);
}

TEST(WriteWatch, WritesFromOtherThreadsAreSeen) {
  std::atomic<bool> in{false}, release{false};
  std::thread t([&] {
    WriteWatch::Scope s;
    in = true;
    while (!release) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  });
  while (!in) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  std::this_thread::sleep_for(std::chrono::milliseconds(10));
  EXPECT_GE(WriteWatch::oldest_age_ns(now_ns()), 10'000'000u);
  release = true;
  t.join();
  EXPECT_EQ(WriteWatch::oldest_age_ns(now_ns()), 0u);
}

TEST(WriteWatch, MoreWritesThanSlotsAreUntrackedNotLost) {
  std::vector<std::unique_ptr<WriteWatch::Scope>> scopes;
  for (int i = 0; i < WriteWatch::kSlots + 8; ++i) scopes.push_back(std::make_unique<WriteWatch::Scope>());
  EXPECT_GT(WriteWatch::oldest_age_ns(now_ns() + 1), 0u);
  scopes.clear();  // every slot freed, the untracked ones freed nothing
  EXPECT_EQ(WriteWatch::oldest_age_ns(now_ns()), 0u);
  WriteWatch::Scope again;  // slots are reusable
  EXPECT_GT(WriteWatch::oldest_age_ns(now_ns() + 1), 0u);
}

// The queue between listener threads and a node's loop (BlockingQueue):
// order kept, pop_all takes everything at once and replaces what it is given.
TEST(BlockingQueue, PopAllTakesEverythingInOrder) {
  BlockingQueue<int> q;
  std::deque<int> out = {7};
  q.pop_all(out, std::chrono::milliseconds(1));  // empty: waits, then nothing
  EXPECT_TRUE(out.empty());
  for (int i = 0; i < 3; ++i) q.push(i);
  std::thread late([&] { q.push(3); });
  late.join();
  q.pop_all(out, std::chrono::seconds(1));
  EXPECT_EQ(out, (std::deque<int>{0, 1, 2, 3}));
  EXPECT_EQ(q.size(), 0u);
  q.push(4);
  EXPECT_EQ(q.pop(std::chrono::milliseconds(1)), 4);
  EXPECT_EQ(q.try_pop(), std::nullopt);
}

}  // namespace
}  // namespace airs::dds
