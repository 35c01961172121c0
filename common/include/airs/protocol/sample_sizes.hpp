// The sizes a run's samples carry (DESIGN §2.1: "sizes match the configured
// K/M/N_A"), as plain integers. The simulator states them
// (env::sample_sizes(const ScenarioConfig&), airs/env/config.hpp) and every
// receiver checks samples against them (dds::expected_for, airs/dds/node.hpp),
// so that the DDS library and the tools that only carry samples (recorder,
// monitor, dds_ping) need neither the simulator nor Eigen. Plain value, no
// dependencies.
#pragma once

#include <cstdint>

namespace airs::protocol {

struct SampleSizes {
  std::uint32_t num_ues = 0;          // K
  std::uint32_t ap_antennas = 0;      // M
  std::uint32_t airs_elements = 0;    // N_A; 0: no AIRS
  std::int32_t grid_size = 0;         // AIRS grid positions (the long action's index range)
  std::int32_t short_per_long = 1;    // J
  std::int32_t long_per_episode = 1;  // I

  bool operator==(const SampleSizes& o) const {
    return num_ues == o.num_ues && ap_antennas == o.ap_antennas && airs_elements == o.airs_elements &&
           grid_size == o.grid_size && short_per_long == o.short_per_long && long_per_episode == o.long_per_episode;
  }
  bool operator!=(const SampleSizes& o) const { return !(*this == o); }
};

}  // namespace airs::protocol
