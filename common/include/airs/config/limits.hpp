// Upper bounds on configuration values: one table, used by the config parsers
// (scenario, launcher, learning, learner, sweep, physics) and by the sample validators
// (common/src/validate.cpp), so that whatever a launch file may say is a
// sample every receiver accepts, fits an int where the code keeps it in one,
// and allocates what this kind of machine has (a few GB, not terabytes).
//
// Each bound is far above every value the paper or our experiments use (in
// brackets), so it only stops typos and hostile input.
#pragma once

#include <cstdint>

namespace airs::config::limits {

// ---- tasks and radio: what the validators check on every sample -----------
// Workload of one UE in one short interval, bits [paper: 4e4].
inline constexpr double kMaxWorkloadBits = 1e12;
// A rate in bit/s (StepOutcome / ShortState prev_rate_bps).
inline constexpr double kMaxRateBps = 1e15;
// Bandwidth, Hz [2e6]: B log2(1 + SINR) stays below kMaxRateBps for every
// finite SINR (log2 of a double is below 1024).
inline constexpr double kMaxBandwidthHz = kMaxRateBps / 1024.0;

// ---- sizes: int-safe, and every channel matrix below 2^20 complex entries --
inline constexpr int kMaxUes = 256;              // K [3..15]
inline constexpr int kMaxApAntennas = 1024;      // M [12]
inline constexpr int kMaxAirsElements = 65536;   // N_A [16..1024]
inline constexpr int kMaxDirsElements = 1 << 20; // N_D [512..2048]
// Entries of one channel matrix (H_DS N_D x M, H_AS N_A x M, ...) [24576]:
// 16 MB of complex doubles, a state sample of at most 8 MB of floats.
inline constexpr std::int64_t kMaxChannelEntries = std::int64_t{1} << 20;
// AIRS grid positions (the DQN's actions) [847].
inline constexpr std::int64_t kMaxGridPoints = 100000;

// ---- the clock and the run --------------------------------------------------
inline constexpr int kMaxShortPerLong = 10000;            // J [10]
inline constexpr int kMaxLongPerEpisode = 10000;          // I [10]
inline constexpr std::int64_t kMaxStepsPerEpisode = 1000000;  // I x J [100]
inline constexpr int kMaxEpisodes = 1000000;              // per actor [600]
inline constexpr int kMaxActors = 256;                    // [4]

// ---- learning -----------------------------------------------------------------
// Capacity of any replay buffer, transitions [10 000], and the bytes of the
// float states one may hold (the VAE's pre-training store) [150 MB].
inline constexpr int kMaxReplayCapacity = 10000000;
inline constexpr double kMaxReplayBytes = 4.0 * 1024 * 1024 * 1024;

// ---- the physics figures (physics:, airs_physics) ----------------------------
// Monte-Carlo realisations per point [1000; calibration 400].
inline constexpr int kMaxRealisations = 100000;
// Entries of one list of figure points (powers, array sizes, blockages) [11].
inline constexpr int kMaxFigurePoints = 64;
// Channel entries N x (M + K) summed over the scenarios one figure builds
// [122 000]: 256 MB of complex doubles.
inline constexpr std::int64_t kMaxFigureChannelEntries = std::int64_t{1} << 24;
// One figure's realisations x points matrix of doubles, bytes [0.4 MB].
inline constexpr double kMaxMonteCarloBytes = 512.0 * 1024 * 1024;

}  // namespace airs::config::limits
