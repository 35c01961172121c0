// A recording of DDS traffic: one SQLite file in the layout of rosbag2's
// sqlite3 storage (tables `topics` and `messages`, serialized CDR payloads),
// plus `metadata.yaml` beside it (docs/recording.md).
//
// BagWriter appends messages in batched transactions on a WAL journal, so a
// writer killed at any point leaves a readable file holding every committed
// batch; finish() commits, writes metadata.yaml from the file's own counts and
// folds the WAL into the main file. Every message row carries a CRC-32 of its
// payload and stamps (format airs-recording/2), which BagReader checks on every
// full read, so a flipped bit that SQLite's own checks pass is still caught;
// recordings of airs-recording/1 (no CRC) stay readable, unchecked. BagReader
// reads topics and messages in receive-time order. No DDS here. Neither class is thread-safe: each object
// is used from one thread. Errors throw BagError naming the file and the
// SQLite message.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

struct sqlite3;
struct sqlite3_stmt;

namespace airs::bag {

class BagError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

inline constexpr const char* kDbFile = "recording.db3";
inline constexpr const char* kMetadataFile = "metadata.yaml";
inline constexpr const char* kFormat = "airs-recording/2";        // messages carry crc32
inline constexpr const char* kFormatNoCrc = "airs-recording/1";   // older: no crc32 column, still read

struct TopicMeta {
  std::int64_t id = 0;                       // topics.id
  std::string name;                          // e.g. "airs/step_outcome"
  std::string type;                          // e.g. "airs::msg::StepOutcome"
  std::string serialization_format = "cdr";  // payloads: 4-byte encapsulation header + CDR
  std::string offered_qos_profiles;          // YAML text describing the QoS
};

struct Message {
  std::int64_t topic_id = 0;
  std::int64_t timestamp_ns = 0;         // received, ns since the Unix epoch
  std::int64_t source_timestamp_ns = 0;  // the writer's source timestamp, ns since the Unix epoch
  std::vector<std::uint8_t> data;        // serialized payload exactly as on the wire
};

// The CRC-32 (zlib's) a message row carries: of `data`, continued over
// topic_id, timestamp and source_timestamp as 8-byte little-endian integers.
// In Python: zlib.crc32(struct.pack("<qqq", topic_id, ts, src_ts), zlib.crc32(data)).
std::uint32_t message_crc(const Message& m);

struct TopicCount {
  TopicMeta topic;
  std::uint64_t count = 0;
  std::uint64_t bytes = 0;     // payload bytes
  std::int64_t first_ns = 0;   // first and last receive time (0 when empty)
  std::int64_t last_ns = 0;
};

// What a recording holds, computed from the file.
struct Summary {
  std::vector<TopicCount> topics;  // in topics.id order
  std::uint64_t messages = 0;
  std::uint64_t bytes = 0;         // payload bytes
  std::int64_t start_ns = 0;       // first receive time (0 when empty)
  std::int64_t end_ns = 0;         // last receive time
  std::map<std::string, std::string> info;  // the `info` table
};

struct WriterOptions {
  std::chrono::milliseconds batch_period{100};  // commit an open batch at least this often
  std::size_t batch_messages = 1000;            // or when it holds this many messages
};

// The database path of a recording given as its directory or its .db3 file.
std::string db_path_of(const std::string& recording);

class BagWriter {
 public:
  // Creates <dir> (if needed) and <dir>/recording.db3, which must not exist,
  // and a provisional metadata.yaml (finalized: false).
  BagWriter(const std::string& dir, WriterOptions options);
  ~BagWriter();
  BagWriter(const BagWriter&) = delete;
  BagWriter& operator=(const BagWriter&) = delete;

  // Inserts a topic row (committed at once); returns its id.
  std::int64_t add_topic(const TopicMeta& t);
  // A key/value row of the `info` table (committed at once).
  void set_info(const std::string& key, const std::string& value);
  // Appends to the open batch (opening one); commits when the batch is due.
  void write(const Message& m);
  // Commits the open batch if it is older than the batch period.
  void tick();
  // Commits the open batch now.
  void commit();
  // Commits, writes metadata.yaml (finalized: true), folds the WAL into the
  // database file and closes it. Returns the summary.
  Summary finish();

  std::uint64_t written() const { return written_; }      // messages handed to write()
  std::uint64_t committed() const { return committed_; }  // of which committed
  const std::string& dir() const { return dir_; }

 private:
  void exec(const char* sql);
  std::string dir_, db_path_;
  WriterOptions options_;
  sqlite3* db_ = nullptr;
  sqlite3_stmt* insert_ = nullptr;
  bool in_batch_ = false;
  std::size_t batch_count_ = 0;
  std::chrono::steady_clock::time_point batch_start_{};
  std::uint64_t written_ = 0, committed_ = 0;
  bool finished_ = false;
};

class BagReader {
 public:
  // Opens a recording (its directory or its .db3) read-only. Throws BagError
  // for a format it does not know.
  explicit BagReader(const std::string& recording);
  ~BagReader();
  BagReader(const BagReader&) = delete;
  BagReader& operator=(const BagReader&) = delete;

  const std::vector<TopicMeta>& topics() const { return topics_; }
  Summary summary() const;
  // The rows carry a CRC (airs-recording/2); false for airs-recording/1.
  bool checksummed() const { return checksummed_; }

  // Calls f for each message of `topic_ids` (empty: every topic) received at
  // or after `from_ns`, in (timestamp, id) order, until f returns false.
  // Each message read whole is checked against its CRC first: a mismatch
  // throws BagError naming the row. With head_bytes > 0 only the first
  // head_bytes of each payload are read, and nothing is checked.
  void for_each(const std::set<std::int64_t>& topic_ids, std::int64_t from_ns,
                const std::function<bool(const Message&)>& f, std::size_t head_bytes = 0) const;

 private:
  std::string path_;
  sqlite3* db_ = nullptr;
  std::vector<TopicMeta> topics_;
  bool checksummed_ = false;
};

// Summary of the database `db` (an open connection).
Summary summarize(sqlite3* db, const std::string& path);

// Writes <dir>/metadata.yaml for `s`.
void write_metadata(const std::string& dir, const Summary& s, bool finalized);

// Rewrites metadata.yaml of a recording left without one (or with a
// provisional one) from the database's contents; finalized: false.
Summary reindex(const std::string& dir);

}  // namespace airs::bag
