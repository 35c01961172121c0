// env_node serve: the simulator behind the DDS topics (docs/topics.md).
#pragma once

#include <string>

#include "airs/dds/node.hpp"

namespace airs::env_node {

struct ServeOptions {
  dds::NodeCli cli;
  int episodes = -1;  // overrides env_node.episodes when >= 0
  int start_episode = 0;  // resume: run episodes start_episode .. episodes-1
  std::uint64_t seed = 0;
  bool seed_set = false;
};

int run_serve(const ServeOptions& o);

}  // namespace airs::env_node
