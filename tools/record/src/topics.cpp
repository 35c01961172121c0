#include "topics.hpp"

#include <filesystem>

#include <fastcdr/Cdr.h>
#include <fastcdr/FastBuffer.h>

namespace airs::ops {

namespace fs = std::filesystem;

const std::vector<TopicSpec>& contract_topics() {
  static const std::vector<TopicSpec> topics = {
      {dds::kLongStateTopic, dds::kReliableProfile, dds::Channel::kData, true},
      {dds::kLongActionTopic, dds::kReliableProfile, dds::Channel::kData, true},
      {dds::kShortStateTopic, dds::kReliableProfile, dds::Channel::kData, true},
      {dds::kShortActionTopic, dds::kReliableProfile, dds::Channel::kData, true},
      {dds::kStepOutcomeTopic, dds::kReliableProfile, dds::Channel::kData, true},
      {dds::kLongOutcomeTopic, dds::kReliableProfile, dds::Channel::kData, true},
      {dds::kPolicyWeightsTopic, dds::kWeightsProfile, dds::Channel::kControl, true},
      {dds::kRunControlTopic, dds::kReliableProfile, dds::Channel::kControl, true},
      {dds::kHeartbeatTopic, dds::kHeartbeatProfile, dds::Channel::kControl, false},
  };
  return topics;
}

const TopicSpec* find_topic(const std::string& name) {
  for (const TopicSpec& t : contract_topics()) {
    if (name == t.name || "airs/" + name == t.name) return &t;
  }
  return nullptr;
}

std::vector<const TopicSpec*> select_topics(const std::vector<std::string>& names, const char* option) {
  std::vector<const TopicSpec*> out;
  for (const std::string& n : names) {
    if (find_topic(n) == nullptr) {
      std::string known;
      for (const TopicSpec& t : contract_topics()) known += (known.empty() ? "" : ", ") + std::string(t.name);
      throw config::ConfigError(std::string(option) + ": unknown topic '" + n + "' (known: " + known + ")");
    }
  }
  for (const TopicSpec& t : contract_topics()) {
    bool wanted = names.empty();
    for (const std::string& n : names) wanted = wanted || find_topic(n) == &t;
    if (wanted) out.push_back(&t);
  }
  return out;
}

std::optional<msg::SampleHeader> read_header(const std::uint8_t* data, std::size_t size) {
  if (size < 4) return std::nullopt;
  try {
    eprosima::fastcdr::FastBuffer buf(reinterpret_cast<char*>(const_cast<std::uint8_t*>(data)), size);
    eprosima::fastcdr::Cdr cdr(buf, eprosima::fastcdr::Cdr::DEFAULT_ENDIAN, eprosima::fastcdr::Cdr::DDS_CDR);
    cdr.read_encapsulation();
    msg::SampleHeader h;
    h.deserialize(cdr);
    return h;
  } catch (...) {
    return std::nullopt;
  }
}

void add_tool_options(CLI::App& app, ToolCli& cli) {
  app.add_option("--domain", cli.domain, "DDS domain id")->check(CLI::Range(0, 232));
  app.add_option("--profiles", cli.profiles,
                 "Fast DDS XML profiles (default: dds_profiles.xml next to --config, else launch/dds_profiles.xml)");
  app.add_option("--config", cli.config, "A launch YAML; its folder's dds_profiles.xml is used")->check(CLI::ExistingFile);
  app.add_option("--participant-profile", cli.participant_profile, "Participant profile name in the XML");
}

std::string profiles_file(const ToolCli& cli) {
  if (!cli.profiles.empty()) {
    if (!fs::is_regular_file(cli.profiles)) throw config::ConfigError("--profiles: no such file " + cli.profiles);
    return cli.profiles;
  }
  std::vector<fs::path> tried;
  if (!cli.config.empty()) tried.push_back(fs::path(cli.config).parent_path() / "dds_profiles.xml");
  tried.push_back(fs::path("launch") / "dds_profiles.xml");
  for (const fs::path& p : tried) {
    if (fs::is_regular_file(p)) return p.string();
  }
  std::string where;
  for (const fs::path& p : tried) where += (where.empty() ? "" : ", ") + p.string();
  throw config::ConfigError("--profiles: not given and no profiles file at " + where);
}

std::unique_ptr<dds::Participant> make_tool_participant(const ToolCli& cli, const std::string& name,
                                                        const std::string& data_partition) {
  dds::ParticipantOptions o;
  o.domain_id = cli.domain;
  o.profiles_file = profiles_file(cli);
  o.participant_profile = cli.participant_profile;
  o.name = name;
  o.data_partition = data_partition;
  return std::make_unique<dds::Participant>(o);
}

}  // namespace airs::ops
