// launcher.wait_for_readers: readers that must have matched before a run
// starts, so that a reader which is not a node of the run (a monitor, a
// recorder, an access point's own software, possibly of another DDS vendor)
// does not miss its first samples.
//
//   launcher:
//     wait_for_readers: {airs/step_outcome: 2}
//
// Each entry is a topic that env_node writes and the smallest number of
// readers every env_node's writer of it must have matched (the run's own
// readers included: a learner reads airs/step_outcome), for kReaderSettleS
// without a break: the writer's side of a match can come first by up to one
// period of Fast DDS's endpoint-discovery heartbeats, and a volatile reader
// gets only what is written once its own side has matched too. env_node
// reports "ready" only then, so the launcher holds RUN_START until it is so; a run
// that does not get there within the start timeouts fails like any other
// start (docs/topics.md). The launcher parses the key strictly before anything
// starts; env_node reads it from the resolved config.yaml. Pure parsing.
#pragma once

#include <array>
#include <map>
#include <string>

#include <yaml-cpp/yaml.h>

namespace airs::config {

// The topics env_node writes (the names of airs/dds/runtime.hpp): the only
// ones a run can wait on. The others are written by a node that does not wait
// (an agent, the learner; the weights are transient-local, so a late reader
// gets the newest anyway) or are periodic (heartbeats).
inline constexpr std::array<const char*, 4> kWaitableTopics = {"airs/short_state", "airs/long_state",
                                                               "airs/step_outcome", "airs/long_outcome"};
inline constexpr int kMaxWaitReaders = 1000;
// How long the counts must hold before env_node is ready, seconds. Measured
// with Cyclone DDS 0.10 (tests/interop): Fast DDS sends a new participant its
// endpoints' first heartbeat before that participant has processed Fast DDS's
// announcement, so the reader learns of the writer at the next heartbeat, 0.8
// to 1.1 s later; without this hold a reader started while the run waited for
// it missed the first 16 and all 60 outcomes of two runs.
inline constexpr double kReaderSettleS = 2.0;

// topic -> the smallest number of matched readers of each env_node's writer of it.
using ReaderMinimums = std::map<std::string, int>;

// Parses the value of `path` (absent: empty). A mapping of waitable topics to
// integers in [1, kMaxWaitReaders]; anything else is a ConfigError naming the
// key path and the value (an unknown topic: path.<topic>).
ReaderMinimums parse_wait_for_readers(const YAML::Node& node, const std::string& path);

// launcher.wait_for_readers of a launch file's root mapping (empty when absent).
ReaderMinimums wait_for_readers_of(const YAML::Node& root);

// The flow mapping `{airs/step_outcome: 2, ...}` for messages and config.yaml.
std::string describe(const ReaderMinimums& minimums);

}  // namespace airs::config
