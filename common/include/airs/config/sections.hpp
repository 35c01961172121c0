// The top-level sections of a launch file besides `scenario:` (and
// `scenario_from:`): the physics experiments, the learning section and one
// per node or tool. Every program that reads a launch file accepts these
// (env::load_scenario_file's allowed sections; dds::kLaunchSections).
// Header-only, so that the DDS library needs no configuration library for it.
#pragma once

#include <string>
#include <vector>

namespace airs::config {

inline const std::vector<std::string> kLaunchFileSections = {"physics",         "learning", "env_node", "short_agent_node",
                                                             "long_agent_node", "learner",  "launcher"};

}  // namespace airs::config
