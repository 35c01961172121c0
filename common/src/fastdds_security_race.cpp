// A fix, from outside, for a data race of Fast DDS 2.9.1's DDS-Security that
// leaves a secured participant unauthenticated with a peer for good.
//
// SecurityManager::match_builtin_endpoints (on discovering a secured
// participant) and match_builtin_key_exchange_endpoints (once it is
// authenticated) fill one member ParticipantProxyData per endpoint kind and
// hand it to matched_writer_add / matched_reader_add, with no lock. They run
// on the receive thread that delivered the peer's announcement or handshake,
// and a participant has several (shared memory and UDP, unicast and
// multicast): two peers discovered at once can make one thread register the
// other's peer, so one peer is matched twice ("Attempting to add existing
// reader, updating information") and the other never. The handshake with
// that one has nowhere to go and is never retried: the run's start-up stalls
// with a node unmatched. Fast DDS 2.9.2 takes the proxies from a pool on each
// call (eProsima/Fast-DDS#3373); Debian 12 ships 2.9.1.
//
// Both functions are exported by libfastrtps and every call to them goes
// through its PLT, so definitions of the same symbols here take their place
// (ELF symbol interposition: the executable comes first in the lookup). Each
// takes a process-wide mutex of its own and calls Fast DDS's function, found
// with dlsym(RTLD_NEXT): calls of one function no longer overlap, nothing
// else changes. One mutex for both deadlocks: the key-exchange matching runs
// on the stateless reader's listener, which holds that reader's lock, while
// the other function takes that lock in matched_writer_add. The two share no
// data, so each guards its own. In case of a lock order not foreseen here, a
// call that has waited kWaitMs goes on without the mutex (as 2.9.1 would) and
// is counted. With a Fast DDS that has no such functions the library never
// calls these.
#include <dlfcn.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <mutex>

#include "airs/dds/runtime.hpp"

namespace airs::dds {

namespace {

using MatchFn = void (*)(void* security_manager, const void* participant_data);

constexpr auto kWaitMs = std::chrono::milliseconds(200);

std::atomic<std::uint64_t> g_calls{0}, g_overlaps{0}, g_unserialised{0};

MatchFn original(const char* symbol) {
  const auto fn = reinterpret_cast<MatchFn>(::dlsym(RTLD_NEXT, symbol));
  if (fn == nullptr) {
    std::fprintf(stderr, "airs: Fast DDS calls %s but it cannot be found (%s)\n", symbol, ::dlerror());
    std::abort();
  }
  return fn;
}

void serialised(std::timed_mutex& mu, MatchFn fn, void* self, const void* data) {
  g_calls.fetch_add(1);
  std::unique_lock<std::timed_mutex> lock(mu, std::try_to_lock);
  if (!lock.owns_lock()) {
    // Another receive thread is in the same function right now: without the
    // lock this is the race.
    g_overlaps.fetch_add(1);
    if (!lock.try_lock_for(kWaitMs)) g_unserialised.fetch_add(1);
  }
  fn(self, data);
}

#define AIRS_MATCH_BUILTIN "_ZN8eprosima8fastrtps4rtps8security15SecurityManager23match_builtin_endpointsERKNS1_20ParticipantProxyDataE"
#define AIRS_MATCH_KEY_EXCHANGE \
  "_ZN8eprosima8fastrtps4rtps8security15SecurityManager36match_builtin_key_exchange_endpointsERKNS1_20ParticipantProxyDataE"

}  // namespace

SecurityMatchCounts security_match_counts() { return {g_calls.load(), g_overlaps.load(), g_unserialised.load()}; }

}  // namespace airs::dds

// SecurityManager::match_builtin_endpoints(const ParticipantProxyData&) and
// SecurityManager::match_builtin_key_exchange_endpoints(const ParticipantProxyData&):
// non-virtual member functions, so `this` is the first argument.
extern "C" void airs_match_builtin_endpoints(void* self, const void* data) __asm__(AIRS_MATCH_BUILTIN);
extern "C" void airs_match_key_exchange_endpoints(void* self, const void* data) __asm__(AIRS_MATCH_KEY_EXCHANGE);

extern "C" void airs_match_builtin_endpoints(void* self, const void* data) {
  static const airs::dds::MatchFn fn = airs::dds::original(AIRS_MATCH_BUILTIN);
  static std::timed_mutex mu;
  airs::dds::serialised(mu, fn, self, data);
}

extern "C" void airs_match_key_exchange_endpoints(void* self, const void* data) {
  static const airs::dds::MatchFn fn = airs::dds::original(AIRS_MATCH_KEY_EXCHANGE);
  static std::timed_mutex mu;
  airs::dds::serialised(mu, fn, self, data);
}
