// The recording file without DDS: what BagWriter writes BagReader reads back
// in receive order, filters and offsets select, the summary and metadata.yaml
// count it, a writer that dies without finishing (a forked child that
// _exit()s mid-batch) leaves every committed batch and nothing else, every
// message's CRC catches a flipped bit in its payload or stamps, and a
// recording of the older format without CRCs is still read.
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

// Runs one SQL statement on the recording (as a corruption would act on the file).
void sql(const fs::path& db_file, const std::string& statement) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(db_file.c_str(), &db), SQLITE_OK);
  char* err = nullptr;
  EXPECT_EQ(sqlite3_exec(db, statement.c_str(), nullptr, nullptr, &err), SQLITE_OK) << (err ? err : "") << " in " << statement;
  sqlite3_free(err);
  sqlite3_close(db);
}

// Every message read; the BagError's text if reading threw.
std::string read_all(const std::string& dir, std::size_t* n = nullptr) {
  try {
    BagReader r(dir);
    std::size_t count = 0;
    r.for_each({}, 0, [&](const Message&) {
      ++count;
      return true;
    });
    if (n != nullptr) *n = count;
    return "";
  } catch (const airs::bag::BagError& e) {
    return e.what();
  }
}

TEST_F(BagTest, CrcOfEveryMessageIsCheckedOnRead) {
  {
    BagWriter w(dir_.string(), {});
    const auto t = w.add_topic({0, "airs/a", "airs::msg::A", "cdr", ""});
    for (int i = 0; i < 4; ++i) w.write(msg(t, 100 + i, static_cast<std::uint8_t>(i), 64));
    w.finish();
  }
  std::size_t n = 0;
  EXPECT_EQ(read_all(dir_.string(), &n), "");
  EXPECT_EQ(n, 4u);
  EXPECT_TRUE(BagReader(dir_.string()).checksummed());
  EXPECT_NE(read(dir_ / airs::bag::kMetadataFile).find("format: airs-recording/2"), std::string::npos);

  // The stored CRC is the documented one: zlib's CRC-32 of the payload, then of the three integers.
  Message m = msg(1, 102, 2, 64);
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open((dir_ / "recording.db3").c_str(), &db), SQLITE_OK);
  sqlite3_stmt* q = nullptr;
  ASSERT_EQ(sqlite3_prepare_v2(db, "SELECT crc32 FROM messages WHERE timestamp = 102", -1, &q, nullptr), SQLITE_OK);
  ASSERT_EQ(sqlite3_step(q), SQLITE_ROW);
  EXPECT_EQ(static_cast<std::uint32_t>(sqlite3_column_int64(q, 0)), airs::bag::message_crc(m));
  sqlite3_finalize(q);
  sqlite3_close(db);
  EXPECT_NE(airs::bag::message_crc(m), 0u);

  // Each corruption, on a fresh copy: a bit in a payload (first, middle, last
  // byte), a payload cut short, a stamp, the topic id, the CRC itself.
  const std::vector<std::string> corruptions = {
      "UPDATE messages SET data = X'01' || substr(data, 2) WHERE timestamp = 102",
      "UPDATE messages SET data = substr(data, 1, 31) || X'12' || substr(data, 33) WHERE timestamp = 102",
      "UPDATE messages SET data = substr(data, 1, 63) || X'03' WHERE timestamp = 102",
      "UPDATE messages SET data = substr(data, 1, 63) WHERE timestamp = 102",
      "UPDATE messages SET source_timestamp = source_timestamp + 1 WHERE timestamp = 102",
      "UPDATE messages SET timestamp = timestamp + 1000 WHERE timestamp = 102",
      "UPDATE messages SET topic_id = 2 WHERE timestamp = 102",
      "UPDATE messages SET crc32 = (crc32 + 1) % 4294967296 WHERE timestamp = 102",
  };
  const fs::path pristine = dir_ / "pristine.db3";
  fs::copy_file(dir_ / "recording.db3", pristine);
  for (const auto& c : corruptions) {
    fs::copy_file(pristine, dir_ / "recording.db3", fs::copy_options::overwrite_existing);
    sql(dir_ / "recording.db3", c);
    const std::string err = read_all(dir_.string());
    EXPECT_NE(err.find("fails its CRC: the recording is corrupt"), std::string::npos) << c << ": " << err;
    EXPECT_NE(err.find("message 3 "), std::string::npos) << c << ": " << err;
  }
}

TEST_F(BagTest, OlderRecordingsWithoutCrcAreReadUnchecked) {
  // airs-recording/1: the same tables without the crc32 column.
  fs::create_directories(dir_);
  sql(dir_ / "recording.db3",
      "CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT NOT NULL, type TEXT NOT NULL, serialization_format TEXT NOT NULL,"
      " offered_qos_profiles TEXT NOT NULL);"
      "CREATE TABLE messages(id INTEGER PRIMARY KEY, topic_id INTEGER NOT NULL, timestamp INTEGER NOT NULL,"
      " source_timestamp INTEGER NOT NULL, data BLOB NOT NULL);"
      "CREATE TABLE info(key TEXT PRIMARY KEY, value TEXT NOT NULL);"
      "INSERT INTO info VALUES ('format', 'airs-recording/1');"
      "INSERT INTO topics VALUES (1, 'airs/a', 'airs::msg::A', 'cdr', '');"
      "INSERT INTO messages VALUES (1, 1, 10, 5, X'00010000'), (2, 1, 20, 15, X'00010000');");
  std::size_t n = 0;
  EXPECT_EQ(read_all(dir_.string(), &n), "");
  EXPECT_EQ(n, 2u);
  EXPECT_FALSE(BagReader(dir_.string()).checksummed());
  // A format this build does not know is refused by name.
  sql(dir_ / "recording.db3", "UPDATE info SET value = 'airs-recording/9' WHERE key = 'format'");
  const std::string err = read_all(dir_.string());
  EXPECT_NE(err.find("format 'airs-recording/9' is not one this build reads"), std::string::npos) << err;
}

}  // namespace
