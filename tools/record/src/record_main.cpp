// airs_record: records the contract's topics (every one, or --topics) into a
// recording directory: recording.db3 (SQLite, rosbag2's layout, the CDR
// payloads as on the wire) and metadata.yaml (docs/recording.md).
//
//   airs_record -o rec --domain 7 --profiles launch/dds_profiles.xml
//   airs_record -o rec --topics step_outcome,long_outcome --duration 60
//   airs_record --reindex rec        # metadata.yaml of a recording whose recorder was killed
//
// Data topics are read in the partition actor_* (every actor), control topics
// in the default partition. Each DDS listener thread serialises its samples
// into a queue; one writer thread appends them to the file and commits a
// batch every --batch-ms or --batch-messages, so a recorder killed with
// SIGKILL leaves every committed batch readable. SIGINT/SIGTERM, --duration
// or (with --run-id) the run's RUN_STOP end the recording: the queue is
// drained, the last batch committed and metadata.yaml written.
//
// Started by airs_launch as a node of the launch file (--wait-start), it
// reports on airs/heartbeat: "ready" once every --wait-topics topic has a
// matched writer, so RUN_START waits for the recorder.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>

#include <CLI/CLI.hpp>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>

#include "airs/dds/node.hpp"
#include "bag.hpp"
#include "topics.hpp"

namespace {

namespace fs = std::filesystem;
namespace fdds = eprosima::fastdds::dds;
using airs::bag::Message;

struct Options {
  airs::ops::ToolCli tool;
  std::string output;                    // recording directory
  std::vector<std::string> topics;       // empty: every topic
  std::vector<std::string> wait_topics;  // "ready" once each has a matched writer
  double duration_s = 0.0;               // 0: until stopped
  int batch_ms = 100;
  std::size_t batch_messages = 1000;
  std::string run_dir;
  std::uint64_t run_id = 0;              // 0: any run
  bool wait_start = false;
  std::string node_name = "airs_record";
  std::string reindex;
};

std::int64_t wall_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
}

std::string utc_stamp() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y%m%dT%H%M%SZ", &tm);
  return buf;
}

// Messages from the listener threads to the writer thread.
using MessageQueue = airs::dds::BlockingQueue<Message>;

// Run ids and contract versions of the samples seen (any listener thread).
class RunIds {
 public:
  void add(std::uint64_t run_id) {
    std::lock_guard<std::mutex> lock(mu_);
    ids_.insert(run_id);
  }
  std::string joined() const {
    std::lock_guard<std::mutex> lock(mu_);
    std::string out;
    for (auto id : ids_) out += (out.empty() ? "" : ",") + std::to_string(id);
    return out;
  }

 private:
  mutable std::mutex mu_;
  std::set<std::uint64_t> ids_;
};

class TopicRecorder {
 public:
  virtual ~TopicRecorder() = default;
  virtual int matched() const = 0;
  virtual std::uint64_t dropped() const = 0;  // samples that could not be serialised
};

template <typename Tag>
class TypedRecorder : public TopicRecorder {
  using T = typename Tag::Sample;
  using P = typename Tag::PubSub;

 public:
  TypedRecorder(airs::dds::Participant& p, const airs::ops::TopicSpec& spec, std::int64_t topic_id, MessageQueue& queue,
                RunIds& run_ids, airs::dds::NodeCounters& counters)
      : topic_id_(topic_id),
        queue_(queue),
        run_ids_(run_ids),
        counters_(counters),
        own_(p.get()->guid().guidPrefix),
        reader_(p, spec.channel, spec.name, spec.profile, [this](T& s, const fdds::SampleInfo& info) { on_sample(s, info); }) {}

  int matched() const override { return reader_.matched(); }
  std::uint64_t dropped() const override { return dropped_.load(); }

 private:
  void on_sample(T& s, const fdds::SampleInfo& info) {
    if (info.sample_identity.writer_guid().guidPrefix == own_) return;  // our own heartbeats
    Message m;
    m.topic_id = topic_id_;
    m.timestamp_ns = wall_ns();
    m.source_timestamp_ns = info.source_timestamp.to_ns();
    if (!airs::ops::serialize(type_, s, m.data)) {
      dropped_.fetch_add(1);
      return;
    }
    run_ids_.add(s.header().run_id());
    counters_.received.fetch_add(1);
    queue_.push(std::move(m));
  }

  std::int64_t topic_id_;
  MessageQueue& queue_;
  RunIds& run_ids_;
  airs::dds::NodeCounters& counters_;
  eprosima::fastrtps::rtps::GuidPrefix_t own_;
  P type_;
  std::atomic<std::uint64_t> dropped_{0};
  airs::dds::Reader<T, P> reader_;  // last: its callback uses the members above
};

const char* reliability_name(fdds::ReliabilityQosPolicyKind k) { return k == fdds::RELIABLE_RELIABILITY_QOS ? "reliable" : "best_effort"; }
const char* durability_name(fdds::DurabilityQosPolicyKind k) {
  switch (k) {
    case fdds::VOLATILE_DURABILITY_QOS: return "volatile";
    case fdds::TRANSIENT_LOCAL_DURABILITY_QOS: return "transient_local";
    case fdds::TRANSIENT_DURABILITY_QOS: return "transient";
    case fdds::PERSISTENT_DURABILITY_QOS: return "persistent";
  }
  return "unknown";
}

// The writer QoS the nodes offer on this topic (its profile), as YAML.
std::string offered_qos(airs::dds::Participant& p, const airs::ops::TopicSpec& spec) {
  fdds::DataWriterQos q;
  std::ostringstream y;
  y << "- profile: " << spec.profile << "\n";
  if (p.publisher(spec.channel)->get_datawriter_qos_from_profile(spec.profile, q) == ReturnCode_t::RETCODE_OK) {
    y << "  reliability: " << reliability_name(q.reliability().kind) << "\n"
      << "  durability: " << durability_name(q.durability().kind) << "\n"
      << "  history: " << (q.history().kind == fdds::KEEP_ALL_HISTORY_QOS ? "keep_all" : "keep_last") << "\n";
    if (q.history().kind == fdds::KEEP_LAST_HISTORY_QOS) y << "  depth: " << q.history().depth << "\n";
  }
  y << "  partition: " << (spec.channel == airs::dds::Channel::kData ? "actor_<actor_id>" : "default");
  return y.str();
}

int run(const Options& o) {
  auto log = airs::dds::make_logger(o.node_name, o.run_dir);
  if (!o.reindex.empty()) {
    const airs::bag::Summary s = airs::bag::reindex(o.reindex);
    log->info("{}: {} messages in {} topics; wrote {}", o.reindex, s.messages, s.topics.size(),
              (fs::path(o.reindex) / airs::bag::kMetadataFile).string());
    return 0;
  }
  const auto topics = airs::ops::select_topics(o.topics, "--topics");
  const auto wait = o.wait_topics.empty() ? std::vector<const airs::ops::TopicSpec*>{}
                                          : airs::ops::select_topics(o.wait_topics, "--wait-topics");
  for (const auto* w : wait) {
    if (std::find(topics.begin(), topics.end(), w) == topics.end()) {
      throw airs::config::ConfigError(std::string("--wait-topics: ") + w->name + " is not recorded (see --topics)");
    }
  }
  std::string out = o.output;
  if (out.empty()) out = o.run_dir.empty() ? "recording_" + utc_stamp() : (fs::path(o.run_dir) / "recording").string();

  airs::dds::NodeCounters counters;
  auto part = airs::ops::make_tool_participant(o.tool, o.node_name, airs::dds::kAllActorsPartition);
  airs::bag::BagWriter bag(out, {std::chrono::milliseconds(o.batch_ms), o.batch_messages});
  bag.set_info("contract_version", std::to_string(airs::msg::AIRS_CONTRACT_VERSION));
  bag.set_info("domain", std::to_string(o.tool.domain));
  bag.set_info("recorder_start_ns", std::to_string(wall_ns()));

  MessageQueue queue;
  RunIds run_ids;
  std::vector<std::unique_ptr<TopicRecorder>> recorders;
  std::vector<const airs::ops::TopicSpec*> recorded;
  for (const airs::ops::TopicSpec* spec : topics) {
    std::string type_name = airs::ops::dispatch(spec->name, [](auto tag) {
      typename decltype(tag)::PubSub t;
      return std::string(t.getName());
    });
    const std::int64_t id = bag.add_topic({0, spec->name, type_name, "cdr", offered_qos(*part, *spec)});
    recorders.push_back(airs::ops::dispatch(spec->name, [&](auto tag) -> std::unique_ptr<TopicRecorder> {
      return std::make_unique<TypedRecorder<decltype(tag)>>(*part, *spec, id, queue, run_ids, counters);
    }));
    recorded.push_back(spec);
  }
  std::unique_ptr<airs::dds::HeartbeatPublisher> heartbeat;
  if (o.wait_start) heartbeat = std::make_unique<airs::dds::HeartbeatPublisher>(*part, o.node_name, o.run_id, 0, counters);
  std::unique_ptr<airs::dds::RunControlListener> control;
  if (o.run_id != 0) control = std::make_unique<airs::dds::RunControlListener>(*part, o.run_id, o.node_name);

  // The writer thread: everything queued goes into the file in batches.
  std::atomic<bool> stop_writer{false}, writer_failed{false};
  std::string writer_error;
  std::thread writer([&] {
    std::deque<Message> batch;
    try {
      while (true) {
        const bool last = stop_writer.load();
        queue.pop_all(batch, std::chrono::milliseconds(std::max(1, o.batch_ms / 4)));
        for (const Message& m : batch) bag.write(m);
        counters.published.fetch_add(batch.size());
        batch.clear();
        bag.tick();
        counters.lag.store(queue.size());
        if (last && queue.size() == 0) break;
      }
      bag.commit();
    } catch (const std::exception& e) {
      writer_error = e.what();
      writer_failed.store(true);
      airs::dds::request_shutdown();
    }
  });

  std::string names;
  for (const auto* t : recorded) names += (names.empty() ? "" : ", ") + std::string(t->name);
  log->info("recording {} topic(s) on domain {} into {}: {}", recorded.size(), o.tool.domain, bag.dir(), names);

  const auto t0 = std::chrono::steady_clock::now();
  const auto elapsed_s = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
  const auto stopping = [&] {
    return airs::dds::shutdown_requested() || (control && control->stopped()) ||
           (o.duration_s > 0 && elapsed_s() >= o.duration_s);
  };
  const auto ready = [&] {
    for (std::size_t i = 0; i < recorded.size(); ++i) {
      if (std::find(wait.begin(), wait.end(), recorded[i]) != wait.end() && recorders[i]->matched() < 1) return false;
    }
    return !o.wait_start || !control || control->matched() >= 1;
  };
  bool is_ready = false;
  auto next_progress = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  std::uint64_t last_count = 0;
  while (!stopping()) {
    if (!is_ready && ready()) {
      is_ready = true;
      counters.state.store(airs::dds::kReady);
      if (!wait.empty()) log->info("ready: every --wait-topics topic has a matched writer");
    }
    if (is_ready && control && control->started() && counters.state.load() == airs::dds::kReady) {
      counters.state.store(airs::dds::kRunning);
    }
    if (std::chrono::steady_clock::now() >= next_progress) {
      const std::uint64_t n = counters.received.load();
      log->info("{} messages recorded ({:.0f} msg/s), {} queued", n, static_cast<double>(n - last_count) / 10.0, queue.size());
      last_count = n;
      next_progress += std::chrono::seconds(10);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  // Samples still in flight (the last heartbeats after RUN_STOP): until
  // nothing new arrived for 100 ms, at most 2 s.
  if (!writer_failed.load()) {
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(2);
    std::uint64_t seen = counters.received.load();
    auto quiet_since = std::chrono::steady_clock::now();
    while (std::chrono::steady_clock::now() < until &&
           std::chrono::steady_clock::now() - quiet_since < std::chrono::milliseconds(100)) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
      const std::uint64_t now = counters.received.load();
      if (now != seen) {
        seen = now;
        quiet_since = std::chrono::steady_clock::now();
      }
    }
  }
  recorders.clear();  // no more callbacks
  stop_writer.store(true);
  writer.join();
  if (writer_failed.load()) {
    counters.state.store(airs::dds::kFailed);
    if (heartbeat) heartbeat->publish_now();
    log->error("{}", writer_error);
    return 1;
  }
  bag.set_info("run_id", o.run_id != 0 ? std::to_string(o.run_id) : run_ids.joined());
  bag.set_info("recorder_end_ns", std::to_string(wall_ns()));
  const airs::bag::Summary s = bag.finish();
  counters.state.store(airs::dds::kDone);
  if (heartbeat) heartbeat->publish_now();
  std::string counts;
  for (const auto& c : s.topics) counts += (counts.empty() ? "" : ", ") + c.topic.name + " " + std::to_string(c.count);
  log->info("{} messages ({:.1f} MB of payload) over {:.1f} s in {}: {}", s.messages, static_cast<double>(s.bytes) / 1e6,
            static_cast<double>(s.end_ns - s.start_ns) / 1e9, bag.dir(), counts);
  return 0;
}

const char* kFooter = R"(
OUTPUT
  DIR/recording.db3   SQLite (WAL journal): topics(id, name, type, serialization_format, offered_qos_profiles),
                      messages(id, topic_id, timestamp, source_timestamp, data), info(key, value);
                      timestamps in ns since the Unix epoch, data = the serialized CDR payload as on the wire
  DIR/metadata.yaml   duration, message counts per topic, run id, contract version (docs/recording.md)
  A recorder killed with SIGKILL leaves every batch committed so far; `airs_record --reindex DIR` then
  rewrites metadata.yaml from the file.

TOPICS
  airs/long_state airs/long_action airs/short_state airs/short_action airs/step_outcome airs/long_outcome
  (partition actor_*), airs/policy_weights airs/run_control airs/heartbeat (default partition);
  the airs/ prefix may be left out.

IN A LAUNCH FILE
  - {name: airs_record, per_actor: false, exe: /path/to/airs_record,
     args: [--wait-topics, "short_state,step_outcome"]}
  airs_launch passes --config --run-dir --domain --run-id --profiles --wait-start: the recording goes to
  RUN/recording, the recorder reports on airs/heartbeat and stops at the run's RUN_STOP.

EXIT STATUS
  0 recorded (or reindexed); 1 DDS or file error; 2 bad command line.
)";

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"airs_record: record the AIRS DDS topics into a SQLite recording (rosbag2 layout, CDR payloads)"};
  app.footer(kFooter);
  Options o;
  airs::ops::add_tool_options(app, o.tool);
  app.add_option("-o,--output", o.output, "Recording directory (default RUN_DIR/recording, else recording_<UTC time>)");
  app.add_option("--topics", o.topics, "Topics to record, comma-separated (default: every topic)")->delimiter(',');
  app.add_option("--wait-topics", o.wait_topics, "Report ready once each of these topics has a matched writer")->delimiter(',');
  app.add_option("--duration", o.duration_s, "Stop after this many seconds (default: until SIGINT/SIGTERM or RUN_STOP)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--batch-ms", o.batch_ms, "Commit a batch at least this often, ms")->check(CLI::Range(1, 60000));
  app.add_option("--batch-messages", o.batch_messages, "Commit a batch when it holds this many messages")->check(CLI::Range(1, 1000000));
  app.add_option("--run-dir", o.run_dir, "Run directory: default output RUN_DIR/recording, log RUN_DIR/logs/airs_record.log");
  app.add_option("--run-id", o.run_id, "Run id: stop at this run's RUN_STOP; written to metadata.yaml (0: any run)");
  app.add_flag("--wait-start", o.wait_start, "Run as a launched node: heartbeats (starting, ready, running, done)");
  app.add_option("--node-name", o.node_name, "Node name in heartbeats and logs");
  app.add_option("--reindex", o.reindex, "Rewrite metadata.yaml of the recording DIR from its file, then exit")
      ->check(CLI::ExistingDirectory);
  return airs::dds::node_main(app, argc, argv, "airs_record", [&] {
    try {
      return run(o);
    } catch (const airs::bag::BagError& e) {
      std::fprintf(stderr, "airs_record: %s\n", e.what());
      return 1;
    }
  });
}
