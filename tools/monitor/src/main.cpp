// airs_monitor: looks at a running service from outside.
//
//   airs_monitor list --domain 7 [--duration 2] [--json]   topics seen by discovery, publishers, subscribers
//   airs_monitor echo airs/step_outcome [--count 5] [--full]  samples as JSON lines
//   airs_monitor hz airs/step_outcome [--window 1000] [--json]  rate and latency, once a second
//
// list creates no endpoint: it counts the writers and readers that discovery
// announces (DomainParticipantListener) for --duration seconds. echo and hz
// subscribe best-effort (a reliable topic) or with the topic's profile (the
// rest), data topics in the partition actor_* (--partition to narrow): an
// observer never makes a writer resend (see observer_profile). hz's latency
// is the receive time on this host's steady clock minus header.stamp_ns
// (the sender's steady clock), so it is meaningful only for publishers on
// the same host.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <deque>
#include <map>
#include <functional>
#include <mutex>
#include <set>
#include <thread>

#include <CLI/CLI.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/rtps/builtin/data/ReaderProxyData.h>
#include <fastdds/rtps/builtin/data/WriterProxyData.h>
#include <fastdds/rtps/reader/ReaderDiscoveryInfo.h>
#include <fastdds/rtps/writer/WriterDiscoveryInfo.h>
#include <nlohmann/json.hpp>

#include "airs/dds/node.hpp"
#include "sample_json.hpp"
#include "topics.hpp"

namespace {

namespace fdds = eprosima::fastdds::dds;
namespace rtps = eprosima::fastrtps::rtps;
using Clock = std::chrono::steady_clock;

struct Options {
  airs::ops::ToolCli tool;
  std::string topic;
  std::string partition = airs::dds::kAllActorsPartition;  // data topics
  double duration_s = 0.0;    // list: discovery time (default 2); echo/hz: 0 = until Ctrl-C
  std::uint64_t count = 0;    // echo: stop after this many samples (0: no limit)
  bool full = false;
  std::size_t window = 1000;  // hz: samples in the rate/latency window
  bool json = false;
};

bool expired(Clock::time_point t0, double duration_s) {
  return duration_s > 0 && std::chrono::duration<double>(Clock::now() - t0).count() >= duration_s;
}

// ---- list ------------------------------------------------------------------

class DiscoveryTable : public fdds::DomainParticipantListener {
 public:
  struct Endpoint {
    std::string topic, type;
    std::vector<std::string> partitions;
  };

  void on_publisher_discovery(fdds::DomainParticipant*, rtps::WriterDiscoveryInfo&& info) override {
    const auto& d = info.info;
    update(writers_, d.guid(), info.status == rtps::WriterDiscoveryInfo::REMOVED_WRITER,
           {d.topicName().to_string(), d.typeName().to_string(), d.m_qos.m_partition.names()});
  }
  void on_subscriber_discovery(fdds::DomainParticipant*, rtps::ReaderDiscoveryInfo&& info) override {
    const auto& d = info.info;
    update(readers_, d.guid(), info.status == rtps::ReaderDiscoveryInfo::REMOVED_READER,
           {d.topicName().to_string(), d.typeName().to_string(), d.m_qos.m_partition.names()});
  }

  struct Row {
    std::string type;
    int publishers = 0, subscribers = 0;
    std::set<std::string> partitions;
  };
  std::map<std::string, Row> rows() const {
    std::lock_guard<std::mutex> lock(mu_);
    std::map<std::string, Row> out;
    const auto add = [&](const Endpoint& e, bool writer) {
      Row& r = out[e.topic];
      if (r.type.empty()) r.type = e.type;
      (writer ? r.publishers : r.subscribers) += 1;
      if (e.partitions.empty()) r.partitions.insert("");
      for (const auto& p : e.partitions) r.partitions.insert(p);
    };
    for (const auto& kv : writers_) add(kv.second, true);
    for (const auto& kv : readers_) add(kv.second, false);
    return out;
  }

 private:
  void update(std::map<rtps::GUID_t, Endpoint>& m, const rtps::GUID_t& guid, bool removed, Endpoint e) {
    std::lock_guard<std::mutex> lock(mu_);
    if (removed) {
      m.erase(guid);
    } else {
      m[guid] = std::move(e);
    }
  }
  mutable std::mutex mu_;
  std::map<rtps::GUID_t, Endpoint> writers_, readers_;
};

int run_list(const Options& o) {
  DiscoveryTable table;
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  const std::string xml = airs::ops::profiles_file(o.tool);
  if (factory->load_XML_profiles_file(xml) != ReturnCode_t::RETCODE_OK) {
    throw airs::dds::TransportError("cannot load DDS profiles from " + xml);
  }
  // The listener is attached at creation, so no announcement is missed.
  fdds::DomainParticipant* p =
      factory->create_participant_with_profile(o.tool.domain, o.tool.participant_profile, &table, fdds::StatusMask::none());
  if (p == nullptr) throw airs::dds::TransportError("cannot create a participant on domain " + std::to_string(o.tool.domain));
  const double secs = o.duration_s > 0 ? o.duration_s : 2.0;
  const auto t0 = Clock::now();
  while (!expired(t0, secs) && !airs::dds::shutdown_requested()) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  p->set_listener(nullptr);
  const auto rows = table.rows();
  factory->delete_participant(p);

  const auto partitions = [](const DiscoveryTable::Row& r) {
    std::string s;
    for (const auto& p : r.partitions) s += (s.empty() ? "" : ",") + (p.empty() ? std::string("(default)") : p);
    return s;
  };
  if (o.json) {
    for (const auto& [topic, r] : rows) {
      nlohmann::ordered_json j{{"topic", topic},
                               {"type", r.type},
                               {"publishers", r.publishers},
                               {"subscribers", r.subscribers},
                               {"partitions", std::vector<std::string>(r.partitions.begin(), r.partitions.end())}};
      std::printf("%s\n", j.dump().c_str());
    }
  } else {
    std::printf("%-22s %-26s %10s %11s  %s\n", "TOPIC", "TYPE", "PUBLISHERS", "SUBSCRIBERS", "PARTITIONS");
    for (const auto& [topic, r] : rows) {
      std::printf("%-22s %-26s %10d %11d  %s\n", topic.c_str(), r.type.c_str(), r.publishers, r.subscribers,
                  partitions(r).c_str());
    }
    if (rows.empty()) std::printf("(no topics seen on domain %d in %.1f s)\n", o.tool.domain, secs);
  }
  std::fflush(stdout);
  return 0;
}

// ---- echo and hz -----------------------------------------------------------

// The reader profile of an observer: best-effort for a topic whose writers
// are reliable. An observer that falls behind a 5 kHz topic loses samples;
// reliably, the writer would resend them from Fast DDS's flow-controller
// thread, and in Fast DDS 2.9.1 a reader leaving while that thread sends
// deadlocks the writer's process for good (StatefulWriter::matched_reader_remove
// against the flow controller, fixed upstream after 2.9; seen: env_node stuck
// in DataWriter::write after airs_monitor echo exited). hz then counts the
// samples that arrive, which is what this host sees.
const char* observer_profile(const airs::ops::TopicSpec& spec) {
  return std::strcmp(spec.profile, airs::dds::kReliableProfile) == 0 ? airs::dds::kStepReaderProfile : spec.profile;
}

std::unique_ptr<airs::dds::Participant> subscriber_participant(const Options& o, const airs::ops::TopicSpec& spec) {
  return airs::ops::make_tool_participant(o.tool, "airs_monitor", spec.channel == airs::dds::Channel::kData ? o.partition : "");
}

int run_echo(const Options& o, const airs::ops::TopicSpec& spec) {
  auto part = subscriber_participant(o, spec);
  airs::dds::BlockingQueue<std::string> lines;
  const airs::ops::JsonOptions jo{o.full};
  auto reader = airs::ops::dispatch(spec.name, [&](auto tag) -> std::shared_ptr<void> {
    using Tag = decltype(tag);
    return std::make_shared<airs::dds::Reader<typename Tag::Sample, typename Tag::PubSub>>(
        *part, spec.channel, spec.name, observer_profile(spec),
        [&lines, jo](typename Tag::Sample& s, const fdds::SampleInfo&) { lines.push(airs::ops::to_json(s, jo).dump()); });
  });
  std::uint64_t n = 0;
  const auto t0 = Clock::now();
  while (!airs::dds::shutdown_requested() && !expired(t0, o.duration_s) && (o.count == 0 || n < o.count)) {
    auto line = lines.pop(std::chrono::milliseconds(50));
    if (!line) continue;
    std::printf("%s\n", line->c_str());
    std::fflush(stdout);
    ++n;
  }
  reader.reset();
  return 0;
}

// Receive times and latencies of the newest `window` samples.
class RateWindow {
 public:
  explicit RateWindow(std::size_t window) : window_(std::max<std::size_t>(window, 2)) {}
  void add(std::uint64_t stamp_ns) {
    const std::uint64_t now = airs::dds::now_ns();
    std::lock_guard<std::mutex> lock(mu_);
    recv_.push_back(now);
    latency_.push_back(static_cast<double>(static_cast<std::int64_t>(now - stamp_ns)));
    if (recv_.size() > window_) {
      recv_.pop_front();
      latency_.pop_front();
    }
    ++total_;
  }
  struct Stats {
    std::uint64_t total = 0;
    std::size_t n = 0;
    double rate_hz = 0, mean_us = 0, min_us = 0, max_us = 0, std_us = 0;
  };
  Stats stats() const {
    std::lock_guard<std::mutex> lock(mu_);
    Stats s;
    s.total = total_;
    s.n = recv_.size();
    if (s.n >= 2 && recv_.back() > recv_.front()) {
      s.rate_hz = static_cast<double>(s.n - 1) / (static_cast<double>(recv_.back() - recv_.front()) / 1e9);
    }
    if (s.n > 0) {
      double sum = 0, sq = 0;
      s.min_us = s.max_us = latency_.front() / 1e3;
      for (double l : latency_) {
        sum += l / 1e3;
        sq += (l / 1e3) * (l / 1e3);
        s.min_us = std::min(s.min_us, l / 1e3);
        s.max_us = std::max(s.max_us, l / 1e3);
      }
      s.mean_us = sum / static_cast<double>(s.n);
      s.std_us = std::sqrt(std::max(0.0, sq / static_cast<double>(s.n) - s.mean_us * s.mean_us));
    }
    return s;
  }

 private:
  std::size_t window_;
  mutable std::mutex mu_;
  std::deque<std::uint64_t> recv_;
  std::deque<double> latency_;
  std::uint64_t total_ = 0;
};

// How long hz waits for a writer of its topic before its first second starts.
constexpr auto kHzDiscovery = std::chrono::seconds(10);

int run_hz(const Options& o, const airs::ops::TopicSpec& spec) {
  auto part = subscriber_participant(o, spec);
  RateWindow win(o.window);
  std::function<int()> matched;
  auto reader = airs::ops::dispatch(spec.name, [&](auto tag) -> std::shared_ptr<void> {
    using Tag = decltype(tag);
    auto r = std::make_shared<airs::dds::Reader<typename Tag::Sample, typename Tag::PubSub>>(
        *part, spec.channel, spec.name, observer_profile(spec),
        [&win](typename Tag::Sample& s, const fdds::SampleInfo&) { win.add(s.header().stamp_ns()); });
    matched = [r = r.get()] { return r->matched(); };
    return r;
  });
  // --duration counts seconds of rates, not of discovery: the first second
  // starts once a writer matched (or after kHzDiscovery without one).
  const auto t_discovery = Clock::now();
  while (!airs::dds::shutdown_requested() && matched() < 1 && Clock::now() - t_discovery < kHzDiscovery) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  const auto t0 = Clock::now();
  auto next = t0 + std::chrono::seconds(1);
  std::uint64_t last_total = 0;
  while (!airs::dds::shutdown_requested() && !expired(t0, o.duration_s)) {
    std::this_thread::sleep_until(std::min(next, Clock::now() + std::chrono::milliseconds(50)));
    if (Clock::now() < next) continue;
    next += std::chrono::seconds(1);
    const RateWindow::Stats s = win.stats();
    const bool fresh = s.total != last_total;
    last_total = s.total;
    if (o.json) {
      nlohmann::ordered_json j{{"topic", spec.name}, {"total", s.total}, {"new", fresh}};
      if (fresh) {
        j["rate_hz"] = s.rate_hz;
        j["window"] = s.n;
        j["latency_us"] = {{"mean", s.mean_us}, {"min", s.min_us}, {"max", s.max_us}, {"std", s.std_us}};
      }
      std::printf("%s\n", j.dump().c_str());
    } else if (fresh) {
      std::printf("%s: %.1f Hz, latency mean %.1f us (min %.1f, max %.1f, std %.1f), window %zu, total %llu\n", spec.name,
                  s.rate_hz, s.mean_us, s.min_us, s.max_us, s.std_us, s.n, static_cast<unsigned long long>(s.total));
    } else {
      std::printf("%s: no new messages (total %llu)\n", spec.name, static_cast<unsigned long long>(s.total));
    }
    std::fflush(stdout);
  }
  reader.reset();
  return 0;
}

const airs::ops::TopicSpec& topic_of(const Options& o) {
  const airs::ops::TopicSpec* t = airs::ops::find_topic(o.topic);
  if (t == nullptr) airs::ops::select_topics({o.topic}, "TOPIC");  // throws, naming the known topics
  return *t;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"airs_monitor: topics, samples and rates of a running AIRS DDS service"};
  app.footer(R"(
EXAMPLES
  airs_monitor list --domain 7 --profiles launch/dds_profiles.xml
  airs_monitor echo airs/step_outcome --count 3 --domain 7      one JSON object per sample
  airs_monitor echo heartbeat --partition actor_0 --full         the airs/ prefix may be left out
  airs_monitor hz short_state --window 500 --json                rate (Hz) and latency (us) once a second

  Data topics are read in the partition actor_* (every actor) unless --partition says otherwise.
  echo and hz read best-effort: a sample this host drops is not resent (and not counted by hz);
  use airs_record for every sample.
  hz's latency is this host's steady clock at receipt minus header.stamp_ns: same host only.

EXIT STATUS
  0 done (--count reached, --duration over, or Ctrl-C); 1 DDS error; 2 bad command line or topic.
)");
  app.require_subcommand(1);
  Options o;
  CLI::App* list = app.add_subcommand("list", "Topics seen by discovery, with their type, publishers and subscribers");
  CLI::App* echo = app.add_subcommand("echo", "Print a topic's samples as JSON lines");
  CLI::App* hz = app.add_subcommand("hz", "Print a topic's rate and latency (header.stamp_ns to receipt) once a second");
  for (CLI::App* sub : {list, echo, hz}) airs::ops::add_tool_options(*sub, o.tool);
  list->add_option("--duration", o.duration_s, "Seconds of discovery before printing (default 2)")->check(CLI::PositiveNumber);
  list->add_flag("--json", o.json, "One JSON object per topic");
  for (CLI::App* sub : {echo, hz}) {
    sub->add_option("topic", o.topic, "Topic, e.g. airs/step_outcome (the airs/ prefix may be left out)")->required();
    sub->add_option("--partition", o.partition, "Partition of data topics (default actor_*: every actor)");
  }
  echo->add_option("--duration", o.duration_s, "Stop after this many seconds (default: until Ctrl-C)")->check(CLI::NonNegativeNumber);
  hz->add_option("--duration", o.duration_s,
                 "Stop after this many seconds of rates, counted from the first matched writer (waiting up to 10 s for "
                 "one; default: until Ctrl-C)")
      ->check(CLI::NonNegativeNumber);
  echo->add_option("--count", o.count, "Stop after this many samples");
  echo->add_flag("--full", o.full, "Print every element of long sequences (default: len, min, max, mean, head)");
  hz->add_option("--window", o.window, "Samples the rate and latency are computed over")->check(CLI::Range(2, 10000000));
  hz->add_flag("--json", o.json, "One JSON object per line");
  return airs::dds::node_main(app, argc, argv, "airs_monitor", [&] {
    if (list->parsed()) return run_list(o);
    const airs::ops::TopicSpec& spec = topic_of(o);
    return echo->parsed() ? run_echo(o, spec) : run_hz(o, spec);
  });
}
