// The recording file without DDS: what BagWriter writes BagReader reads back
// in receive order, filters and offsets select, the summary and metadata.yaml
// count it, and a writer that dies without finishing (a forked child that
// _exit()s mid-batch) leaves every committed batch and nothing else.
#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "bag.hpp"

namespace {

namespace fs = std::filesystem;
using airs::bag::BagReader;
using airs::bag::BagWriter;
using airs::bag::Message;

class BagTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("airs_bag_test_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  static Message msg(std::int64_t topic, std::int64_t ts, std::uint8_t fill, std::size_t n) {
    Message m;
    m.topic_id = topic;
    m.timestamp_ns = ts;
    m.source_timestamp_ns = ts - 5;
    m.data.assign(n, fill);
    return m;
  }
  static std::string read(const fs::path& p) {
    std::ifstream in(p);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }
  fs::path dir_;
};

TEST_F(BagTest, RoundTripInReceiveOrder) {
  {
    BagWriter w(dir_.string(), {});
    const auto a = w.add_topic({0, "airs/a", "airs::msg::A", "cdr", "- profile: x"});
    const auto b = w.add_topic({0, "airs/b", "airs::msg::B", "cdr", "- profile: y"});
    w.set_info("run_id", "42");
    w.write(msg(a, 300, 3, 10));
    w.write(msg(b, 100, 1, 20));
    w.write(msg(a, 200, 2, 30));
    const auto s = w.finish();
    EXPECT_EQ(s.messages, 3u);
    EXPECT_EQ(s.bytes, 60u);
    EXPECT_EQ(s.start_ns, 100);
    EXPECT_EQ(s.end_ns, 300);
    ASSERT_EQ(s.topics.size(), 2u);
    EXPECT_EQ(s.topics[0].count, 2u);
    EXPECT_EQ(s.topics[1].count, 1u);
  }
  BagReader r(dir_.string());
  ASSERT_EQ(r.topics().size(), 2u);
  EXPECT_EQ(r.topics()[1].name, "airs/b");
  EXPECT_EQ(r.topics()[1].type, "airs::msg::B");
  std::vector<std::int64_t> ts;
  std::vector<std::uint8_t> fill;
  r.for_each({}, 0, [&](const Message& m) {
    ts.push_back(m.timestamp_ns);
    fill.push_back(m.data.at(0));
    EXPECT_EQ(m.source_timestamp_ns, m.timestamp_ns - 5);
    return true;
  });
  EXPECT_EQ(ts, (std::vector<std::int64_t>{100, 200, 300}));
  EXPECT_EQ(fill, (std::vector<std::uint8_t>{1, 2, 3}));

  // Topic filter, offset, head bytes, early stop.
  ts.clear();
  std::size_t size = 0;
  r.for_each({r.topics()[0].id}, 250, [&](const Message& m) {
    ts.push_back(m.timestamp_ns);
    size = m.data.size();
    return true;
  }, 4);
  EXPECT_EQ(ts, (std::vector<std::int64_t>{300}));
  EXPECT_EQ(size, 4u);
  int calls = 0;
  r.for_each({}, 0, [&](const Message&) { return ++calls < 2; });
  EXPECT_EQ(calls, 2);

  const std::string meta = read(dir_ / airs::bag::kMetadataFile);
  EXPECT_NE(meta.find("finalized: true"), std::string::npos) << meta;
  EXPECT_NE(meta.find("message_count: 3"), std::string::npos) << meta;
  EXPECT_NE(meta.find("run_id: 42"), std::string::npos) << meta;
  EXPECT_NE(meta.find("duration: {nanoseconds: 200}"), std::string::npos) << meta;
}

TEST_F(BagTest, RefusesToOverwrite) {
  { BagWriter w(dir_.string(), {}); }
  EXPECT_THROW(BagWriter(dir_.string(), {}), airs::bag::BagError);
  EXPECT_THROW(BagReader((dir_ / "nothing").string()), airs::bag::BagError);
}

TEST_F(BagTest, CommitsByCountAndKeepsCommittedBatchesWhenKilled) {
  // The child writes 2 full batches of 10 and 5 more, then dies without
  // committing or closing: the file must hold exactly the 20 committed rows.
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    try {
      BagWriter w(dir_.string(), {std::chrono::hours(1), 10});
      const auto t = w.add_topic({0, "airs/a", "airs::msg::A", "cdr", ""});
      for (int i = 0; i < 25; ++i) w.write(msg(t, i, static_cast<std::uint8_t>(i), 100));
      ::_exit(w.committed() == 20 ? 0 : 3);
    } catch (...) {
      ::_exit(4);
    }
  }
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status));
  ASSERT_EQ(WEXITSTATUS(status), 0);
  EXPECT_TRUE(fs::exists(dir_ / "recording.db3-wal"));
  EXPECT_NE(read(dir_ / airs::bag::kMetadataFile).find("finalized: false"), std::string::npos);

  std::int64_t n = 0, last = -1;
  {
    BagReader r(dir_.string());
    r.for_each({}, 0, [&](const Message& m) {
      EXPECT_EQ(m.timestamp_ns, last + 1);
      last = m.timestamp_ns;
      ++n;
      return true;
    });
  }
  EXPECT_EQ(n, 20);
  const auto s = airs::bag::reindex(dir_.string());
  EXPECT_EQ(s.messages, 20u);
  const std::string meta = read(dir_ / airs::bag::kMetadataFile);
  EXPECT_NE(meta.find("message_count: 20"), std::string::npos) << meta;
  EXPECT_NE(meta.find("finalized: false"), std::string::npos) << meta;

  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open((dir_ / "recording.db3").c_str(), &db), SQLITE_OK);
  sqlite3_stmt* q = nullptr;
  ASSERT_EQ(sqlite3_prepare_v2(db, "PRAGMA integrity_check", -1, &q, nullptr), SQLITE_OK);
  ASSERT_EQ(sqlite3_step(q), SQLITE_ROW);
  EXPECT_STREQ(reinterpret_cast<const char*>(sqlite3_column_text(q, 0)), "ok");
  sqlite3_finalize(q);
  sqlite3_close(db);
}

TEST_F(BagTest, CommitsByAgeOnTick) {
  BagWriter w(dir_.string(), {std::chrono::milliseconds(0), 1000000});
  const auto t = w.add_topic({0, "airs/a", "airs::msg::A", "cdr", ""});
  w.write(msg(t, 1, 1, 8));  // a zero batch period: due at once
  EXPECT_EQ(w.committed(), 1u);
  w.tick();
  EXPECT_EQ(w.committed(), 1u);
}

}  // namespace
