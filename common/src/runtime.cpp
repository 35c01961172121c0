#include "airs/dds/runtime.hpp"

#include <sys/resource.h>

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/dds/log/Log.hpp>
#include <fastdds/dds/publisher/qos/PublisherQos.hpp>
#include <fastdds/dds/subscriber/qos/SubscriberQos.hpp>

namespace airs::dds {

namespace fdds = eprosima::fastdds::dds;

std::uint64_t now_ns() {
  return static_cast<std::uint64_t>(
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch()).count());
}

namespace {
std::mutex g_profiles_mu;
std::string g_loaded_profiles;

int participant_id_of(const ParticipantOptions& options) {
  if (options.participant_id >= 0) return options.participant_id;
  const char* env = std::getenv(kParticipantIdEnv);
  if (env == nullptr || *env == '\0') return -1;
  char* end = nullptr;
  const long id = std::strtol(env, &end, 10);
  if (*end != '\0' || id < 0 || id > kMaxParticipantId) {
    throw TransportError(std::string(kParticipantIdEnv) + "=" + env + ": not a participant id in [0, " +
                         std::to_string(kMaxParticipantId) + "]");
  }
  return static_cast<int>(id);
}

// AIRS_FASTDDS_LOG=error|warning|info: Fast DDS's own log verbosity (its
// default, error, hides why a transport port was dropped or a peer unmatched).
void apply_fastdds_log_level() {
  const char* env = std::getenv(kFastddsLogEnv);
  if (env == nullptr || *env == '\0') return;
  const std::string level = env;
  if (level == "error") {
    fdds::Log::SetVerbosity(fdds::Log::Error);
  } else if (level == "warning") {
    fdds::Log::SetVerbosity(fdds::Log::Warning);
  } else if (level == "info") {
    fdds::Log::SetVerbosity(fdds::Log::Info);
  } else {
    throw TransportError(std::string(kFastddsLogEnv) + "=" + level + ": not one of error, warning, info");
  }
}

}  // namespace

namespace {
std::atomic<std::uint64_t> g_write_since_ns[WriteWatch::kSlots];  // 0: free
}  // namespace

WriteWatch::Scope::Scope() {
  const std::uint64_t t = std::max<std::uint64_t>(now_ns(), 1);
  for (int i = 0; i < kSlots; ++i) {
    std::uint64_t free = 0;
    if (g_write_since_ns[i].compare_exchange_strong(free, t, std::memory_order_relaxed)) {
      slot_ = i;
      return;
    }
  }
}

WriteWatch::Scope::~Scope() {
  if (slot_ >= 0) g_write_since_ns[slot_].store(0, std::memory_order_relaxed);
}

std::uint64_t WriteWatch::oldest_age_ns(std::uint64_t now) {
  std::uint64_t age = 0;
  for (const auto& slot : g_write_since_ns) {
    const std::uint64_t t = slot.load(std::memory_order_relaxed);
    if (t != 0 && now > t) age = std::max(age, now - t);
  }
  return age;
}

Participant::Participant(const ParticipantOptions& options) : name_(options.name) {
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  if (!options.profiles_file.empty()) {
    std::lock_guard<std::mutex> lock(g_profiles_mu);
    if (g_loaded_profiles != options.profiles_file) {
      if (factory->load_XML_profiles_file(options.profiles_file) != ReturnCode_t::RETCODE_OK) {
        throw TransportError(name_ + ": cannot load DDS profiles from " + options.profiles_file);
      }
      g_loaded_profiles = options.profiles_file;
    }
  }
  apply_fastdds_log_level();
  // Created from the profile: a hand-built DomainParticipantQos would ignore the XML.
  const int id = participant_id_of(options);
  if (id < 0) {
    participant_ = factory->create_participant_with_profile(options.domain_id, options.participant_profile);
  } else {
    // The same QoS as create_participant_with_profile builds, with our id.
    fdds::DomainParticipantQos qos;
    if (factory->get_participant_qos_from_profile(options.participant_profile, qos) == ReturnCode_t::RETCODE_OK) {
      qos.wire_protocol().participant_id = id;
      participant_ = factory->create_participant(options.domain_id, qos);
    }
  }
  if (participant_ == nullptr) {
    throw TransportError(name_ + ": cannot create participant on domain " + std::to_string(options.domain_id) +
                         " with profile " + options.participant_profile +
                         (id >= 0 ? " and participant id " + std::to_string(id) : std::string()));
  }
  fdds::PublisherQos pq = participant_->get_default_publisher_qos();
  fdds::SubscriberQos sq = participant_->get_default_subscriber_qos();
  if (!options.data_partition.empty()) {
    pq.partition().push_back(options.data_partition.c_str());
    sq.partition().push_back(options.data_partition.c_str());
  }
  publisher_ = participant_->create_publisher(pq);
  subscriber_ = participant_->create_subscriber(sq);
  control_publisher_ = participant_->create_publisher(participant_->get_default_publisher_qos());
  control_subscriber_ = participant_->create_subscriber(participant_->get_default_subscriber_qos());
  if (publisher_ == nullptr || subscriber_ == nullptr || control_publisher_ == nullptr || control_subscriber_ == nullptr) {
    throw TransportError(name_ + ": cannot create publishers/subscribers");
  }
}

Participant::~Participant() {
  if (participant_ == nullptr) return;
  participant_->delete_contained_entities();
  fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
  const SecurityMatchCounts m = security_match_counts();
  if (m.overlaps > 0) {
    std::fprintf(stderr,
                 "%s: %llu of %llu DDS-Security endpoint matchings overlapped another and were serialised (%llu went on "
                 "unserialised after a wait)\n",
                 name_.c_str(), static_cast<unsigned long long>(m.overlaps), static_cast<unsigned long long>(m.calls),
                 static_cast<unsigned long long>(m.unserialised));
  }
}

fdds::Topic* Participant::topic(const std::string& name, fdds::TypeSupport type) {
  std::lock_guard<std::mutex> lock(mu_);
  auto it = topics_.find(name);
  if (it != topics_.end()) return it->second;
  if (type.register_type(participant_) != ReturnCode_t::RETCODE_OK) {
    // Already registered under this name by an earlier topic: fine.
    if (participant_->find_type(type.get_type_name()).empty()) {
      throw TransportError(name_ + ": cannot register type " + type.get_type_name());
    }
  }
  fdds::Topic* t = participant_->create_topic(name, type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
  if (t == nullptr) throw TransportError(name_ + ": cannot create topic " + name);
  topics_[name] = t;
  return t;
}

namespace {
std::atomic<bool> g_shutdown{false};
extern "C" void on_signal(int) { g_shutdown.store(true); }
}  // namespace

void install_shutdown_handlers() {
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

bool shutdown_requested() { return g_shutdown.load(); }
void request_shutdown() { g_shutdown.store(true); }

bool wait_until(const std::function<bool()>& done, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!done()) {
    if (shutdown_requested() || std::chrono::steady_clock::now() >= deadline) return done();
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return true;
}

std::uint64_t peak_rss_kb() {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("VmHWM:", 0) == 0) {
      std::istringstream ss(line.substr(6));
      std::uint64_t kb = 0;
      ss >> kb;
      return kb;
    }
  }
  return 0;
}

int lower_priority(int increment) {
  int lowered = 0;
  std::error_code ec;
  for (const auto& task : std::filesystem::directory_iterator("/proc/self/task", ec)) {
    const id_t tid = static_cast<id_t>(std::stoul(task.path().filename().string()));
    errno = 0;
    const int now = ::getpriority(PRIO_PROCESS, tid);
    if (errno != 0) continue;  // the thread has ended
    if (::setpriority(PRIO_PROCESS, tid, std::min(19, now + increment)) == 0) ++lowered;
  }
  return lowered;
}

}  // namespace airs::dds
