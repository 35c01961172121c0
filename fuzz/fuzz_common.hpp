// What the fuzz targets share: the scenario every sample is checked against
// (K = 2, M = 4, N_A = 16, the default 11 x 11 x 7 grid, J = 5, I = 4, run 1)
// and decoding a fuzz input as a CDR payload (encapsulation header included).
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <exception>

#include <fastdds/rtps/common/SerializedPayload.h>

#include "airs/dds/validate.hpp"

namespace airs::fuzz {

inline airs::dds::Expected expected() {
  airs::dds::Expected e;
  e.run_id = 1;
  e.num_ues = 2;
  e.ap_antennas = 4;
  e.airs_elements = 16;
  e.grid_size = 11 * 11 * 7;
  e.short_per_long = 5;
  e.long_per_episode = 4;
  return e;
}

// Decodes `data` with the type's generated deserialize. False if it is not
// a sample of the type. The generated code catches only NotEnoughMemory;
// anything else it throws is reported once (it escapes a DDS reader's take)
// and the input is skipped, so that the run goes on to the validators.
template <typename T, typename PubSubType>
bool decode(const std::uint8_t* data, std::size_t size, T& sample) {
  static PubSubType type;
  static bool reported = false;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<std::uint32_t>(size));
  if (size > 0) std::memcpy(payload.data, data, size);
  payload.length = static_cast<std::uint32_t>(size);
  try {
    return type.deserialize(&payload, &sample);
  } catch (const std::exception& ex) {
    if (!reported) {
      reported = true;
      std::fprintf(stderr, "AIRS_FUZZ_DESERIALIZE_THROWS %s: %s (input of %zu bytes:", type.getName(), ex.what(), size);
      for (std::size_t i = 0; i < size && i < 16; ++i) std::fprintf(stderr, " %02x", data[i]);
      std::fprintf(stderr, "%s)\n", size > 16 ? " ..." : "");
    }
    return false;
  }
}

}  // namespace airs::fuzz
