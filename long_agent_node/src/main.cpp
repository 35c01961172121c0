// long_agent_node: the AIRS placement controller. Answers every LongState of
// its actor with a LongAction (a grid index) chosen by the configured policy.
// A learned policy keeps the last learning.policy_lag + 1 DQN versions it
// received: in lockstep a state names the exact version its action uses
// (schedule.hpp), outside lockstep it acts with the newest.
//
//   long_agent_node --config launch/local.yaml --actor 0
#include <cstdio>
#include <fstream>
#include <mutex>
#include <optional>

#include <CLI/CLI.hpp>
#include <yaml-cpp/yaml.h>

#include "airs/config/launch_file.hpp"
#include "airs/agent/learned_long_policy.hpp"
#include "airs/agent/long_policy.hpp"
#include "airs/dds/node.hpp"
#include "airs/dds/repeated_states.hpp"
#include "airs/dds/validate.hpp"
#include "airs/env/config.hpp"
#include "airs/env/node_config.hpp"
#include "airs/protocol/schedule.hpp"

namespace {

using airs::dds::Channel;

int run(const airs::dds::NodeCli& cli) {
  auto log = airs::dds::make_logger("long_agent_" + std::to_string(cli.actor), cli.run_dir);
  airs::env::ScenarioConfig sc_cfg = airs::env::load_scenario_file(cli.config, airs::dds::kLaunchSections);
  sc_cfg.seed += 1000003ULL * cli.actor;
  const airs::env::Scenario sc(sc_cfg);
  const YAML::Node root = airs::config::resolve_launch_file(cli.config);
  const airs::agent::LongPolicyConfig pcfg = airs::agent::parse_long_policy_config(airs::config::child_or_null(root, "long_agent_node"), sc_cfg.seed);
  std::unique_ptr<airs::agent::LongPolicy> policy;
  const auto rule = airs::env::parse_env_node_config(airs::config::child_or_null(root, "env_node")).mode == "lockstep"
                        ? airs::learn::VersionRule::kExact
                        : airs::learn::VersionRule::kAtLeast;
  airs::learn::LearningConfig lcfg;
  using Versions = airs::learn::VersionCache<std::unique_ptr<airs::agent::LearnedLongPolicy>>;
  std::optional<Versions> versions;  // one policy per DQN version held
  if (pcfg.kind == "learned") {
    lcfg = airs::learn::parse_learning_config(airs::config::child_or_null(root, "learning"), sc);
    versions.emplace(static_cast<std::size_t>(airs::learn::weights_history_depth(lcfg.policy_lag)));
    policy = std::make_unique<airs::agent::LearnedLongPolicy>(lcfg, sc, pcfg.seed);  // its name; no weights
  } else {
    policy = airs::agent::make_long_policy(pcfg, sc);
  }
  const int k_ues = sc.num_ues(), m = sc.ap_antennas();

  const airs::dds::Expected expect = airs::dds::expected_for(airs::env::sample_sizes(sc.config()), cli.run_id);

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

  std::mutex mu;                                // policy, pending state
  std::optional<airs::msg::LongState> pending;  // waits for newer weights
  std::uint64_t weights_loaded = 0;

  auto newest = [&] { return versions && !versions->empty() ? versions->newest() : 0; };
  // Answers `s` with `acting` (a learned policy's version held, or the configured policy); mu held.
  auto answer = [&](const airs::msg::LongState& s, airs::agent::LongPolicy& acting) {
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
    a.airs_grid_index(acting.act(obs));
    a.policy_version(acting.version());
    w_action.write(a);
    counters.published.fetch_add(1);
    if (counters.state.load() == airs::dds::kReady) counters.state.store(airs::dds::kRunning);
  };

  // Answers `s` now if the weights it asks for are here (true), drops it if
  // they are gone (true: older than every version held, never answered with
  // other weights; the env's action timeout ends the run), else false. mu held.
  auto try_answer = [&](const airs::msg::LongState& s) {
    if (!versions) {
      answer(s, *policy);
      return true;
    }
    const airs::learn::VersionChoice c = versions->choose(rule, s.min_policy_version(), /*zero_explores=*/false);
    if (c.kind == airs::learn::VersionChoice::kWait) return false;
    if (c.kind == airs::learn::VersionChoice::kUse) {
      answer(s, **versions->find(c.version));
    } else {
      rejects.count(airs::dds::Reject::kStale, airs::dds::kLongStateTopic,
                    "asks for long version " + std::to_string(s.min_policy_version()) + ", no longer held (newest " +
                        std::to_string(newest()) + ")",
                    log.get());
      counters.rejected.store(rejects.total());
    }
    return true;
  };

  airs::dds::RepeatedStates again;  // states env_node wrote a second time
  airs::dds::Reader<airs::msg::LongState, airs::msg::LongStatePubSubType> r_state(
      *part, Channel::kData, airs::dds::kLongStateTopic, airs::dds::kStepReaderProfile,
      [&](airs::msg::LongState& s, const eprosima::fastdds::dds::SampleInfo&) {
        if (s.header().actor_id() != cli.actor && s.header().run_id() == cli.run_id) return;
        const bool repeat = airs::dds::RepeatedStates::is_repeat(fresh, s.header().actor_id(), s.header().seq());
        if (!airs::dds::admit(s, expect, repeat ? nullptr : &fresh, rejects, counters, airs::dds::kLongStateTopic, log.get())) return;
        std::lock_guard<std::mutex> lock(mu);
        if (repeat) {
          again.answer_again(s.header().seq(), w_action, a);
          return;
        }
        if (!try_answer(s)) {
          pending = s;
          counters.lag.store(s.min_policy_version() - newest());
        }
      });

  std::optional<airs::dds::Reader<airs::msg::PolicyWeights, airs::msg::PolicyWeightsPubSubType>> r_weights;
  if (versions) {
    r_weights.emplace(*part, Channel::kControl, airs::dds::kPolicyWeightsTopic, airs::dds::kWeightsProfile,
                      [&](airs::msg::PolicyWeights& w, const eprosima::fastdds::dds::SampleInfo&) {
                        if (w.policy() != airs::learn::kLongPolicy && w.header().run_id() == cli.run_id) return;
                        if (!airs::dds::admit(w, expect, nullptr, rejects, counters, airs::dds::kPolicyWeightsTopic, log.get())) return;
                        std::lock_guard<std::mutex> lock(mu);
                        try {
                          auto p = std::make_unique<airs::agent::LearnedLongPolicy>(lcfg, sc, pcfg.seed);
                          p->load(w.version(), std::string(reinterpret_cast<const char*>(w.blob().data()), w.blob().size()));
                          versions->put(w.version(), std::move(p));
                        } catch (const std::exception& e) {
                          rejects.count(airs::dds::Reject::kRange, airs::dds::kPolicyWeightsTopic, e.what(), log.get());
                          counters.rejected.store(rejects.total());
                          return;
                        }
                        ++weights_loaded;
                        if (pending && try_answer(*pending)) {
                          pending.reset();
                          counters.lag.store(0);
                        }
                      },
                      airs::learn::weights_history_depth(lcfg.policy_lag));
  }

  log->info("actor {}: placement policy {}, waiting for the environment", cli.actor, policy->name());
  airs::dds::serve_until_stopped(counters, control, [&] {
    return r_state.matched() >= 1 && w_action.matched() >= 1 && (!cli.wait_start || control.matched() >= 1) &&
           (!r_weights || r_weights->matched() >= 1);
  });
  // mu is released before the DDS status reads below: a listener holds its
  // reader's lock while it waits for mu, and a status read waits for that
  // lock (a deadlock seen at RUN_STOP when a late sample arrived).
  std::unique_lock<std::mutex> lock(mu);
  if (!cli.run_dir.empty()) {
    airs::dds::write_summary(cli.run_dir + "/long_agent_" + std::to_string(cli.actor) + "_summary.yaml",
                             {{"actor", std::to_string(cli.actor)}, {"policy", policy->name()}, {"published", std::to_string(seq)},
                              {"weights_loaded", std::to_string(weights_loaded)}, {"policy_version", std::to_string(versions ? newest() : policy->version())},
                              {"received", std::to_string(counters.received.load())},
                              {"repeated_states", std::to_string(again.repeats())},
                              {"answers_resent", std::to_string(again.answers_resent())}},
                             rejects);
  }
  log->info("actor {}: {} placements, {} samples rejected, peak RSS {} kB", cli.actor, seq, rejects.total(),
            airs::dds::peak_rss_kb());
  // What a stuck placement controller was waiting for (a state, or weights of its version).
  const std::string waiting = pending ? "state " + std::to_string(pending->header().seq()) +
                                            " waiting for weights version " + std::to_string(pending->min_policy_version())
                                      : std::string("no state waiting");
  const std::uint64_t loaded = weights_loaded, version = versions ? newest() : policy->version();
  lock.unlock();
  airs::dds::exit_if_stop_hangs(log);
  log->info("actor {}: {} samples received, {} weights loaded (newest version {}), {}; {} state writers, {} action readers, "
            "{} weights writers matched",
            cli.actor, counters.received.load(), loaded, version,
            waiting,
            r_state.matched(), w_action.matched(), r_weights ? r_weights->matched() : 0);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"long_agent_node: the AIRS placement controller (a grid position every long interval)"};
  airs::dds::NodeCli cli;
  airs::dds::add_node_options(app, cli);
  return airs::dds::node_main(app, argc, argv, "long_agent_node", [&] { return run(cli); });
}
