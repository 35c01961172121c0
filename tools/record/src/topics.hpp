// The contract's topics as the operations tools (airs_record, airs_replay,
// airs_monitor) see them: name, C++ type, QoS profile and channel of each
// (docs/topics.md), dispatch() to run generic code with a topic's C++ type,
// payload (de)serialisation through the generated PubSubTypes, and the
// command-line options and participant every tool shares.
//
// dispatch() and the serialisation helpers are pure functions; each
// PubSubType object passed in must be used from one thread at a time.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <fastdds/rtps/common/SerializedPayload.h>

#include "airs/dds/runtime.hpp"
#include "airs/config/error.hpp"
#include "airs_mec.h"
#include "airs_mecPubSubTypes.h"

namespace airs::ops {

struct TopicSpec {
  const char* name;     // e.g. "airs/step_outcome"
  const char* profile;  // QoS profile in dds_profiles.xml
  dds::Channel channel; // kData: partition actor_<id>; kControl: default partition
  bool reliable;        // profile is RELIABLE
};

// Every topic of the contract, in docs/topics.md order.
const std::vector<TopicSpec>& contract_topics();
// By full name ("airs/step_outcome") or short name ("step_outcome"); nullptr if unknown.
const TopicSpec* find_topic(const std::string& name);
// The named topics (every topic when `names` is empty), in contract order.
// Throws config::ConfigError naming an unknown topic.
std::vector<const TopicSpec*> select_topics(const std::vector<std::string>& names, const char* option);

template <typename T, typename P>
struct TypeTag {
  using Sample = T;
  using PubSub = P;
};

// Calls f(TypeTag<Sample, PubSubType>{}) for the topic's type; f's result is returned.
template <typename F>
decltype(auto) dispatch(const std::string& topic, F&& f) {
  namespace m = airs::msg;
  const std::string t = topic;
  if (t == dds::kShortStateTopic) return f(TypeTag<m::ShortState, m::ShortStatePubSubType>{});
  if (t == dds::kShortActionTopic) return f(TypeTag<m::ShortAction, m::ShortActionPubSubType>{});
  if (t == dds::kStepOutcomeTopic) return f(TypeTag<m::StepOutcome, m::StepOutcomePubSubType>{});
  if (t == dds::kLongStateTopic) return f(TypeTag<m::LongState, m::LongStatePubSubType>{});
  if (t == dds::kLongActionTopic) return f(TypeTag<m::LongAction, m::LongActionPubSubType>{});
  if (t == dds::kLongOutcomeTopic) return f(TypeTag<m::LongOutcome, m::LongOutcomePubSubType>{});
  if (t == dds::kPolicyWeightsTopic) return f(TypeTag<m::PolicyWeights, m::PolicyWeightsPubSubType>{});
  if (t == dds::kRunControlTopic) return f(TypeTag<m::RunControl, m::RunControlPubSubType>{});
  if (t == dds::kHeartbeatTopic) return f(TypeTag<m::Heartbeat, m::HeartbeatPubSubType>{});
  throw config::ConfigError("unknown topic " + topic);
}

// The sample's serialized payload (encapsulation header + CDR), exactly the
// bytes a DataWriter of this type puts on the wire. False if it does not fit.
template <typename P, typename T>
bool serialize(P& type, T& sample, std::vector<std::uint8_t>& out) {
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(&sample)());
  if (!type.serialize(&sample, &payload)) return false;
  out.assign(payload.data, payload.data + payload.length);
  return true;
}

// Decodes a serialized payload into `sample`. False if it is malformed.
template <typename P, typename T>
bool deserialize(P& type, const std::vector<std::uint8_t>& bytes, T& sample) {
  if (bytes.size() < 4) return false;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<std::uint32_t>(bytes.size()));
  std::copy(bytes.begin(), bytes.end(), payload.data);
  payload.length = static_cast<std::uint32_t>(bytes.size());
  try {
    return type.deserialize(&payload, &sample);
  } catch (...) {
    return false;
  }
}

// The SampleHeader every contract sample starts with, from the first bytes of
// its payload (at least 4 + 48); empty if they do not decode.
std::optional<msg::SampleHeader> read_header(const std::uint8_t* data, std::size_t size);

// Options every tool shares.
struct ToolCli {
  int domain = 0;
  std::string profiles;     // Fast DDS XML; default: next to --config, else launch/dds_profiles.xml
  std::string config;       // a launch YAML (only to find dds_profiles.xml beside it)
  std::string participant_profile = "airs_participant";
};
void add_tool_options(CLI::App& app, ToolCli& cli);
// The XML profiles file the options name; throws config::ConfigError if none is found.
std::string profiles_file(const ToolCli& cli);
// A participant with its data channel in `data_partition`.
std::unique_ptr<dds::Participant> make_tool_participant(const ToolCli& cli, const std::string& name,
                                                        const std::string& data_partition);

}  // namespace airs::ops
