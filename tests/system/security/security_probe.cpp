// A participant that tries to eavesdrop on and inject into a run, for the
// DDS-Security system tests: it counts the heartbeats and short states it
// receives and publishes well-formed short actions (answers to the env's next
// states, with the run's id) for --seconds. Each step that DDS refuses is
// reported instead of failing, so the test sees how far it got. Every line is
// flushed when written; "armed" means its readers and writer (those DDS
// allowed) exist and it is listening and injecting from now on:
//
//   participant created|failed
//   action_writer created|failed
//   armed
//   sent_actions N
//   received_heartbeats N
//   received_short_states N
//
//   security_probe --domain 201 --run-id 42 --profiles probe.xml --seconds 10
#include <atomic>
#include <chrono>
#include <cstdio>
#include <memory>
#include <thread>

#include <CLI/CLI.hpp>

#include "airs/dds/node.hpp"

namespace {

using airs::dds::Channel;
using ActionWriter = airs::dds::Writer<airs::msg::ShortAction, airs::msg::ShortActionPubSubType>;

void say(const char* line) {
  std::printf("%s\n", line);
  std::fflush(stdout);
}

void report(const char* what, unsigned long long n) {
  std::printf("%s %llu\n", what, n);
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"security_probe: an eavesdropper and injector (a test tool)"};
  airs::dds::NodeCli cli;
  double seconds = 5.0;
  int k = 2, na = 16;
  app.add_option("--domain", cli.domain)->required();
  app.add_option("--run-id", cli.run_id, "Run id to forge")->required();
  app.add_option("--actor", cli.actor);
  app.add_option("--profiles", cli.profiles)->required();
  app.add_option("--participant-profile", cli.participant_profile);
  app.add_option("--seconds", seconds, "How long to listen and inject");
  app.add_option("--ues", k);
  app.add_option("--airs-elements", na);
  CLI11_PARSE(app, argc, argv);
  airs::dds::install_shutdown_handlers();

  std::unique_ptr<airs::dds::Participant> part;
  try {
    part = airs::dds::make_participant(cli, "security_probe", airs::dds::partition_of(cli.actor));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "security_probe: %s\n", e.what());
    say("participant failed");
    return 0;
  }
  say("participant created");

  std::atomic<unsigned long long> heartbeats{0}, states{0};
  std::unique_ptr<airs::dds::Reader<airs::msg::Heartbeat, airs::msg::HeartbeatPubSubType>> r_hb;
  std::unique_ptr<airs::dds::Reader<airs::msg::ShortState, airs::msg::ShortStatePubSubType>> r_state;
  try {
    r_hb = std::make_unique<airs::dds::Reader<airs::msg::Heartbeat, airs::msg::HeartbeatPubSubType>>(
        *part, Channel::kControl, airs::dds::kHeartbeatTopic, airs::dds::kHeartbeatProfile,
        [&](airs::msg::Heartbeat&, const eprosima::fastdds::dds::SampleInfo&) { heartbeats.fetch_add(1); });
  } catch (const std::exception& e) {
    std::fprintf(stderr, "security_probe: %s\n", e.what());
  }
  try {
    r_state = std::make_unique<airs::dds::Reader<airs::msg::ShortState, airs::msg::ShortStatePubSubType>>(
        *part, Channel::kData, airs::dds::kShortStateTopic, airs::dds::kReliableProfile,
        [&](airs::msg::ShortState&, const eprosima::fastdds::dds::SampleInfo&) { states.fetch_add(1); });
  } catch (const std::exception& e) {
    std::fprintf(stderr, "security_probe: %s\n", e.what());
  }
  std::unique_ptr<ActionWriter> writer;
  try {
    writer = std::make_unique<ActionWriter>(*part, Channel::kData, airs::dds::kShortActionTopic, airs::dds::kReliableProfile);
    say("action_writer created");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "security_probe: %s\n", e.what());
    say("action_writer failed");
  }
  say("armed");

  unsigned long long sent = 0;
  std::uint64_t seq = 2000000;
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < end && !airs::dds::shutdown_requested()) {
    if (writer) {
      // A plausible answer to each of the next states: valid sizes and values.
      for (std::uint64_t s = 1; s <= 4; ++s) {
        airs::msg::ShortAction a;
        a.header(airs::dds::make_header(cli.run_id, cli.actor, 0, 0, 0, ++seq));
        a.state_seq(sent / 4 + s);
        a.offload_ratio(std::vector<double>(static_cast<std::size_t>(k), 1.0));
        a.airs_phase(std::vector<double>(static_cast<std::size_t>(na), 0.0));
        writer->write(a);
        ++sent;
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  report("sent_actions", sent);
  report("received_heartbeats", heartbeats.load());
  report("received_short_states", states.load());
  return 0;
}
