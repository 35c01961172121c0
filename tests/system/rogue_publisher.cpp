// A rogue participant for the system tests: joins an actor's partition and
// publishes malformed samples on every topic that a node receives (short
// actions to the env, short states to the short agent, step outcomes to the
// learner): wrong sizes, NaN, out-of-range ratios, a foreign run id, a wrong
// contract version and stale answers. Prints how many of each it sent.
//
//   rogue_publisher --domain 7 --run-id 42 --actor 0 --profiles launch/dds_profiles.xml --seconds 5
#include <chrono>
#include <cmath>
#include <cstdio>
#include <thread>

#include <CLI/CLI.hpp>

#include "airs/dds/node.hpp"

namespace {

using airs::dds::Channel;

airs::msg::SampleHeader header(std::uint64_t run_id, std::uint32_t actor, std::uint64_t seq) {
  return airs::dds::make_header(run_id, actor, 0, 0, 0, seq);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"rogue_publisher: injects malformed samples (a test tool)"};
  airs::dds::NodeCli cli;
  double seconds = 5.0;
  int k = 3, m = 12, na = 128;
  app.add_option("--domain", cli.domain)->required();
  cli.run_id = 0;
  app.add_option("--run-id", cli.run_id, "Run id to forge (0: learn it from the run's heartbeats)");
  app.add_option("--actor", cli.actor);
  app.add_option("--profiles", cli.profiles)->required();
  app.add_option("--seconds", seconds, "How long to keep injecting");
  app.add_option("--ues", k);
  app.add_option("--antennas", m);
  app.add_option("--airs-elements", na);
  CLI11_PARSE(app, argc, argv);
  airs::dds::install_shutdown_handlers();

  auto part = airs::dds::make_participant(cli, "rogue", airs::dds::partition_of(cli.actor));
  airs::dds::Writer<airs::msg::ShortAction, airs::msg::ShortActionPubSubType> w_action(
      *part, Channel::kData, airs::dds::kShortActionTopic, airs::dds::kReliableProfile);
  airs::dds::Writer<airs::msg::ShortState, airs::msg::ShortStatePubSubType> w_state(
      *part, Channel::kData, airs::dds::kShortStateTopic, airs::dds::kReliableProfile);
  airs::dds::Writer<airs::msg::StepOutcome, airs::msg::StepOutcomePubSubType> w_outcome(
      *part, Channel::kData, airs::dds::kStepOutcomeTopic, airs::dds::kReliableProfile);
  std::atomic<std::uint64_t> newest_state{0};
  airs::dds::Reader<airs::msg::ShortState, airs::msg::ShortStatePubSubType> r_state(
      *part, Channel::kData, airs::dds::kShortStateTopic, airs::dds::kReliableProfile,
      [&](airs::msg::ShortState& s, const eprosima::fastdds::dds::SampleInfo& info) {
        // The env's states only: this participant's own forged states come back to it too.
        if (info.sample_identity.writer_guid() == w_state.get()->guid()) return;
        if (s.header().run_id() == cli.run_id && s.header().seq() > newest_state.load()) newest_state.store(s.header().seq());
      });

  if (cli.run_id == 0) {
    // An insider: learn the run id from anyone's heartbeat.
    std::atomic<std::uint64_t> heard{0};
    airs::dds::Reader<airs::msg::Heartbeat, airs::msg::HeartbeatPubSubType> r_hb(
        *part, Channel::kControl, airs::dds::kHeartbeatTopic, airs::dds::kHeartbeatProfile,
        [&](airs::msg::Heartbeat& h, const eprosima::fastdds::dds::SampleInfo&) { heard.store(h.header().run_id()); });
    if (!airs::dds::wait_until([&] { return heard.load() != 0; }, std::chrono::seconds(60))) {
      std::fprintf(stderr, "rogue_publisher: heard no heartbeat\n");
      return 1;
    }
    cli.run_id = heard.load();
  }
  std::uint64_t sent[8] = {};
  const char* kinds[8] = {"action_size", "action_nan", "action_range", "action_foreign_run", "action_contract",
                          "action_stale", "state_size", "outcome_nan"};
  std::uint64_t seq = 1000000;
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < end && !airs::dds::shutdown_requested()) {
    airs::msg::ShortAction a;
    auto good_action = [&] {
      a = airs::msg::ShortAction();
      a.header(header(cli.run_id, cli.actor, ++seq));
      a.state_seq(newest_state.load() + 1);  // the env's next state: only sizes/values make it wrong
      a.offload_ratio(std::vector<double>(static_cast<std::size_t>(k), 0.5));
      a.airs_phase(std::vector<double>(static_cast<std::size_t>(na), 0.0));
    };
    good_action();
    a.offload_ratio().push_back(0.5);  // K + 1 ratios
    w_action.write(a);
    ++sent[0];
    good_action();
    a.offload_ratio()[0] = std::nan("");
    w_action.write(a);
    ++sent[1];
    good_action();
    a.offload_ratio()[1] = 1.5;
    w_action.write(a);
    ++sent[2];
    good_action();
    a.header().run_id(cli.run_id ^ 0x5A5A5A5AULL);
    w_action.write(a);
    ++sent[3];
    good_action();
    a.header().contract_version(airs::msg::AIRS_CONTRACT_VERSION + 1);
    w_action.write(a);
    ++sent[4];
    if (newest_state.load() > 5) {
      good_action();
      a.state_seq(1);  // a well-formed answer to a long-gone state (the env is past state 5)
      w_action.write(a);
      ++sent[5];
    }
    airs::msg::ShortState s;
    s.header(header(cli.run_id, cli.actor, ++seq));
    s.num_ues(static_cast<std::uint32_t>(k + 1));
    w_state.write(s);
    ++sent[6];
    airs::msg::StepOutcome o;
    o.header(header(cli.run_id, cli.actor, ++seq));
    o.num_ues(static_cast<std::uint32_t>(k));
    o.ap_antennas(static_cast<std::uint32_t>(m));
    o.airs_elements(static_cast<std::uint32_t>(na));
    o.reward(std::nan(""));
    w_outcome.write(o);
    ++sent[7];
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  for (int i = 0; i < 8; ++i) std::printf("%s %llu\n", kinds[i], static_cast<unsigned long long>(sent[i]));
  return 0;
}
