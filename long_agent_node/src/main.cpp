// long_agent_node: the AIRS placement controller. Answers every LongState of
// its actor with a LongAction (a grid index) chosen by the configured policy.
//
//   long_agent_node --config launch/local.yaml --actor 0
#include <cstdio>
#include <fstream>

#include <CLI/CLI.hpp>
#include <yaml-cpp/yaml.h>

#include "airs/agent/long_policy.hpp"
#include "airs/dds/node.hpp"
#include "airs/dds/validate.hpp"
#include "airs/env/config.hpp"
#include "airs/env/yaml_reader.hpp"

namespace {

using airs::dds::Channel;

int run(const airs::dds::NodeCli& cli) {
  auto log = airs::dds::make_logger("long_agent_" + std::to_string(cli.actor), cli.run_dir);
  airs::env::ScenarioConfig sc_cfg = airs::env::load_scenario_file(cli.config, airs::dds::kLaunchSections);
  sc_cfg.seed += 1000003ULL * cli.actor;
  const airs::env::Scenario sc(sc_cfg);
  auto policy = airs::agent::make_long_policy(
      airs::agent::parse_long_policy_config(YAML::LoadFile(cli.config)["long_agent_node"], sc_cfg.seed), sc);
  const int k_ues = sc.num_ues(), m = sc.ap_antennas();

  const airs::dds::Expected expect = airs::dds::expected_for(sc, cli.run_id);

  airs::dds::NodeCounters counters;
  auto part = airs::dds::make_participant(cli, "long_agent_" + std::to_string(cli.actor), airs::dds::partition_of(cli.actor));
  airs::dds::HeartbeatPublisher heartbeat(*part, "long_agent_node", cli.run_id, cli.actor, counters);
  airs::dds::RunControlListener control(*part, cli.run_id, "long_agent_node");
  airs::dds::Writer<airs::msg::LongAction, airs::msg::LongActionPubSubType> w_action(
      *part, Channel::kData, airs::dds::kLongActionTopic, airs::dds::kReliableProfile);
  airs::dds::RejectCounter rejects;
  airs::dds::SeqTracker fresh;
  std::uint64_t seq = 0;
  airs::agent::LongObservation obs;
  airs::msg::LongAction a;

  airs::dds::Reader<airs::msg::LongState, airs::msg::LongStatePubSubType> r_state(
      *part, Channel::kData, airs::dds::kLongStateTopic, airs::dds::kReliableProfile,
      [&](airs::msg::LongState& s, const eprosima::fastdds::dds::SampleInfo&) {
        if (s.header().actor_id() != cli.actor && s.header().run_id() == cli.run_id) return;
        if (!airs::dds::admit(s, expect, &fresh, rejects, counters, airs::dds::kLongStateTopic, log.get())) return;
        const auto& h = s.header();
        obs.episode = h.episode();
        obs.long_index = h.long_index();
        obs.long_step = static_cast<std::uint64_t>(h.episode()) * sc.config().long_per_episode + h.long_index();
        obs.airs_position = {s.airs_position_m()[0], s.airs_position_m()[1], s.airs_position_m()[2]};
        obs.airs_grid_index = s.airs_grid_index();
        obs.g_last.resize(m, k_ues);
        for (Eigen::Index i = 0; i < obs.g_last.size(); ++i) {
          obs.g_last.data()[i] = {s.g_last()[static_cast<std::size_t>(2 * i)], s.g_last()[static_cast<std::size_t>(2 * i + 1)]};
        }
        obs.last_long_reward = s.last_long_reward();
        a.header(airs::dds::make_header(cli.run_id, cli.actor, h.episode(), h.long_index(), 0, ++seq));
        a.state_seq(h.seq());
        a.airs_grid_index(policy->act(obs));
        a.policy_version(policy->version());
        w_action.write(a);
        counters.published.fetch_add(1);
        if (counters.state.load() == airs::dds::kReady) counters.state.store(airs::dds::kRunning);
      });

  log->info("actor {}: placement policy {}, waiting for the environment", cli.actor, policy->name());
  airs::dds::serve_until_stopped(counters, control, [&] {
    return r_state.matched() >= 1 && w_action.matched() >= 1 && (!cli.wait_start || control.matched() >= 1);
  });
  if (!cli.run_dir.empty()) {
    airs::dds::write_summary(cli.run_dir + "/long_agent_" + std::to_string(cli.actor) + "_summary.yaml",
                             {{"actor", std::to_string(cli.actor)}, {"published", std::to_string(seq)},
                              {"received", std::to_string(counters.received.load())}},
                             rejects);
  }
  log->info("actor {}: {} placements, {} samples rejected, peak RSS {} kB", cli.actor, seq, rejects.total(),
            airs::dds::peak_rss_kb());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"long_agent_node: the AIRS placement controller (a grid position every long interval)"};
  airs::dds::NodeCli cli;
  airs::dds::add_node_options(app, cli);
  return airs::dds::node_main(app, argc, argv, "long_agent_node", [&] { return run(cli); });
}
