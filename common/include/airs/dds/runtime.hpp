// DDS plumbing shared by every node: a participant created from the XML
// profiles, typed writers and readers whose QoS comes from named profiles, a
// blocking queue that hands samples from DDS listener threads to a node's main
// loop, shutdown on SIGINT/SIGTERM and a heartbeat publisher.
//
// Construction failures throw TransportError naming what failed. Readers call
// their callback on Fast DDS's listener thread: callbacks must not block and
// must not throw (exceptions are caught, counted and logged).
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

namespace airs::dds {

class TransportError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Topic names: the public contract (docs/topics.md).
inline constexpr const char* kShortStateTopic = "airs/short_state";
inline constexpr const char* kShortActionTopic = "airs/short_action";
inline constexpr const char* kStepOutcomeTopic = "airs/step_outcome";
inline constexpr const char* kLongStateTopic = "airs/long_state";
inline constexpr const char* kLongActionTopic = "airs/long_action";
inline constexpr const char* kLongOutcomeTopic = "airs/long_outcome";
inline constexpr const char* kPolicyWeightsTopic = "airs/policy_weights";
inline constexpr const char* kRunControlTopic = "airs/run_control";
inline constexpr const char* kHeartbeatTopic = "airs/heartbeat";

// QoS profile names in launch/dds_profiles.xml.
inline constexpr const char* kReliableProfile = "airs_reliable";
// Readers on a step's critical path (agents' state readers, the env's action
// readers): best-effort against the reliable writers, which every other
// reader still gets reliably; env_node and the agents repair a loss.
inline constexpr const char* kStepReaderProfile = "airs_step";
inline constexpr const char* kWeightsProfile = "airs_weights";
inline constexpr const char* kHeartbeatProfile = "airs_heartbeat";

struct ParticipantOptions {
  int domain_id = 0;
  std::string profiles_file;                      // Fast DDS XML; empty: XML already loaded / defaults
  std::string participant_profile = "airs_participant";
  std::string name = "airs_node";
  std::string data_partition;  // partition of the publisher and subscriber; empty: default
  // RTPS participant id, which fixes the participant's ports (shared-memory
  // and UDP). -1: the environment's AIRS_DDS_PARTICIPANT_ID if set (the
  // launcher gives every node it starts an id no earlier process of the run
  // had), else Fast DDS's choice (the lowest free ports).
  int participant_id = -1;
};

// The environment variable the launcher sets for each node it starts.
inline constexpr const char* kParticipantIdEnv = "AIRS_DDS_PARTICIPANT_ID";
// Fast DDS's own log verbosity in every node: error (its default), warning or info.
inline constexpr const char* kFastddsLogEnv = "AIRS_FASTDDS_LOG";
// Participant ids whose ports stay inside their domain's port range (Fast DDS's
// default port mapping: 250 ports per domain, 2 per participant after 10).
inline constexpr int kMaxParticipantId = 119;

// Calls Fast DDS made in this process to its DDS-Security matching of a
// discovered participant's builtin endpoints, how many of them found another
// one in progress on another thread (fastdds_security_race.cpp serialises
// them: Fast DDS 2.9.1 races there), and how many of those went on unserialised
// after a wait (a lock order the fix did not foresee).
struct SecurityMatchCounts {
  std::uint64_t calls = 0;
  std::uint64_t overlaps = 0;
  std::uint64_t unserialised = 0;
};
SecurityMatchCounts security_match_counts();

// Monotonic nanoseconds (steady clock), the stamp of every sample.
std::uint64_t now_ns();

// Which publisher/subscriber an endpoint uses: the data partition of the
// participant, or the default partition for control topics.
enum class Channel { kData, kControl };

// One DomainParticipant with a publisher and a subscriber per Channel.
class Participant {
 public:
  explicit Participant(const ParticipantOptions& options);
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  eprosima::fastdds::dds::DomainParticipant* get() const { return participant_; }
  eprosima::fastdds::dds::Publisher* publisher(Channel c) const { return c == Channel::kData ? publisher_ : control_publisher_; }
  eprosima::fastdds::dds::Subscriber* subscriber(Channel c) const {
    return c == Channel::kData ? subscriber_ : control_subscriber_;
  }
  const std::string& name() const { return name_; }

  // Registers the type on first use and returns the (shared) topic.
  eprosima::fastdds::dds::Topic* topic(const std::string& name, eprosima::fastdds::dds::TypeSupport type);

 private:
  std::string name_;
  eprosima::fastdds::dds::DomainParticipant* participant_ = nullptr;
  eprosima::fastdds::dds::Publisher* publisher_ = nullptr;
  eprosima::fastdds::dds::Subscriber* subscriber_ = nullptr;
  eprosima::fastdds::dds::Publisher* control_publisher_ = nullptr;
  eprosima::fastdds::dds::Subscriber* control_subscriber_ = nullptr;
  std::mutex mu_;
  std::map<std::string, eprosima::fastdds::dds::Topic*> topics_;
};

// The DataWriter::write calls in progress in this process, for a watchdog.
// A write returns within the profile's max_blocking_time (5 s); one that has
// not after a minute is stuck for good (Fast DDS 2.9.1 can deadlock a writer
// whose reliable reader leaves while it resends, docs/recording.md), and the
// node's heartbeats would go on saying it runs. Lock-free: a write claims one
// of kSlots slots with its start time (an untracked write when all are taken).
class WriteWatch {
 public:
  static constexpr int kSlots = 64;
  class Scope {
   public:
    Scope();
    ~Scope();
    Scope(const Scope&) = delete;
    Scope& operator=(const Scope&) = delete;

   private:
    int slot_ = -1;
  };
  // Nanoseconds the oldest write still in progress has run at `now_ns`; 0 when none.
  static std::uint64_t oldest_age_ns(std::uint64_t now_ns);
};

template <typename T, typename PubSubType>
class Writer {
 public:
  // `min_history_depth` raises the profile's KEEP_LAST depth to at least that
  // many samples per instance (the weights topic keeps as many versions as the
  // policy lag needs, schedule.hpp).
  Writer(Participant& p, Channel channel, const std::string& topic, const std::string& profile, int min_history_depth = 0)
      : p_(p), channel_(channel) {
    auto* t = p.topic(topic, eprosima::fastdds::dds::TypeSupport(new PubSubType()));
    auto* pub = p.publisher(channel);
    eprosima::fastdds::dds::DataWriterQos qos;
    if (min_history_depth > 0 && pub->get_datawriter_qos_from_profile(profile, qos) == ReturnCode_t::RETCODE_OK &&
        qos.history().depth < min_history_depth) {
      qos.history().depth = min_history_depth;
      writer_ = pub->create_datawriter(t, qos);
    } else {
      writer_ = pub->create_datawriter_with_profile(t, profile);
    }
    if (writer_ == nullptr) throw TransportError(p.name() + ": cannot create writer on " + topic + " with profile " + profile);
  }
  ~Writer() {
    if (writer_ != nullptr) p_.publisher(channel_)->delete_datawriter(writer_);
  }
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  bool write(T& sample) {
    WriteWatch::Scope watch;
    return writer_->write(&sample);
  }
  int matched() const {
    eprosima::fastdds::dds::PublicationMatchedStatus s;
    writer_->get_publication_matched_status(s);
    return s.current_count;
  }
  eprosima::fastdds::dds::DataWriter* get() const { return writer_; }

 private:
  Participant& p_;
  Channel channel_;
  eprosima::fastdds::dds::DataWriter* writer_ = nullptr;
};

// Calls on_sample(sample, info) for every valid sample taken.
template <typename T, typename PubSubType>
class Reader : public eprosima::fastdds::dds::DataReaderListener {
 public:
  using Callback = std::function<void(T& sample, const eprosima::fastdds::dds::SampleInfo& info)>;

  // `min_history_depth` as Writer's.
  Reader(Participant& p, Channel channel, const std::string& topic, const std::string& profile, Callback on_sample,
         int min_history_depth = 0)
      : p_(p), channel_(channel), on_sample_(std::move(on_sample)) {
    auto* t = p.topic(topic, eprosima::fastdds::dds::TypeSupport(new PubSubType()));
    auto* sub = p.subscriber(channel);
    eprosima::fastdds::dds::DataReaderQos qos;
    if (min_history_depth > 0 && sub->get_datareader_qos_from_profile(profile, qos) == ReturnCode_t::RETCODE_OK &&
        qos.history().depth < min_history_depth) {
      qos.history().depth = min_history_depth;
      reader_ = sub->create_datareader(t, qos, this);
    } else {
      reader_ = sub->create_datareader_with_profile(t, profile, this);
    }
    if (reader_ == nullptr) throw TransportError(p.name() + ": cannot create reader on " + topic + " with profile " + profile);
  }
  ~Reader() override {
    if (reader_ != nullptr) {
      reader_->set_listener(nullptr);
      p_.subscriber(channel_)->delete_datareader(reader_);
    }
  }
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;

  int matched() const {
    eprosima::fastdds::dds::SubscriptionMatchedStatus s;
    reader_->get_subscription_matched_status(s);
    return s.current_count;
  }
  std::uint64_t callback_errors() const { return errors_.load(); }

  void on_data_available(eprosima::fastdds::dds::DataReader* reader) override {
    eprosima::fastdds::dds::SampleInfo info;
    for (;;) {
      // A malformed payload makes the generated deserialiser throw (fastcdr's
      // BadParamException) inside take_next_sample: count it and go on.
      try {
        if (reader->take_next_sample(&sample_, &info) != ReturnCode_t::RETCODE_OK) break;
        if (!info.valid_data) continue;
        on_sample_(sample_, info);
      } catch (...) {
        errors_.fetch_add(1);
      }
    }
  }

 private:
  Participant& p_;
  Channel channel_;
  Callback on_sample_;
  eprosima::fastdds::dds::DataReader* reader_ = nullptr;
  T sample_;
  std::atomic<std::uint64_t> errors_{0};
};

// Multi-producer queue that a node's main loop blocks on.
template <typename T>
class BlockingQueue {
 public:
  void push(T v) {
    {
      std::lock_guard<std::mutex> lock(mu_);
      q_.push_back(std::move(v));
    }
    cv_.notify_one();
  }
  // Waits up to `timeout`; empty optional on timeout.
  std::optional<T> pop(std::chrono::nanoseconds timeout) {
    std::unique_lock<std::mutex> lock(mu_);
    if (!cv_.wait_for(lock, timeout, [this] { return !q_.empty(); })) return std::nullopt;
    T v = std::move(q_.front());
    q_.pop_front();
    return v;
  }
  // Does not wait; empty optional (after yielding the core) when empty.
  std::optional<T> try_pop() {
    {
      std::lock_guard<std::mutex> lock(mu_);
      if (!q_.empty()) {
        T v = std::move(q_.front());
        q_.pop_front();
        return v;
      }
    }
    std::this_thread::yield();
    return std::nullopt;
  }
  // Moves everything queued into `out` (which it replaces), waiting up to
  // `timeout` for the first.
  void pop_all(std::deque<T>& out, std::chrono::nanoseconds timeout) {
    std::unique_lock<std::mutex> lock(mu_);
    cv_.wait_for(lock, timeout, [this] { return !q_.empty(); });
    out.clear();
    out.swap(q_);
  }
  std::size_t size() const {
    std::lock_guard<std::mutex> lock(mu_);
    return q_.size();
  }

 private:
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::deque<T> q_;
};

// SIGINT/SIGTERM set a flag that long loops poll.
void install_shutdown_handlers();
bool shutdown_requested();
void request_shutdown();

// Polls `done` every millisecond until it holds, shutdown is requested or
// the deadline passes. Returns done().
bool wait_until(const std::function<bool()>& done, std::chrono::milliseconds timeout);

// Peak resident set size of this process, kB (from /proc/self/status).
std::uint64_t peak_rss_kb();

// Adds `increment` to the niceness of every thread of this process (up to
// 19); threads started later inherit it from the thread that starts them.
// Returns the number of threads changed.
int lower_priority(int increment);

}  // namespace airs::dds
