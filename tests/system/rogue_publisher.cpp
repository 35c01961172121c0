// A rogue participant for the system tests: joins an actor's partition and
// publishes malformed samples on every topic that a node receives (short
// actions to the env, short states to the short agent, step outcomes to the
// learner): wrong sizes, NaN, out-of-range ratios, a foreign run id, a wrong
// contract version and stale answers. Prints how many of each it sent.
//
//   rogue_publisher --domain 7 --run-id 42 --actor 0 --profiles launch/dds_profiles.xml --seconds 5
//
// With --weights it attacks airs/policy_weights instead: for every weights
// sample the learner publishes it writes, at once and with the same policy,
// version and header, three that the agents must refuse, each with a correct
// CRC-32: the same tensors with every value zeroed labelled airs-mlp/1 (the
// format label of the samples, "sample_label"); the zeroed tensors labelled
// airs-policy/2 on the sample but airs-policy/9 in the blob's own metadata
// ("blob_label"); and the genuine blob cut short in its tensor data
// ("malformed"). Zeroed weights accepted in place of the genuine ones (the
// encoder's, which every step after the exploration phase uses) would change
// the run's actions.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <deque>
#include <mutex>
#include <thread>

#include <CLI/CLI.hpp>

#include "airs/dds/node.hpp"

namespace {

using airs::dds::Channel;

airs::msg::SampleHeader header(std::uint64_t run_id, std::uint32_t actor, std::uint64_t seq) {
  return airs::dds::make_header(run_id, actor, 0, 0, 0, seq);
}

// An insider: the run id from anyone's heartbeat (0 if none within 60 s).
std::uint64_t learn_run_id(airs::dds::Participant& part) {
  std::atomic<std::uint64_t> heard{0};
  airs::dds::Reader<airs::msg::Heartbeat, airs::msg::HeartbeatPubSubType> r_hb(
      part, Channel::kControl, airs::dds::kHeartbeatTopic, airs::dds::kHeartbeatProfile,
      [&](airs::msg::Heartbeat& h, const eprosima::fastdds::dds::SampleInfo&) { heard.store(h.header().run_id()); });
  airs::dds::wait_until([&] { return heard.load() != 0; }, std::chrono::seconds(60));
  return heard.load();
}

// The length of a safetensors blob's JSON header (its first 8 bytes, a
// little-endian u64), or 0 when the blob is shorter than it says.
std::uint64_t safetensors_header_bytes(const std::vector<std::uint8_t>& blob) {
  if (blob.size() < 8) return 0;
  std::uint64_t n = 0;
  for (int i = 7; i >= 0; --i) n = (n << 8) | blob[static_cast<std::size_t>(i)];
  return n <= blob.size() - 8 ? n : 0;
}

int attack_weights(airs::dds::Participant& part, std::uint64_t run_id, double seconds) {
  airs::dds::Writer<airs::msg::PolicyWeights, airs::msg::PolicyWeightsPubSubType> w_weights(
      part, Channel::kControl, airs::dds::kPolicyWeightsTopic, airs::dds::kWeightsProfile);
  std::mutex mu;
  std::deque<airs::msg::PolicyWeights> genuine;
  airs::dds::Reader<airs::msg::PolicyWeights, airs::msg::PolicyWeightsPubSubType> r_weights(
      part, Channel::kControl, airs::dds::kPolicyWeightsTopic, airs::dds::kWeightsProfile,
      [&](airs::msg::PolicyWeights& w, const eprosima::fastdds::dds::SampleInfo& info) {
        if (info.sample_identity.writer_guid() == w_weights.get()->guid() || w.header().run_id() != run_id) return;
        std::lock_guard<std::mutex> lock(mu);
        genuine.push_back(w);
      });
  const char* kinds[3] = {"sample_label", "blob_label", "malformed"};
  std::uint64_t sent[3] = {}, heard = 0;
  const auto send = [&](airs::msg::PolicyWeights w, int kind) {
    w.crc32(airs::dds::crc32_of(w.blob()));
    w_weights.write(w);
    ++sent[kind];
  };
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < end && !airs::dds::shutdown_requested()) {
    std::optional<airs::msg::PolicyWeights> g;
    {
      std::lock_guard<std::mutex> lock(mu);
      if (!genuine.empty()) {
        g = std::move(genuine.front());
        genuine.pop_front();
      }
    }
    if (!g) {
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
      continue;
    }
    ++heard;
    const std::uint64_t n = safetensors_header_bytes(g->blob());
    if (n == 0) continue;
    airs::msg::PolicyWeights zeroed = *g;
    std::fill(zeroed.blob().begin() + static_cast<std::ptrdiff_t>(8 + n), zeroed.blob().end(), std::uint8_t{0});
    airs::msg::PolicyWeights w = zeroed;
    w.format("airs-mlp/1");
    send(w, 0);
    w = zeroed;
    const std::string label = "\"airs-policy/2\"", other = "\"airs-policy/9\"";
    auto at = std::search(w.blob().begin(), w.blob().begin() + static_cast<std::ptrdiff_t>(8 + n), label.begin(), label.end());
    if (at != w.blob().begin() + static_cast<std::ptrdiff_t>(8 + n)) {
      std::copy(other.begin(), other.end(), at);
      send(w, 1);
    }
    w = *g;
    w.blob().resize(8 + n + (w.blob().size() - 8 - n) / 2);
    send(w, 2);
  }
  std::printf("genuine %llu\n", static_cast<unsigned long long>(heard));
  for (int i = 0; i < 3; ++i) std::printf("%s %llu\n", kinds[i], static_cast<unsigned long long>(sent[i]));
  return 0;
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
  bool weights = false;
  app.add_flag("--weights", weights, "Attack airs/policy_weights (see the top of rogue_publisher.cpp) instead");
  CLI11_PARSE(app, argc, argv);
  airs::dds::install_shutdown_handlers();

  auto part = airs::dds::make_participant(cli, "rogue", airs::dds::partition_of(cli.actor));
  if (cli.run_id == 0) cli.run_id = learn_run_id(*part);
  if (cli.run_id == 0) {
    std::fprintf(stderr, "rogue_publisher: heard no heartbeat\n");
    return 1;
  }
  if (weights) return attack_weights(*part, cli.run_id, seconds);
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
