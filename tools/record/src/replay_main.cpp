// airs_replay: publishes a recording of airs_record again, in receive-time
// order, with the original timing (scaled by --rate) or as fast as the
// readers take it (--fast).
//
//   airs_replay rec --domain 7 --profiles launch/dds_profiles.xml
//   airs_replay rec --fast --topics step_outcome,long_outcome --wait-readers 1
//
// Every payload is decoded into its typed sample and written unchanged
// (header, seq and stamp as recorded) by a writer of the topic's QoS profile;
// a data topic's sample goes out in the partition actor_<header.actor_id>, as
// it was published, a control topic's in the default partition. Before the
// first sample each reliable writer waits for --wait-readers matched readers;
// at the end the replayer waits until the reliable readers acknowledged
// everything.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <map>
#include <set>
#include <thread>

#include <CLI/CLI.hpp>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/publisher/qos/PublisherQos.hpp>

#include "airs/dds/node.hpp"
#include "bag.hpp"
#include "topics.hpp"

namespace {

namespace fdds = eprosima::fastdds::dds;
using Clock = std::chrono::steady_clock;

struct Options {
  airs::ops::ToolCli tool;
  std::string recording;
  double rate = 1.0;
  double start_offset_s = 0.0;
  std::vector<std::string> topics;  // empty: every recorded topic
  bool fast = false;
  int wait_readers = -1;            // -1: 1 with --fast, else 0
  double wait_timeout_s = 30.0;
  bool quiet = false;
};

// Publishers per partition (actor_<id>), made on first use.
class Partitions {
 public:
  explicit Partitions(airs::dds::Participant& p) : p_(p) {}
  fdds::Publisher* of(std::uint32_t actor) {
    auto it = pubs_.find(actor);
    if (it != pubs_.end()) return it->second;
    fdds::PublisherQos q = p_.get()->get_default_publisher_qos();
    q.partition().push_back(airs::dds::partition_of(actor).c_str());
    fdds::Publisher* pub = p_.get()->create_publisher(q);
    if (pub == nullptr) throw airs::dds::TransportError("cannot create a publisher in partition " + airs::dds::partition_of(actor));
    pubs_[actor] = pub;
    return pub;
  }

 private:
  airs::dds::Participant& p_;
  std::map<std::uint32_t, fdds::Publisher*> pubs_;
};

// The writers of one recorded topic: one per partition for data topics.
class TopicOutput {
 public:
  virtual ~TopicOutput() = default;
  // Creates the writer of `actor`'s partition (data topics) or the control writer.
  virtual void open(std::uint32_t actor) = 0;
  // Decodes and writes one payload; false if it does not decode or the write fails.
  virtual bool publish(const std::vector<std::uint8_t>& payload) = 0;
  // Fewest matched readers over this topic's writers.
  virtual int min_matched() const = 0;
  virtual std::vector<fdds::DataWriter*> writers() const = 0;
};

template <typename Tag>
class TypedOutput : public TopicOutput {
  using T = typename Tag::Sample;
  using P = typename Tag::PubSub;

 public:
  TypedOutput(airs::dds::Participant& p, Partitions& parts, const airs::ops::TopicSpec& spec, double retry_s)
      : p_(p), parts_(parts), spec_(spec), retry_s_(retry_s) {
    topic_ = p.topic(spec.name, fdds::TypeSupport(new P()));
  }
  ~TypedOutput() override {
    for (auto& [key, w] : writers_) publishers_[key]->delete_datawriter(w);
  }

  void open(std::uint32_t actor) override {
    const std::uint32_t key = spec_.channel == airs::dds::Channel::kData ? actor : kControlKey;
    if (writers_.count(key) > 0) return;
    fdds::Publisher* pub = key == kControlKey ? p_.publisher(airs::dds::Channel::kControl) : parts_.of(actor);
    fdds::DataWriter* w = pub->create_datawriter_with_profile(topic_, spec_.profile);
    if (w == nullptr) throw airs::dds::TransportError(std::string("cannot create a writer on ") + spec_.name);
    writers_[key] = w;
    publishers_[key] = pub;
  }

  bool publish(const std::vector<std::uint8_t>& payload) override {
    if (!airs::ops::deserialize(type_, payload, sample_)) return false;
    const std::uint32_t key = spec_.channel == airs::dds::Channel::kData ? sample_.header().actor_id() : kControlKey;
    auto it = writers_.find(key);
    if (it == writers_.end()) return false;
    // A full history blocks up to the profile's max_blocking_time; try again
    // while the readers catch up, for at most `retry_s`.
    const auto until = Clock::now() + std::chrono::milliseconds(static_cast<long>(retry_s_ * 1000));
    while (!it->second->write(&sample_)) {
      if (airs::dds::shutdown_requested() || Clock::now() >= until) return false;
    }
    return true;
  }

  int min_matched() const override {
    int n = -1;
    for (const auto& [actor, w] : writers_) {
      fdds::PublicationMatchedStatus s;
      w->get_publication_matched_status(s);
      n = n < 0 ? s.current_count : std::min(n, s.current_count);
    }
    return std::max(n, 0);
  }

  std::vector<fdds::DataWriter*> writers() const override {
    std::vector<fdds::DataWriter*> out;
    for (const auto& [actor, w] : writers_) out.push_back(w);
    return out;
  }

 private:
  static constexpr std::uint32_t kControlKey = 0xffffffffu;
  airs::dds::Participant& p_;
  Partitions& parts_;
  const airs::ops::TopicSpec& spec_;
  double retry_s_;
  fdds::Topic* topic_ = nullptr;
  P type_;
  T sample_;
  std::map<std::uint32_t, fdds::DataWriter*> writers_;  // by actor id (kControlKey: control topics)
  std::map<std::uint32_t, fdds::Publisher*> publishers_;
};

int run(const Options& o) {
  auto log = airs::dds::make_logger("airs_replay", "");
  if (o.quiet) log->set_level(spdlog::level::warn);
  airs::bag::BagReader bag(o.recording);
  const airs::bag::Summary summary = bag.summary();
  if (!bag.checksummed()) {
    log->warn("{}: {} has no message checksums: a corrupt message would be replayed as it is", o.recording,
              airs::bag::kFormatNoCrc);
  }
  const std::vector<std::string> wanted = o.topics;
  airs::ops::select_topics(wanted, "--topics");  // names must be known

  auto part = airs::ops::make_tool_participant(o.tool, "airs_replay", "");
  Partitions parts(*part);
  std::map<std::int64_t, std::unique_ptr<TopicOutput>> outputs;  // by topics.id
  std::map<std::int64_t, const airs::ops::TopicSpec*> specs;
  for (const airs::bag::TopicMeta& t : bag.topics()) {
    const airs::ops::TopicSpec* spec = airs::ops::find_topic(t.name);
    if (spec == nullptr) {
      log->warn("{}: not a topic of the contract; skipped", t.name);
      continue;
    }
    bool selected = wanted.empty();
    for (const auto& w : wanted) selected = selected || airs::ops::find_topic(w) == spec;
    if (!selected) continue;
    const std::string type = airs::ops::dispatch(spec->name, [](auto tag) {
      typename decltype(tag)::PubSub ts;
      return std::string(ts.getName());
    });
    if (t.type != type || t.serialization_format != "cdr") {
      throw airs::bag::BagError(t.name + ": recorded as " + t.type + " (" + t.serialization_format + "), this build has " +
                                type + " (cdr)");
    }
    outputs[t.id] = airs::ops::dispatch(spec->name, [&](auto tag) -> std::unique_ptr<TopicOutput> {
      return std::make_unique<TypedOutput<decltype(tag)>>(*part, parts, *spec, o.wait_timeout_s);
    });
    specs[t.id] = spec;
  }
  if (outputs.empty()) {
    log->warn("nothing to replay: no recorded topic selected");
    return 0;
  }
  std::set<std::int64_t> ids;
  for (const auto& kv : outputs) ids.insert(kv.first);

  const std::int64_t from_ns = summary.start_ns + static_cast<std::int64_t>(o.start_offset_s * 1e9);
  // A writer per partition the recording uses, before the first sample, so
  // that readers match before anything is sent. This pass reads every message
  // whole, which checks its CRC: a corrupt recording is refused before any
  // message goes out.
  std::uint64_t total = 0;
  bag.for_each(ids, from_ns, [&](const airs::bag::Message& m) {
    const auto h = airs::ops::read_header(m.data.data(), m.data.size());
    if (h) outputs[m.topic_id]->open(h->actor_id());
    ++total;
    return true;
  }, bag.checksummed() ? 0 : 64);
  const int need = o.wait_readers >= 0 ? o.wait_readers : (o.fast ? 1 : 0);
  const auto wait_ms = std::chrono::milliseconds(static_cast<long>(o.wait_timeout_s * 1000));
  if (need > 0) {
    const auto matched = [&] {
      for (const auto& [id, out] : outputs) {
        if (specs[id]->reliable && out->min_matched() < need) return false;
      }
      return true;
    };
    if (!airs::dds::wait_until(matched, wait_ms)) {
      if (airs::dds::shutdown_requested()) return 130;
      std::string missing;
      for (const auto& [id, out] : outputs) {
        if (specs[id]->reliable && out->min_matched() < need) {
          missing += (missing.empty() ? "" : ", ") + std::string(specs[id]->name) + " (" + std::to_string(out->min_matched()) + ")";
        }
      }
      log->error("fewer than {} matched reader(s) after {} s on {}", need, o.wait_timeout_s, missing);
      return 1;
    }
  }
  log->info("replaying {} messages of {} topic(s) from {} ({})", total, outputs.size(), o.recording,
            o.fast ? std::string("as fast as possible") : fmt::format("rate {}", o.rate));

  std::map<std::int64_t, std::uint64_t> sent;
  std::uint64_t failed = 0;
  const auto t0 = Clock::now();
  bool interrupted = false;
  bag.for_each(ids, from_ns, [&](const airs::bag::Message& m) {
    if (!o.fast) {
      const auto due = t0 + std::chrono::nanoseconds(static_cast<std::int64_t>(static_cast<double>(m.timestamp_ns - from_ns) / o.rate));
      while (Clock::now() < due) {
        if (airs::dds::shutdown_requested()) break;
        std::this_thread::sleep_until(std::min(due, Clock::now() + std::chrono::milliseconds(50)));
      }
    }
    if (airs::dds::shutdown_requested()) {
      interrupted = true;
      return false;
    }
    if (outputs[m.topic_id]->publish(m.data)) {
      ++sent[m.topic_id];
    } else if (!airs::dds::shutdown_requested() && failed++ == 0) {
      log->warn("{}: a payload did not decode or could not be written", specs[m.topic_id]->name);
    }
    return true;
  });
  const double secs = std::chrono::duration<double>(Clock::now() - t0).count();
  // Reliable readers get everything before we leave.
  for (const auto& [id, out] : outputs) {
    if (!specs[id]->reliable) continue;
    for (auto* w : out->writers()) {
      if (w->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(o.wait_timeout_s)) != ReturnCode_t::RETCODE_OK) {
        log->warn("{}: not every reader acknowledged within {} s", specs[id]->name, o.wait_timeout_s);
      }
    }
  }
  std::uint64_t n = 0;
  std::string counts;
  for (const auto& [id, c] : sent) {
    n += c;
    counts += (counts.empty() ? "" : ", ") + std::string(specs[id]->name) + " " + std::to_string(c);
  }
  log->info("{} messages in {:.2f} s ({:.0f} msg/s){}{}: {}", n, secs, secs > 0 ? static_cast<double>(n) / secs : 0.0,
            failed > 0 ? ", failed " + std::to_string(failed) : "", interrupted ? ", interrupted" : "", counts);
  if (interrupted) return 130;
  return failed > 0 ? 1 : 0;
}

const char* kFooter = R"(
TIMING
  Messages go out in the order they were received (messages.timestamp). A message received t seconds
  after the first one at or after --start-offset is published t / --rate seconds after replay starts;
  --fast publishes each as soon as the previous one is written (a full reliable history blocks until
  the readers catch up), still in order.

PARTITIONS AND QOS
  Data topics (states, actions, outcomes) are written in the partition actor_<header.actor_id> of each
  sample, control topics in the default partition, each with its profile of dds_profiles.xml. Samples
  are written unchanged: receivers that check the run id need the recorded run's id (--run-id).

EXIT STATUS
  0 replayed; 1 readers not matched in time, a payload that does not decode, a message that fails its
  CRC (checked for every message before the first is published), DDS or file error;
  2 bad command line; 130 interrupted.
)";

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"airs_replay: publish an airs_record recording again, with its timing or as fast as possible"};
  app.footer(kFooter);
  Options o;
  app.add_option("recording", o.recording, "Recording directory (or its recording.db3)")->required()->check(CLI::ExistingPath);
  airs::ops::add_tool_options(app, o.tool);
  app.add_option("--rate", o.rate, "Speed factor of the recorded timing (2: twice as fast)")->check(CLI::PositiveNumber);
  app.add_option("--start-offset", o.start_offset_s, "Skip the first this many seconds of the recording")->check(CLI::NonNegativeNumber);
  app.add_option("--topics", o.topics, "Topics to replay, comma-separated (default: every recorded topic)")->delimiter(',');
  app.add_flag("--fast", o.fast, "As fast as possible, in order (ignores --rate)");
  app.add_option("--wait-readers", o.wait_readers,
                 "Before publishing, wait until every reliable writer has this many matched readers (default 1 with --fast, else 0)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--wait-timeout", o.wait_timeout_s, "Seconds to wait for readers, and for acknowledgments at the end")
      ->check(CLI::PositiveNumber);
  app.add_flag("--quiet", o.quiet, "Warnings and errors only");
  return airs::dds::node_main(app, argc, argv, "airs_replay", [&] {
    try {
      return run(o);
    } catch (const airs::bag::BagError& e) {
      std::fprintf(stderr, "airs_replay: %s\n", e.what());
      return 1;
    }
  });
}
