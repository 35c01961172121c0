// Packet loss for the UDP path of Fast DDS 2.9, for tests (tc netem is not
// available on the test hosts). Loaded with LD_PRELOAD into the service's
// nodes, it takes the place of DomainParticipantFactory::
// create_participant_with_profile and of create_participant from a QoS (what
// a node started by the launcher with a participant id uses): the participant
// QoS is what it was, and every UDPv4 transport of it is replaced by Fast
// DDS's test_UDPv4Transport with the same interface whitelist and buffer
// sizes, whose filter drops each outgoing RTPS datagram (data, heartbeats,
// acknacks, gaps, discovery: indiscriminate) with probability
// AIRS_TEST_UDP_DROP_PERCENT / 100 (a per-process xorshift stream).
//
// With AIRS_TEST_UDP_DROP_LOG set, each process appends one line at exit:
//   <pid> participants <n> sent <datagrams> dropped <datagrams> non_udp <transports kept>
// so a test can prove that the loss happened and that nothing bypassed UDP.
// Without AIRS_TEST_UDP_DROP_PERCENT the factory behaves as Fast DDS's own.
#include <dlfcn.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <mutex>
#include <string>

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/test_UDPv4TransportDescriptor.h>

namespace {

namespace fdds = eprosima::fastdds::dds;
namespace frtps = eprosima::fastdds::rtps;

std::atomic<std::uint64_t> g_sent{0}, g_dropped{0}, g_participants{0}, g_non_udp{0};
std::mutex g_rng_mu;
std::uint64_t g_rng = 0;

bool drop_one(unsigned percent) {
  std::lock_guard<std::mutex> lock(g_rng_mu);
  if (g_rng == 0) g_rng = 0x9E3779B97F4A7C15ull ^ (static_cast<std::uint64_t>(::getpid()) << 17);
  g_rng ^= g_rng << 13;
  g_rng ^= g_rng >> 7;
  g_rng ^= g_rng << 17;
  return g_rng % 100 < percent;
}

void write_log() {
  const char* path = std::getenv("AIRS_TEST_UDP_DROP_LOG");
  if (path == nullptr || *path == '\0' || g_participants.load() == 0) return;
  if (FILE* f = std::fopen(path, "a")) {
    std::fprintf(f, "%d participants %llu sent %llu dropped %llu non_udp %llu\n", static_cast<int>(::getpid()),
                 static_cast<unsigned long long>(g_participants.load()), static_cast<unsigned long long>(g_sent.load()),
                 static_cast<unsigned long long>(g_dropped.load()), static_cast<unsigned long long>(g_non_udp.load()));
    std::fclose(f);
  }
}

// Swaps the UDPv4 transports of `qos` for lossy ones; false if there is none.
bool make_lossy(fdds::DomainParticipantQos& qos, unsigned percent) {
  bool any = false;
  for (auto& t : qos.transport().user_transports) {
    auto udp = std::dynamic_pointer_cast<frtps::UDPv4TransportDescriptor>(t);
    if (!udp) {
      g_non_udp.fetch_add(1);
      continue;
    }
    auto lossy = std::make_shared<frtps::test_UDPv4TransportDescriptor>();
    lossy->interfaceWhiteList = udp->interfaceWhiteList;
    lossy->sendBufferSize = udp->sendBufferSize;
    lossy->receiveBufferSize = udp->receiveBufferSize;
    lossy->maxMessageSize = udp->maxMessageSize;
    lossy->maxInitialPeersRange = udp->maxInitialPeersRange;
    lossy->TTL = udp->TTL;
    lossy->messages_filter_ = [percent](eprosima::fastrtps::rtps::CDRMessage_t&) {
      g_sent.fetch_add(1);
      if (!drop_one(percent)) return false;
      g_dropped.fetch_add(1);
      return true;
    };
    t = lossy;
    any = true;
  }
  if (qos.transport().use_builtin_transports) {
    // The builtin transports (shared memory among them) would bypass the loss.
    g_non_udp.fetch_add(1);
  }
  return any;
}

// Fast DDS's own DomainParticipantFactory::create_participant(DomainId_t, const DomainParticipantQos&, ...).
using CreateFn = fdds::DomainParticipant* (*)(fdds::DomainParticipantFactory*, fdds::DomainId_t,
                                              const fdds::DomainParticipantQos&, fdds::DomainParticipantListener*,
                                              const fdds::StatusMask&);
CreateFn real_create() {
  static const CreateFn fn = reinterpret_cast<CreateFn>(::dlsym(
      RTLD_NEXT,
      "_ZN8eprosima7fastdds3dds24DomainParticipantFactory18create_participantEjRKNS1_20DomainParticipantQosEPNS1_"
      "25DomainParticipantListenerERKNS1_10StatusMaskE"));
  if (fn == nullptr) {
    std::fprintf(stderr, "udp_loss_shim: Fast DDS's create_participant not found\n");
    std::abort();
  }
  return fn;
}

fdds::DomainParticipant* create_lossy(fdds::DomainParticipantFactory* factory, fdds::DomainId_t domain_id,
                                      fdds::DomainParticipantQos qos, fdds::DomainParticipantListener* listener,
                                      const fdds::StatusMask& mask, const std::string& what) {
  const char* env = std::getenv("AIRS_TEST_UDP_DROP_PERCENT");
  if (env != nullptr && *env != '\0') {
    const unsigned percent = static_cast<unsigned>(std::strtoul(env, nullptr, 10));
    if (!make_lossy(qos, percent > 100 ? 100 : percent)) {
      std::fprintf(stderr, "udp_loss_shim: %s has no UDPv4 transport to make lossy\n", what.c_str());
      g_non_udp.fetch_add(1);
    }
    if (g_participants.fetch_add(1) == 0) std::atexit(write_log);
  }
  return real_create()(factory, domain_id, qos, listener, mask);
}

}  // namespace

namespace eprosima::fastdds::dds {

DomainParticipant* DomainParticipantFactory::create_participant_with_profile(DomainId_t domain_id,
                                                                              const std::string& profile_name,
                                                                              DomainParticipantListener* listener,
                                                                              const StatusMask& mask) {
  DomainParticipantQos qos;
  if (get_participant_qos_from_profile(profile_name, qos) != ReturnCode_t::RETCODE_OK) return nullptr;
  return create_lossy(this, domain_id, qos, listener, mask, "profile " + profile_name);
}

DomainParticipant* DomainParticipantFactory::create_participant(DomainId_t domain_id, const DomainParticipantQos& qos,
                                                                 DomainParticipantListener* listener,
                                                                 const StatusMask& mask) {
  return create_lossy(this, domain_id, qos, listener, mask, "a participant QoS");
}

}  // namespace eprosima::fastdds::dds
