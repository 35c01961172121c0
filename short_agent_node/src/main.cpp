// short_agent_node: the AP's fast agent. Answers every ShortState of its
// actor with a ShortAction chosen by the configured policy (docs/topics.md).
// A learned policy takes its weights from airs/policy_weights. In lockstep a
// state names the exact actor version its action uses (schedule.hpp), which
// the agent may hold among its last learning.policy_lag + 1; outside lockstep
// it acts with the newest. A state that asks for weights not yet arrived
// waits (without blocking any DDS thread) and is answered the moment they do.
//
//   short_agent_node --config launch/local.yaml --actor 0
#include <algorithm>
#include <cstdio>
#include <fstream>
#include <mutex>
#include <optional>

#include <CLI/CLI.hpp>
#include <yaml-cpp/yaml.h>

#include "airs/config/launch_file.hpp"
#include "airs/agent/learned_short_policy.hpp"
#include "airs/agent/short_policy.hpp"
#include "airs/dds/node.hpp"
#include "airs/dds/repeated_states.hpp"
#include "airs/dds/validate.hpp"
#include "airs/env/config.hpp"
#include "airs/env/node_config.hpp"
#include "airs/protocol/schedule.hpp"

namespace {

using airs::dds::Channel;

template <typename Seq>
Eigen::MatrixXcd complex_of(const Seq& v, Eigen::Index rows, Eigen::Index cols) {
  Eigen::MatrixXcd m(rows, cols);
  std::complex<double>* p = m.data();
  for (Eigen::Index i = 0; i < rows * cols; ++i) p[i] = {v[static_cast<std::size_t>(2 * i)], v[static_cast<std::size_t>(2 * i + 1)]};
  return m;
}

double percentile_us(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  const auto k = static_cast<std::size_t>(q * static_cast<double>(v.size() - 1));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k] / 1000.0;
}

int run(const airs::dds::NodeCli& cli) {
  auto log = airs::dds::make_logger("short_agent_" + std::to_string(cli.actor), cli.run_dir);
  airs::env::ScenarioConfig sc_cfg = airs::env::load_scenario_file(cli.config, airs::dds::kLaunchSections);
  sc_cfg.seed += 1000003ULL * cli.actor;  // the same per-actor seed as env_node
  const airs::env::Scenario sc(sc_cfg);
  const YAML::Node root = airs::config::resolve_launch_file(cli.config);
  const airs::agent::ShortPolicyConfig pcfg = airs::agent::parse_short_policy_config(airs::config::child_or_null(root, "short_agent_node"), sc_cfg.seed);
  std::unique_ptr<airs::agent::ShortPolicy> policy;
  airs::agent::LearnedShortPolicy* learned = nullptr;
  const auto rule = airs::env::parse_env_node_config(airs::config::child_or_null(root, "env_node")).mode == "lockstep"
                        ? airs::learn::VersionRule::kExact
                        : airs::learn::VersionRule::kAtLeast;
  int weights_depth = 0;  // the weights reader's minimum KEEP_LAST depth
  if (pcfg.kind == "learned") {
    const airs::learn::LearningConfig lcfg = airs::learn::parse_learning_config(airs::config::child_or_null(root, "learning"), sc);
    weights_depth = airs::learn::weights_history_depth(lcfg.policy_lag);
    auto p = std::make_unique<airs::agent::LearnedShortPolicy>(lcfg, sc, pcfg.phases, pcfg.seed);
    learned = p.get();
    policy = std::move(p);
  } else {
    policy = airs::agent::make_short_policy(pcfg, sc);
  }
  const int k_ues = sc.num_ues(), m = sc.ap_antennas(), na = sc.airs_elements();

  const airs::dds::Expected expect = airs::dds::expected_for(airs::env::sample_sizes(sc.config()), cli.run_id);

  airs::dds::NodeCounters counters;
  auto part = airs::dds::make_participant(cli, "short_agent_" + std::to_string(cli.actor), airs::dds::partition_of(cli.actor));
  airs::dds::HeartbeatPublisher heartbeat(*part, "short_agent_node", cli.run_id, cli.actor, counters);
  airs::dds::RunControlListener control(*part, cli.run_id, "short_agent_node");
  airs::dds::Writer<airs::msg::ShortAction, airs::msg::ShortActionPubSubType> w_action(*part, Channel::kData, airs::dds::kShortActionTopic, airs::dds::kReliableProfile);
  airs::dds::RejectCounter rejects;
  airs::dds::SeqTracker fresh;
  airs::agent::ShortObservation obs;
  airs::agent::ShortDecision dec;
  airs::msg::ShortAction a;
  std::uint64_t seq = 0, steps = 0, weights_loaded = 0;
  const std::uint64_t per_episode = static_cast<std::uint64_t>(sc.config().short_per_long) * sc.config().long_per_episode;
  std::mutex mu;                                   // policy, pending state, counters below
  std::optional<airs::msg::ShortState> pending;    // waits for newer weights
  std::uint64_t pending_in_ns = 0;
  std::vector<double> select_ns, wait_ns;          // policy selection (with weights); waiting for weights
  select_ns.reserve(1 << 16);

  // Answers `s` (received at t_in; `waited` for weights) as `choice` says
  // (a learned policy's; kUse or kExplore); mu held.
  auto answer = [&](const airs::msg::ShortState& s, std::uint64_t t_in, bool waited, const airs::learn::VersionChoice& choice) {
    const auto& h = s.header();
    const std::uint64_t t_sel = airs::dds::now_ns();
    if (waited) wait_ns.push_back(static_cast<double>(t_sel - t_in));
    obs.episode = h.episode();
    obs.long_index = h.long_index();
    obs.short_index = h.short_index();
    obs.step = static_cast<std::uint64_t>(h.episode()) * per_episode +
               static_cast<std::uint64_t>(h.long_index()) * sc.config().short_per_long + h.short_index();
    obs.workload_bits = Eigen::Map<const Eigen::VectorXd>(s.workload_bits().data(), k_ues);
    obs.prev_rate_bps = Eigen::Map<const Eigen::VectorXd>(s.prev_rate_bps().data(), k_ues);
    obs.h_as = complex_of(s.h_as(), na, m);
    obs.h_ua = complex_of(s.h_ua(), na, k_ues);
    obs.airs_position = {s.airs_position_m()[0], s.airs_position_m()[1], s.airs_position_m()[2]};
    obs.airs_grid_index = s.airs_grid_index();
    if (learned != nullptr) {
      learned->act_with(choice, obs, dec);
    } else {
      policy->act(obs, dec);
    }
    a.header(airs::dds::make_header(cli.run_id, cli.actor, h.episode(), h.long_index(), h.short_index(), ++seq));
    a.state_seq(h.seq());
    a.offload_ratio().assign(dec.offload_ratio.data(), dec.offload_ratio.data() + dec.offload_ratio.size());
    a.airs_phase().assign(dec.airs_phase.data(), dec.airs_phase.data() + dec.airs_phase.size());
    a.policy_version(dec.policy_version);
    const std::uint64_t t_out = airs::dds::now_ns();
    // Policy selection proper: exploration before the first weights draws
    // uniform actions and is left out.
    if (learned == nullptr || choice.kind == airs::learn::VersionChoice::kUse) select_ns.push_back(static_cast<double>(t_out - t_sel));
    a.decide_ns(t_out - t_in);
    w_action.write(a);
    counters.published.fetch_add(1);
    ++steps;
    if (counters.state.load() == airs::dds::kReady) counters.state.store(airs::dds::kRunning);
  };
  auto loaded_version = [&] { return learned != nullptr ? learned->version() : 0; };
  // A state whose weights are gone (older than every version held): never
  // answered with other weights; the env's action timeout ends the run.
  auto gone = [&](const airs::msg::ShortState& s) {
    rejects.count(airs::dds::Reject::kStale, airs::dds::kShortStateTopic,
                  "asks for actor version " + std::to_string(s.min_policy_version()) + ", no longer held (newest " +
                      std::to_string(loaded_version()) + ")",
                  log.get());
    counters.rejected.store(rejects.total());
  };
  // Answers `s` now if the weights it asks for are here; else keeps it
  // pending (true) or drops it (weights gone). mu held.
  auto try_answer = [&](const airs::msg::ShortState& s, std::uint64_t t_in, bool waited) {
    const airs::learn::VersionChoice c = learned != nullptr ? learned->choose(rule, s.min_policy_version())
                                                            : airs::learn::VersionChoice{airs::learn::VersionChoice::kExplore, 0};
    if (c.kind == airs::learn::VersionChoice::kWait) return false;
    if (c.kind == airs::learn::VersionChoice::kGone) {
      gone(s);
    } else {
      answer(s, t_in, waited, c);
    }
    return true;
  };

  airs::dds::RepeatedStates again;  // states env_node wrote a second time
  airs::dds::Reader<airs::msg::ShortState, airs::msg::ShortStatePubSubType> r_state(
      *part, Channel::kData, airs::dds::kShortStateTopic, airs::dds::kStepReaderProfile,
      [&](airs::msg::ShortState& s, const eprosima::fastdds::dds::SampleInfo&) {
        const std::uint64_t t_in = airs::dds::now_ns();
        if (s.header().actor_id() != cli.actor && s.header().run_id() == cli.run_id) return;
        const bool repeat = airs::dds::RepeatedStates::is_repeat(fresh, s.header().actor_id(), s.header().seq());
        if (!airs::dds::admit(s, expect, repeat ? nullptr : &fresh, rejects, counters, airs::dds::kShortStateTopic, log.get())) return;
        std::lock_guard<std::mutex> lock(mu);
        if (repeat) {
          again.answer_again(s.header().seq(), w_action, a);
          return;
        }
        if (!try_answer(s, t_in, false)) {
          pending = s;  // a newer state supersedes an older one still waiting
          pending_in_ns = t_in;
          counters.lag.store(s.min_policy_version() - loaded_version());
        }
      });

  std::optional<airs::dds::Reader<airs::msg::PolicyWeights, airs::msg::PolicyWeightsPubSubType>> r_weights;
  if (learned != nullptr) {
    r_weights.emplace(*part, Channel::kControl, airs::dds::kPolicyWeightsTopic, airs::dds::kWeightsProfile,
                      [&](airs::msg::PolicyWeights& w, const eprosima::fastdds::dds::SampleInfo&) {
                        if (w.policy() == airs::learn::kLongPolicy && w.header().run_id() == cli.run_id) return;
                        if (!airs::dds::admit(w, expect, nullptr, rejects, counters, airs::dds::kPolicyWeightsTopic, log.get())) return;
                        std::lock_guard<std::mutex> lock(mu);
                        try {
                          learned->load(w.policy(), w.version(),
                                        std::string(reinterpret_cast<const char*>(w.blob().data()), w.blob().size()));
                        } catch (const std::exception& e) {
                          rejects.count(airs::dds::Reject::kRange, airs::dds::kPolicyWeightsTopic, e.what(), log.get());
                          counters.rejected.store(rejects.total());
                          return;
                        }
                        ++weights_loaded;
                        if (pending && try_answer(*pending, pending_in_ns, true)) {
                          pending.reset();
                          counters.lag.store(0);
                        }
                      },
                      weights_depth);
  }

  log->info("actor {}: policy {}, waiting for the environment", cli.actor, policy->name());
  airs::dds::serve_until_stopped(counters, control, [&] {
    return r_state.matched() >= 1 && w_action.matched() >= 1 && (!cli.wait_start || control.matched() >= 1) &&
           (!r_weights || r_weights->matched() >= 1);
  });
  // mu is released before the DDS status reads below: a listener holds its
  // reader's lock while it waits for mu, and a status read waits for that
  // lock (a deadlock seen at RUN_STOP when a late sample arrived).
  std::unique_lock<std::mutex> lock(mu);
  const auto num = [](double v) { return fmt::format("{}", v); };
  if (!cli.run_dir.empty()) {
    airs::dds::write_summary(cli.run_dir + "/short_agent_" + std::to_string(cli.actor) + "_summary.yaml",
                             {{"actor", std::to_string(cli.actor)}, {"policy", policy->name()},
                              {"published", std::to_string(steps)},
                              {"received", std::to_string(counters.received.load())},
                              {"repeated_states", std::to_string(again.repeats())},
                              {"answers_resent", std::to_string(again.answers_resent())},
                              {"weights_loaded", std::to_string(weights_loaded)},
                              {"policy_version", std::to_string(loaded_version())},
                              {"policy_selection_us", "{p50: " + num(percentile_us(select_ns, 0.5)) + ", p99: " +
                                                          num(percentile_us(select_ns, 0.99)) + "}"},
                              {"weights_wait_us", "{count: " + std::to_string(wait_ns.size()) + ", p50: " +
                                                      num(percentile_us(wait_ns, 0.5)) + ", p99: " +
                                                      num(percentile_us(wait_ns, 0.99)) + "}"}},
                             rejects);
  }
  log->info("actor {}: {} actions, policy selection p50 {:.1f} us, {} samples rejected, peak RSS {} kB", cli.actor, steps,
            percentile_us(select_ns, 0.5), rejects.total(), airs::dds::peak_rss_kb());
  // What a stuck fast agent was waiting for (a state, or weights of its version).
  const std::string waiting = pending ? "state " + std::to_string(pending->header().seq()) +
                                            " waiting for weights version " + std::to_string(pending->min_policy_version())
                                      : std::string("no state waiting");
  const std::uint64_t loaded = weights_loaded, version = loaded_version();
  lock.unlock();
  airs::dds::exit_if_stop_hangs(log);
  log->info("actor {}: {} samples received, {} weights loaded (version {}), {}; {} state writers, {} action readers, "
            "{} weights writers matched",
            cli.actor, counters.received.load(), loaded, version,
            waiting,
            r_state.matched(), w_action.matched(), r_weights ? r_weights->matched() : 0);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"short_agent_node: the AP's fast agent (offloading ratios and AIRS phases every short interval)"};
  airs::dds::NodeCli cli;
  airs::dds::add_node_options(app, cli);
  return airs::dds::node_main(app, argc, argv, "short_agent_node", [&] { return run(cli); });
}
