#include "bag.hpp"

#include <sqlite3.h>

#include <filesystem>
#include <fstream>

#include <yaml-cpp/yaml.h>

#include "airs/state/archive.hpp"

namespace airs::bag {

namespace fs = std::filesystem;

namespace {

// rosbag2's sqlite3 layout, plus messages.source_timestamp, messages.crc32
// (message_crc) and the info table.
const char* kSchema = R"sql(
CREATE TABLE topics(
  id INTEGER PRIMARY KEY,
  name TEXT NOT NULL,
  type TEXT NOT NULL,
  serialization_format TEXT NOT NULL,
  offered_qos_profiles TEXT NOT NULL);
CREATE TABLE messages(
  id INTEGER PRIMARY KEY,
  topic_id INTEGER NOT NULL,
  timestamp INTEGER NOT NULL,
  source_timestamp INTEGER NOT NULL,
  data BLOB NOT NULL,
  crc32 INTEGER NOT NULL);
CREATE INDEX timestamp_idx ON messages (timestamp ASC);
CREATE TABLE info(key TEXT PRIMARY KEY, value TEXT NOT NULL);
)sql";

[[noreturn]] void fail(sqlite3* db, const std::string& path, const std::string& what) {
  throw BagError(path + ": " + what + ": " + (db != nullptr ? sqlite3_errmsg(db) : "out of memory"));
}

class Statement {
 public:
  Statement(sqlite3* db, const std::string& path, const std::string& sql) : db_(db), path_(path) {
    if (sqlite3_prepare_v2(db, sql.c_str(), -1, &s_, nullptr) != SQLITE_OK) fail(db, path, "cannot prepare " + sql);
  }
  ~Statement() { sqlite3_finalize(s_); }
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;
  // True while there is a row.
  bool step() {
    const int rc = sqlite3_step(s_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    fail(db_, path_, "query failed");
  }
  sqlite3_stmt* get() const { return s_; }
  std::int64_t i64(int col) const { return sqlite3_column_int64(s_, col); }
  std::string text(int col) const {
    const auto* t = sqlite3_column_text(s_, col);
    return t == nullptr ? std::string() : std::string(reinterpret_cast<const char*>(t));
  }

 private:
  sqlite3* db_;
  std::string path_;
  sqlite3_stmt* s_ = nullptr;
};

std::vector<TopicMeta> read_topics(sqlite3* db, const std::string& path) {
  std::vector<TopicMeta> out;
  Statement q(db, path, "SELECT id, name, type, serialization_format, offered_qos_profiles FROM topics ORDER BY id");
  while (q.step()) out.push_back({q.i64(0), q.text(1), q.text(2), q.text(3), q.text(4)});
  return out;
}

std::string utc_iso(std::int64_t ns) {
  const std::time_t t = static_cast<std::time_t>(ns / 1000000000);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

std::string info_value(sqlite3* db, const std::string& path, const std::string& key) {
  Statement q(db, path, "SELECT value FROM info WHERE key = ?");
  sqlite3_bind_text(q.get(), 1, key.c_str(), -1, SQLITE_TRANSIENT);
  return q.step() ? q.text(0) : std::string();
}

}  // namespace

std::uint32_t message_crc(const Message& m) {
  std::string stamps;
  state::Writer w(stamps);
  w(m.topic_id)(m.timestamp_ns)(m.source_timestamp_ns);
  return state::crc32(stamps, state::crc32(m.data));
}

std::string db_path_of(const std::string& recording) {
  const fs::path p(recording);
  if (fs::is_directory(p)) return (p / kDbFile).string();
  return p.string();
}

// ---- writer ------------------------------------------------------------------

BagWriter::BagWriter(const std::string& dir, WriterOptions options) : dir_(dir), options_(options) {
  std::error_code ec;
  fs::create_directories(dir_, ec);
  if (ec) throw BagError(dir_ + ": cannot create the recording directory: " + ec.message());
  db_path_ = (fs::path(dir_) / kDbFile).string();
  if (fs::exists(db_path_)) throw BagError(db_path_ + ": exists already (choose a new output directory)");
  if (sqlite3_open_v2(db_path_.c_str(), &db_, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE, nullptr) != SQLITE_OK) {
    const std::string why = db_ != nullptr ? sqlite3_errmsg(db_) : "out of memory";
    sqlite3_close(db_);
    db_ = nullptr;
    throw BagError(db_path_ + ": cannot create: " + why);
  }
  // WAL: a committed batch survives the writer being killed; NORMAL: no
  // fsync per commit (durable against a process crash, not a power cut).
  exec("PRAGMA journal_mode=WAL");
  exec("PRAGMA synchronous=NORMAL");
  exec(kSchema);
  if (sqlite3_prepare_v2(db_, "INSERT INTO messages(topic_id, timestamp, source_timestamp, data, crc32) VALUES (?, ?, ?, ?, ?)",
                         -1, &insert_, nullptr) != SQLITE_OK) {
    fail(db_, db_path_, "cannot prepare the insert");
  }
  set_info("format", kFormat);
  Summary empty;
  empty.info = {{"format", kFormat}};
  write_metadata(dir_, empty, false);
}

BagWriter::~BagWriter() {
  try {
    if (!finished_) commit();
  } catch (...) {
    // Destructors do not throw; the rows of the open batch are lost.
  }
  sqlite3_finalize(insert_);
  sqlite3_close(db_);
}

void BagWriter::exec(const char* sql) {
  char* err = nullptr;
  if (sqlite3_exec(db_, sql, nullptr, nullptr, &err) != SQLITE_OK) {
    const std::string why = err != nullptr ? err : sqlite3_errmsg(db_);
    sqlite3_free(err);
    throw BagError(db_path_ + ": " + why + " (in: " + std::string(sql).substr(0, 60) + ")");
  }
}

std::int64_t BagWriter::add_topic(const TopicMeta& t) {
  commit();
  Statement q(db_, db_path_, "INSERT INTO topics(name, type, serialization_format, offered_qos_profiles) VALUES (?, ?, ?, ?)");
  sqlite3_bind_text(q.get(), 1, t.name.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_text(q.get(), 2, t.type.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_text(q.get(), 3, t.serialization_format.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_text(q.get(), 4, t.offered_qos_profiles.c_str(), -1, SQLITE_TRANSIENT);
  q.step();
  return sqlite3_last_insert_rowid(db_);
}

void BagWriter::set_info(const std::string& key, const std::string& value) {
  commit();
  Statement q(db_, db_path_, "INSERT OR REPLACE INTO info(key, value) VALUES (?, ?)");
  sqlite3_bind_text(q.get(), 1, key.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_text(q.get(), 2, value.c_str(), -1, SQLITE_TRANSIENT);
  q.step();
}

void BagWriter::write(const Message& m) {
  if (!in_batch_) {
    exec("BEGIN");
    in_batch_ = true;
    batch_count_ = 0;
    batch_start_ = std::chrono::steady_clock::now();
  }
  sqlite3_bind_int64(insert_, 1, m.topic_id);
  sqlite3_bind_int64(insert_, 2, m.timestamp_ns);
  sqlite3_bind_int64(insert_, 3, m.source_timestamp_ns);
  sqlite3_bind_blob(insert_, 4, m.data.data(), static_cast<int>(m.data.size()), SQLITE_STATIC);
  sqlite3_bind_int64(insert_, 5, static_cast<std::int64_t>(message_crc(m)));
  const int rc = sqlite3_step(insert_);
  sqlite3_reset(insert_);
  sqlite3_clear_bindings(insert_);
  if (rc != SQLITE_DONE) fail(db_, db_path_, "cannot insert a message");
  ++written_;
  ++batch_count_;
  if (batch_count_ >= options_.batch_messages) {
    commit();
  } else {
    tick();
  }
}

void BagWriter::tick() {
  if (in_batch_ && std::chrono::steady_clock::now() - batch_start_ >= options_.batch_period) commit();
}

void BagWriter::commit() {
  if (!in_batch_) return;
  exec("COMMIT");
  in_batch_ = false;
  committed_ += batch_count_;
  batch_count_ = 0;
}

Summary BagWriter::finish() {
  commit();
  Summary s = summarize(db_, db_path_);
  write_metadata(dir_, s, true);
  exec("PRAGMA wal_checkpoint(TRUNCATE)");
  sqlite3_finalize(insert_);
  insert_ = nullptr;
  sqlite3_close(db_);
  db_ = nullptr;
  finished_ = true;
  return s;
}

// ---- reader ------------------------------------------------------------------

BagReader::BagReader(const std::string& recording) : path_(db_path_of(recording)) {
  if (!fs::is_regular_file(path_)) throw BagError(path_ + ": no such recording");
  if (sqlite3_open_v2(path_.c_str(), &db_, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK) {
    const std::string why = db_ != nullptr ? sqlite3_errmsg(db_) : "out of memory";
    sqlite3_close(db_);
    db_ = nullptr;
    throw BagError(path_ + ": cannot open: " + why);
  }
  try {
    const std::string format = info_value(db_, path_, "format");
    if (format == kFormat) {
      checksummed_ = true;
    } else if (format != kFormatNoCrc) {
      throw BagError(path_ + ": format '" + format + "' is not one this build reads (" + kFormat + ", " + kFormatNoCrc + ")");
    }
    topics_ = read_topics(db_, path_);
  } catch (...) {
    sqlite3_close(db_);
    db_ = nullptr;
    throw;
  }
}

BagReader::~BagReader() { sqlite3_close(db_); }

Summary BagReader::summary() const { return summarize(db_, path_); }

void BagReader::for_each(const std::set<std::int64_t>& topic_ids, std::int64_t from_ns,
                         const std::function<bool(const Message&)>& f, std::size_t head_bytes) const {
  const bool check = checksummed_ && head_bytes == 0;
  std::string sql = "SELECT topic_id, timestamp, source_timestamp, " +
                    (head_bytes > 0 ? "substr(data, 1, " + std::to_string(head_bytes) + ")" : std::string("data")) +
                    (check ? ", crc32, id" : "") + " FROM messages WHERE timestamp >= ?";
  if (!topic_ids.empty()) {
    sql += " AND topic_id IN (";
    bool first = true;
    for (const auto id : topic_ids) {
      sql += (first ? "" : ",") + std::to_string(id);
      first = false;
    }
    sql += ")";
  }
  sql += " ORDER BY timestamp, id";
  Statement q(db_, path_, sql);
  sqlite3_bind_int64(q.get(), 1, from_ns);
  Message m;
  while (q.step()) {
    m.topic_id = q.i64(0);
    m.timestamp_ns = q.i64(1);
    m.source_timestamp_ns = q.i64(2);
    const auto* b = static_cast<const std::uint8_t*>(sqlite3_column_blob(q.get(), 3));
    const int n = sqlite3_column_bytes(q.get(), 3);
    m.data.assign(b, b + n);
    if (check && static_cast<std::uint32_t>(q.i64(4)) != message_crc(m)) {
      throw BagError(path_ + ": message " + std::to_string(q.i64(5)) + " (topic id " + std::to_string(m.topic_id) +
                     ", received at " + std::to_string(m.timestamp_ns) + " ns) fails its CRC: the recording is corrupt");
    }
    if (!f(m)) return;
  }
}

// ---- metadata ----------------------------------------------------------------

Summary summarize(sqlite3* db, const std::string& path) {
  Summary s;
  std::map<std::int64_t, std::size_t> index;
  for (TopicMeta& t : read_topics(db, path)) {
    index[t.id] = s.topics.size();
    s.topics.push_back({std::move(t), 0, 0, 0, 0});
  }
  Statement q(db, path,
              "SELECT topic_id, COUNT(*), SUM(length(data)), MIN(timestamp), MAX(timestamp) FROM messages GROUP BY topic_id");
  while (q.step()) {
    const auto it = index.find(q.i64(0));
    if (it == index.end()) continue;  // a message of no known topic: not counted
    TopicCount& c = s.topics[it->second];
    c.count = static_cast<std::uint64_t>(q.i64(1));
    c.bytes = static_cast<std::uint64_t>(q.i64(2));
    c.first_ns = q.i64(3);
    c.last_ns = q.i64(4);
    s.messages += c.count;
    s.bytes += c.bytes;
    if (s.start_ns == 0 || c.first_ns < s.start_ns) s.start_ns = c.first_ns;
    s.end_ns = std::max(s.end_ns, c.last_ns);
  }
  Statement qi(db, path, "SELECT key, value FROM info ORDER BY key");
  while (qi.step()) s.info[qi.text(0)] = qi.text(1);
  return s;
}

void write_metadata(const std::string& dir, const Summary& s, bool finalized) {
  YAML::Emitter y;
  y << YAML::BeginMap << YAML::Key << "airs_recording" << YAML::Value << YAML::BeginMap;
  const auto info = [&](const char* key, const std::string& fallback) {
    const auto it = s.info.find(key);
    return it == s.info.end() ? fallback : it->second;
  };
  y << YAML::Key << "format" << YAML::Value << info("format", kFormat);
  y << YAML::Key << "storage_identifier" << YAML::Value << "sqlite3";
  y << YAML::Key << "relative_file_paths" << YAML::Value << YAML::Flow << YAML::BeginSeq << kDbFile << YAML::EndSeq;
  y << YAML::Key << "finalized" << YAML::Value << finalized;
  y << YAML::Key << "duration" << YAML::Value << YAML::Flow << YAML::BeginMap << YAML::Key << "nanoseconds"
    << YAML::Value << (s.end_ns - s.start_ns) << YAML::EndMap;
  y << YAML::Key << "starting_time" << YAML::Value << YAML::Flow << YAML::BeginMap << YAML::Key
    << "nanoseconds_since_epoch" << YAML::Value << s.start_ns << YAML::EndMap;
  if (s.start_ns > 0) y << YAML::Key << "starting_time_utc" << YAML::Value << utc_iso(s.start_ns);
  y << YAML::Key << "message_count" << YAML::Value << s.messages;
  y << YAML::Key << "payload_bytes" << YAML::Value << s.bytes;
  for (const char* key : {"run_id", "contract_version"}) {
    const std::string v = info(key, "");
    if (!v.empty()) y << YAML::Key << key << YAML::Value << v;
  }
  y << YAML::Key << "topics_with_message_count" << YAML::Value << YAML::BeginSeq;
  for (const TopicCount& c : s.topics) {
    y << YAML::BeginMap << YAML::Key << "topic_metadata" << YAML::Value << YAML::BeginMap;
    y << YAML::Key << "name" << YAML::Value << c.topic.name;
    y << YAML::Key << "type" << YAML::Value << c.topic.type;
    y << YAML::Key << "serialization_format" << YAML::Value << c.topic.serialization_format;
    y << YAML::Key << "offered_qos_profiles" << YAML::Value << YAML::Literal << c.topic.offered_qos_profiles;
    y << YAML::EndMap;
    y << YAML::Key << "message_count" << YAML::Value << c.count;
    y << YAML::Key << "payload_bytes" << YAML::Value << c.bytes;
    y << YAML::EndMap;
  }
  y << YAML::EndSeq;
  y << YAML::Key << "info" << YAML::Value << YAML::BeginMap;
  for (const auto& [k, v] : s.info) y << YAML::Key << k << YAML::Value << v;
  y << YAML::EndMap;
  y << YAML::EndMap << YAML::EndMap;
  const fs::path path = fs::path(dir) / kMetadataFile;
  const fs::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp);
    out << y.c_str() << "\n";
    if (!out) throw BagError(tmp.string() + ": cannot write");
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) throw BagError(path.string() + ": cannot write: " + ec.message());
}

Summary reindex(const std::string& dir) {
  const std::string path = db_path_of(dir);
  if (!fs::is_regular_file(path)) throw BagError(path + ": no such recording");
  sqlite3* db = nullptr;
  if (sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK) {
    const std::string why = db != nullptr ? sqlite3_errmsg(db) : "out of memory";
    sqlite3_close(db);
    throw BagError(path + ": cannot open: " + why);
  }
  try {
    Summary s = summarize(db, path);
    sqlite3_close(db);
    write_metadata(fs::path(path).parent_path().string(), s, false);
    return s;
  } catch (...) {
    sqlite3_close(db);
    throw;
  }
}

}  // namespace airs::bag
