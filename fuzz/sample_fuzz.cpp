// libFuzzer target: one contract type (AIRS_FUZZ_TYPE, set by CMake), decoded
// from the input as CDR and run through its validator. A validator must
// never crash or throw, whatever the sample; an accepted sample must survive
// a serialise/deserialise round trip and be accepted again.
#include <cstdlib>

#include "airs_mec.h"
#include "airs_mecPubSubTypes.h"
#include "fuzz_common.hpp"

#ifndef AIRS_FUZZ_TYPE
#error "AIRS_FUZZ_TYPE must name a type of airs_mec.idl"
#endif
#define AIRS_CAT2(a, b) a##b
#define AIRS_CAT(a, b) AIRS_CAT2(a, b)

namespace {

using Sample = airs::msg::AIRS_FUZZ_TYPE;
using SampleType = airs::msg::AIRS_CAT(AIRS_FUZZ_TYPE, PubSubType);

// RunControl and Heartbeat have no check() of their own: their receivers
// check the header (contract version and run id) and read the rest as is.
template <typename T>
auto verdict(const T& s, const airs::dds::Expected& e, int) -> decltype(airs::dds::check(s, e)) {
  return airs::dds::check(s, e);
}
template <typename T>
airs::dds::Verdict verdict(const T& s, const airs::dds::Expected& e, long) {
  return airs::dds::check_header(s.header(), e);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const airs::dds::Expected e = airs::fuzz::expected();
  Sample s;
  if (!airs::fuzz::decode<Sample, SampleType>(data, size, s)) return 0;
  const airs::dds::Verdict v = verdict(s, e, 0);
  if (!v.ok()) {
    // Every rejection names its kind and says why.
    if (v.kind == airs::dds::Reject::kNone || v.kind == airs::dds::Reject::kCount || v.why.empty()) std::abort();
    return 0;
  }
  static SampleType type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(&s)());
  if (!type.serialize(&s, &payload)) std::abort();
  Sample again;
  if (!type.deserialize(&payload, &again)) std::abort();
  if (!verdict(again, e, 0).ok()) std::abort();
  return 0;
}
