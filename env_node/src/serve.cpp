#include "serve.hpp"

#include <cstdio>
#include <filesystem>
#include <algorithm>
#include <fstream>
#include <optional>
#include <string_view>

#include <yaml-cpp/yaml.h>

#include "airs/config/launch_file.hpp"
#include "airs/config/reader_wait.hpp"
#include "airs/dds/validate.hpp"
#include "airs/env/config.hpp"
#include "airs/env/metrics.hpp"
#include "airs/env/node_config.hpp"
#include "airs/env/scenario.hpp"
#include "airs/learn/learning.hpp"
#include "airs/protocol/schedule.hpp"

namespace airs::env_node {

namespace fs = std::filesystem;
using namespace airs::env;
using dds::Channel;

namespace {

// Interleaved (re, im) floats of a column-major complex matrix.
template <typename Seq>
void put_complex(const MatrixXc& m, Seq& out) {
  out.resize(static_cast<std::size_t>(2 * m.size()));
  const Complex* p = m.data();
  for (Eigen::Index i = 0; i < m.size(); ++i) {
    out[static_cast<std::size_t>(2 * i)] = static_cast<float>(p[i].real());
    out[static_cast<std::size_t>(2 * i + 1)] = static_cast<float>(p[i].imag());
  }
}

template <typename Seq>
void put_vec(const Eigen::VectorXd& v, Seq& out) {
  out.assign(v.data(), v.data() + v.size());
}

std::array<double, 3> arr(const Vec3& p) { return {p.x(), p.y(), p.z()}; }

// An action with the time its reader took it.
template <typename T>
struct Received {
  T msg;
  std::uint64_t at_ns = 0;
};

// Moves the draws of one interval (begin_interval's outputs) from `from` to `to`.
void take_interval(State& from, State& to) {
  std::swap(from.ch, to.ch);
  std::swap(from.dirs_state, to.dirs_state);
  std::swap(from.dirs_coeff, to.dirs_coeff);
  std::swap(from.jam, to.jam);
  std::swap(from.workload_bits, to.workload_bits);
}

}  // namespace

int run_serve(const ServeOptions& o) {
  const dds::NodeCli& cli = o.cli;
  auto log = dds::make_logger("env_node_" + std::to_string(cli.actor), cli.run_dir);
  ScenarioConfig sc_cfg = load_scenario_file(cli.config, dds::kLaunchSections);
  if (o.seed_set) sc_cfg.seed = o.seed;
  // Each actor sees its own realisations; actor 0 uses the configured seed.
  sc_cfg.seed += 1000003ULL * cli.actor;
  const YAML::Node root = config::resolve_launch_file(cli.config);
  EnvNodeConfig cfg = parse_env_node_config(config::child_or_null(root, "env_node"));
  if (o.episodes >= 0) cfg.episodes = o.episodes;
  const Scenario sc(sc_cfg);
  if (o.start_episode >= cfg.episodes) {
    throw ConfigError("--start-episode " + std::to_string(o.start_episode) + ": must be below the episode count " +
                      std::to_string(cfg.episodes));
  }
  // Lockstep with learned policies: each state names the exact weights its
  // action uses, those of every transition up to policy_lag before it, or
  // with learning.publish_every > 1 the newest published before that
  // (schedule.hpp's version schedule).
  const bool sync = cfg.mode == "lockstep";
  const bool sync_short = sync && learn::short_learned(root);
  const bool sync_long = sync && learn::long_learned(root);
  const learn::LearningConfig lcfg = learn::parse_learning_config(config::child_or_null(root, "learning"), sc);
  const auto exploration_states = static_cast<std::uint64_t>(lcfg.exploration_states);
  const auto policy_lag = static_cast<std::uint64_t>(lcfg.policy_lag);
  const auto publish_every = static_cast<std::uint64_t>(lcfg.publish_every);
  const auto long_per_episode = static_cast<std::uint64_t>(sc.config().long_per_episode);
  const auto short_per_episode = long_per_episode * static_cast<std::uint64_t>(sc.config().short_per_long);
  const int k_ues = sc.num_ues(), m = sc.ap_antennas(), na = sc.airs_elements();
  const AirsGrid& grid = sc.config().grid;

  const dds::Expected expect = dds::expected_for(sample_sizes(sc.config()), cli.run_id);

  dds::NodeCounters counters;
  auto part = dds::make_participant(cli, "env_node_" + std::to_string(cli.actor), dds::partition_of(cli.actor));
  dds::HeartbeatPublisher heartbeat(*part, "env_node", cli.run_id, cli.actor, counters);
  dds::RunControlListener control(*part, cli.run_id, "env_node");
  dds::Writer<msg::ShortState, msg::ShortStatePubSubType> w_short(*part, Channel::kData, dds::kShortStateTopic, dds::kReliableProfile);
  dds::Writer<msg::StepOutcome, msg::StepOutcomePubSubType> w_outcome(*part, Channel::kData, dds::kStepOutcomeTopic, dds::kReliableProfile);
  dds::Writer<msg::LongState, msg::LongStatePubSubType> w_long(*part, Channel::kData, dds::kLongStateTopic, dds::kReliableProfile);
  dds::Writer<msg::LongOutcome, msg::LongOutcomePubSubType> w_long_out(*part, Channel::kData, dds::kLongOutcomeTopic, dds::kReliableProfile);

  dds::RejectCounter rejects;
  dds::BlockingQueue<Received<msg::ShortAction>> short_actions;
  dds::BlockingQueue<Received<msg::LongAction>> long_actions;
  dds::Reader<msg::ShortAction, msg::ShortActionPubSubType> r_short(
      *part, Channel::kData, dds::kShortActionTopic, dds::kStepReaderProfile,
      [&](msg::ShortAction& a, const eprosima::fastdds::dds::SampleInfo&) {
        if (a.header().actor_id() != cli.actor && a.header().run_id() == cli.run_id) return;  // another actor's
        const std::uint64_t at = dds::now_ns();
        if (!dds::admit(a, expect, nullptr, rejects, counters, dds::kShortActionTopic, log.get())) return;
        short_actions.push({a, at});
      });
  dds::Reader<msg::LongAction, msg::LongActionPubSubType> r_long(
      *part, Channel::kData, dds::kLongActionTopic, dds::kStepReaderProfile,
      [&](msg::LongAction& a, const eprosima::fastdds::dds::SampleInfo&) {
        if (a.header().actor_id() != cli.actor && a.header().run_id() == cli.run_id) return;
        const std::uint64_t at = dds::now_ns();
        if (!dds::admit(a, expect, nullptr, rejects, counters, dds::kLongActionTopic, log.get())) return;
        long_actions.push({a, at});
      });

  // Ready: our agents (and the learner, if required) are matched, and each
  // writer has the readers launcher.wait_for_readers asks for.
  const config::ReaderMinimums wait_for = config::wait_for_readers_of(root);
  static_assert(std::string_view(config::kWaitableTopics[0]) == dds::kShortStateTopic &&
                std::string_view(config::kWaitableTopics[1]) == dds::kLongStateTopic &&
                std::string_view(config::kWaitableTopics[2]) == dds::kStepOutcomeTopic &&
                std::string_view(config::kWaitableTopics[3]) == dds::kLongOutcomeTopic);
  const auto wanted = [&wait_for](const char* topic, int own) {
    const auto it = wait_for.find(topic);
    return it == wait_for.end() ? own : std::max(own, it->second);
  };
  const int learner_readers = cfg.require_learner ? 1 : 0;
  const int want_short = wanted(dds::kShortStateTopic, 1), want_long = wanted(dds::kLongStateTopic, 1);
  const int want_outcome = wanted(dds::kStepOutcomeTopic, learner_readers);
  const int want_long_out = wanted(dds::kLongOutcomeTopic, learner_readers);
  std::optional<std::chrono::steady_clock::time_point> matched_since;  // with wait_for: all matched without a break since
  const auto ready = [&] {
    const bool matched = w_short.matched() >= want_short && r_short.matched() >= 1 && w_long.matched() >= want_long &&
                         r_long.matched() >= 1 && w_outcome.matched() >= want_outcome &&
                         w_long_out.matched() >= want_long_out && (!cli.wait_start || control.matched() >= 1);
    if (!matched || wait_for.empty()) {
      matched_since.reset();
      return matched;
    }
    const auto now = std::chrono::steady_clock::now();
    if (!matched_since) matched_since = now;
    return now - *matched_since >= std::chrono::duration<double>(config::kReaderSettleS);
  };
  log->info("actor {}: waiting for agents{}{} ({} mode, {} episodes of {} x {} intervals)", cli.actor,
            cfg.require_learner ? " and learner" : "",
            wait_for.empty() ? "" : " and the readers of launcher.wait_for_readers " + config::describe(wait_for), cfg.mode,
            cfg.episodes, sc.config().long_per_episode, sc.config().short_per_long);
  if (!dds::wait_until(ready, std::chrono::milliseconds(static_cast<long>(cfg.start_timeout_s * 1000)))) {
    if (dds::shutdown_requested()) return 0;
    log->error("peers not matched within {} s (short_state readers {} of {}, short_action writers {}, long_state readers "
               "{} of {}, long_action writers {}, step_outcome readers {} of {}, long_outcome readers {} of {}){}",
               cfg.start_timeout_s, w_short.matched(), want_short, r_short.matched(), w_long.matched(), want_long,
               r_long.matched(), w_outcome.matched(), want_outcome, w_long_out.matched(), want_long_out,
               wait_for.empty() ? "" : "; launcher.wait_for_readers asks for " + config::describe(wait_for));
    counters.state.store(dds::kFailed);
    return 1;
  }
  counters.state.store(dds::kReady);
  if (cli.wait_start) {
    log->info("ready; waiting for RUN_START");
    dds::wait_until([&] { return control.started() || control.stopped(); }, std::chrono::hours(24));
    if (control.stopped() || dds::shutdown_requested()) return 0;
  }
  counters.state.store(dds::kRunning);

  RunMetrics metrics;
  if (!cli.run_dir.empty()) {
    metrics.open((fs::path(cli.run_dir) / "metrics").string(), cli.actor, o.start_episode,
                 {sc.config().short_per_long, sc.config().long_per_episode});
  }

  // A state that waits for trained weights may wait for the encoder's
  // pre-training: it has env_node.training_timeout_s.
  auto timeout_s = [&](const auto& state) {
    return state.min_policy_version() > 0 ? cfg.training_timeout_s : cfg.action_timeout_s;
  };
  State st = sc.initial_state();
  int grid_index = grid.nearest_index(sc.config().airs_initial_position);
  set_airs_position(sc, st, grid.position(grid_index));
  // Everything below is a function of the episode index, so a run resumed at
  // start_episode continues exactly where an uninterrupted one would be.
  const auto per_episode = static_cast<std::uint64_t>(sc.config().long_per_episode) * sc.config().short_per_long;
  const auto done_short = static_cast<std::uint64_t>(o.start_episode) * per_episode;
  const auto done_long = static_cast<std::uint64_t>(o.start_episode) * sc.config().long_per_episode;
  std::uint64_t seq_short = done_short, seq_long = done_long, seq_outcome = done_short, seq_long_out = done_long;
  std::uint64_t steps = 0;
  const auto t0 = std::chrono::steady_clock::now();
  msg::ShortState s_msg;
  msg::StepOutcome o_msg;
  Outcome out;
  MatrixXc g_last = MatrixXc::Zero(m, k_ues);
  double last_long_reward = 0.0;
  std::vector<double> decision_ns;  // state published -> action received
  std::vector<double> agent_ns;     // of which inside the agent (state received -> action published)
  double env_ns = 0.0;              // simulating and building/writing the samples, outside the waits
  decision_ns.reserve(static_cast<std::size_t>(cfg.episodes) * sc.config().long_per_episode * sc.config().short_per_long);

  // Pops actions until one answers `seq`. A second answer to the state
  // before (seq - 1: the agent answered a state written twice) is a repeat;
  // any other is stale. For the first spin_us it polls rather than sleeps: a
  // sleeping thread costs a wake-up. Agents read states best-effort, so a
  // state (or its answer) can be lost: `state` is written again after
  // resend_ms without an answer (ten times that for a state that waits for
  // trained weights, whose answer is late by design), then after twice as
  // long each time, up to a second, and at once when a new reader matches
  // `writer` (a restarted agent). An agent answers a state it has answered
  // already with the same action, and ignores one it is still deciding.
  const auto spin = std::chrono::nanoseconds(static_cast<long>(cfg.spin_us * 1000.0));
  const auto first_resend = std::chrono::nanoseconds(static_cast<long>(cfg.resend_ms * 1e6));
  std::uint64_t short_resent = 0, long_resent = 0, repeats = 0;
  auto await = [&](auto& queue, std::uint64_t seq, const char* topic, auto& writer, auto& state,
                   std::uint64_t& resent) -> std::optional<std::decay_t<decltype(*queue.pop({}))>> {
    int readers = writer.matched();
    const auto start = std::chrono::steady_clock::now();
    const auto deadline = start + std::chrono::milliseconds(static_cast<long>(timeout_s(state) * 1000));
    auto resend_every = state.min_policy_version() > 0 ? 10 * first_resend : first_resend;
    auto resend_at = start + resend_every;
    auto send_again = [&](std::chrono::steady_clock::time_point t) {
      log->debug("{}: state {} unanswered after {:.1f} ms; sent again", topic, seq,
                 std::chrono::duration<double, std::milli>(t - start).count());
      writer.write(state);
      ++resent;
      resend_every = std::min<std::chrono::nanoseconds>(2 * resend_every, std::chrono::seconds(1));
      resend_at = t + resend_every;
    };
    while (!dds::shutdown_requested() && !control.stopped()) {
      const auto now = std::chrono::steady_clock::now();
      const auto left = deadline - now;
      if (left <= std::chrono::nanoseconds(0)) break;
      // Every pass, so that unwanted answers arriving faster than the
      // interval (repeats, a rogue's) cannot hold a resend off.
      if (now >= resend_at) send_again(now);
      const bool spinning = now - start < spin;
      auto a = spinning ? queue.try_pop()
                        : queue.pop(std::max<std::chrono::nanoseconds>(
                              std::chrono::nanoseconds(0),
                              std::min<std::chrono::nanoseconds>({left, resend_at - now, std::chrono::milliseconds(100)})));
      if (!a) {
        if (spinning) continue;
        const int matched = writer.matched();
        if (matched > readers) {
          log->info("{}: a new reader matched; state {} sent again", topic, seq);
          send_again(std::chrono::steady_clock::now());
        }
        readers = matched;
        continue;
      }
      if (a->msg.state_seq() == seq) {
        log->debug("{}: accepted the answer to state {} (sender seq {})", topic, seq, a->msg.header().seq());
        return a;
      }
      if (a->msg.state_seq() + 1 == seq) {
        ++repeats;
        continue;
      }
      rejects.count(dds::Reject::kStale, topic, "answers state " + std::to_string(a->msg.state_seq()) + ", pending " + std::to_string(seq), log.get());
      counters.rejected.store(rejects.total());
    }
    return std::nullopt;
  };
  // The next interval's draws depend on the clock and the AIRS position only,
  // so within a long interval they are made while the action is awaited.
  State pre = st;
  bool pre_ready = false;
  // The outcome of step t goes out once the action for state t+1 is in (or at
  // the end of the long interval): receivers pair them by index, and neither
  // its serialisation nor the learner's work on it competes with the agent's
  // decision for the cores. When the short policy learns in lockstep, state
  // t+1 needs weights trained on outcome t (with a policy lag, a later state
  // does): it goes out right after state t+1, so the learner starts on it at once.
  bool outcome_pending = false;
  auto write_outcome = [&] {
    if (!outcome_pending) return;
    w_outcome.write(o_msg);
    counters.published.fetch_add(1);
    outcome_pending = false;
  };

  for (int e = o.start_episode; e < cfg.episodes; ++e) {
    g_last.setZero();
    last_long_reward = 0.0;
    // Every episode starts with the AIRS at its initial position.
    grid_index = grid.nearest_index(sc.config().airs_initial_position);
    set_airs_position(sc, st, grid.position(grid_index));
    for (int i = 0; i < sc.config().long_per_episode; ++i) {
      // Long timescale: ask the placement controller where the AIRS goes.
      msg::LongState ls;
      ls.header(dds::make_header(cli.run_id, cli.actor, e, i, 0, ++seq_long));
      ls.num_ues(static_cast<std::uint32_t>(k_ues));
      ls.ap_antennas(static_cast<std::uint32_t>(m));
      ls.airs_position_m(arr(st.airs.position));
      ls.airs_grid_index(grid_index);
      ls.grid_size(grid.size());
      put_complex(g_last, ls.g_last());
      ls.last_long_reward(last_long_reward);
      ls.min_policy_version(sync_long ? learn::required_long_version(seq_long - 1, policy_lag, publish_every, long_per_episode) : 0);
      w_long.write(ls);
      counters.published.fetch_add(1);
      auto la_in = await(long_actions, seq_long, dds::kLongActionTopic, w_long, ls, long_resent);
      if (!la_in) {
        if (dds::shutdown_requested() || control.stopped()) return 0;
        log->error("no long action for state {} within {} s ({} placement controllers read the states, {} write "
                   "actions; long states written again {} times in the run)",
                   seq_long, timeout_s(ls), w_long.matched(), r_long.matched(), long_resent);
        counters.state.store(dds::kFailed);
        return 1;
      }
      grid_index = la_in->msg.airs_grid_index();
      set_airs_position(sc, st, grid.position(grid_index));
      pre.airs = st.airs;
      double long_reward = 0.0;
      std::vector<float> g_at_start(ls.g_last().begin(), ls.g_last().end());

      for (int j = 0; j < sc.config().short_per_long; ++j) {
        st.clock.episode = e;
        st.clock.long_index = i;
        st.clock.short_index = j;
        const std::uint64_t t_env0 = dds::now_ns();
        if (pre_ready) {
          take_interval(pre, st);
          pre_ready = false;
        } else {
          begin_interval(sc, st);
        }
        s_msg.header(dds::make_header(cli.run_id, cli.actor, e, i, j, ++seq_short));
        s_msg.num_ues(static_cast<std::uint32_t>(k_ues));
        s_msg.ap_antennas(static_cast<std::uint32_t>(m));
        s_msg.airs_elements(static_cast<std::uint32_t>(na));
        put_vec(st.workload_bits, s_msg.workload_bits());
        put_complex(st.ch.h_as, s_msg.h_as());
        put_complex(st.ch.h_ua, s_msg.h_ua());
        put_vec(st.prev_rate_bps, s_msg.prev_rate_bps());
        s_msg.airs_position_m(arr(st.airs.position));
        s_msg.airs_grid_index(grid_index);
        s_msg.min_policy_version(sync_short ? learn::required_short_version(exploration_states, seq_short - 1, policy_lag,
                                                                          publish_every, short_per_episode) : 0);
        const std::uint64_t t_pub = dds::now_ns();
        env_ns += static_cast<double>(t_pub - t_env0);
        w_short.write(s_msg);
        counters.published.fetch_add(1);
        const std::uint64_t t_pre = dds::now_ns();
        // A state that needs weights trained on the previous transition is
        // answered only once the learner has that transition's outcome.
        if (sync_short) write_outcome();
        if (j + 1 < sc.config().short_per_long) {
          pre.clock = st.clock;
          pre.clock.short_index = j + 1;
          begin_interval(sc, pre);
          pre_ready = true;
        }
        env_ns += static_cast<double>(dds::now_ns() - t_pre);
        auto sa_in = await(short_actions, seq_short, dds::kShortActionTopic, w_short, s_msg, short_resent);
        if (sa_in) {
          decision_ns.push_back(static_cast<double>(sa_in->at_ns - t_pub));
          agent_ns.push_back(static_cast<double>(sa_in->msg.decide_ns()));
        }
        if (!sa_in) {
          if (dds::shutdown_requested() || control.stopped()) {
            write_outcome();  // the previous step's, evaluated and in the metrics already
            return 0;
          }
          log->error("no short action for state {} within {} s ({} fast agents read the states, {} write actions; "
                     "short states written again {} times in the run)",
                     seq_short, timeout_s(s_msg), w_short.matched(), r_short.matched(), short_resent);
          counters.state.store(dds::kFailed);
          return 1;
        }
        write_outcome();
        const msg::ShortAction* sa = &sa_in->msg;
        ShortAction action;
        action.offload_ratio = Eigen::Map<const Eigen::VectorXd>(sa->offload_ratio().data(), k_ues);
        action.airs_phase = Eigen::Map<const Eigen::VectorXd>(sa->airs_phase().data(), na);
        const std::uint64_t t_eval = dds::now_ns();
        evaluate(sc, st, action, out);

        const bool episode_end = (i == sc.config().long_per_episode - 1) && (j == sc.config().short_per_long - 1);
        o_msg.header(dds::make_header(cli.run_id, cli.actor, e, i, j, ++seq_outcome));
        o_msg.num_ues(s_msg.num_ues());
        o_msg.ap_antennas(s_msg.ap_antennas());
        o_msg.airs_elements(s_msg.airs_elements());
        o_msg.workload_bits(s_msg.workload_bits());
        o_msg.h_as(s_msg.h_as());
        o_msg.h_ua(s_msg.h_ua());
        o_msg.prev_rate_bps(s_msg.prev_rate_bps());
        o_msg.airs_position_m(s_msg.airs_position_m());
        o_msg.airs_grid_index(grid_index);
        o_msg.offload_ratio(sa->offload_ratio());
        o_msg.airs_phase(sa->airs_phase());
        o_msg.policy_version(sa->policy_version());
        put_vec(out.sinr, o_msg.sinr());
        put_vec(out.rate_bps, o_msg.rate_bps());
        put_vec(out.latency_s, o_msg.latency_s());
        put_vec(out.energy_j, o_msg.energy_j());
        put_vec(out.utility, o_msg.utility());
        put_vec(out.r_out, o_msg.r_out());
        o_msg.reward(out.reward);
        o_msg.episode_end(episode_end);
        outcome_pending = true;  // written after the next decision, off its path

        metrics.step(st.clock, grid_index, action, out, sa->policy_version());
        long_reward += out.reward;
        g_last = out.g;
        advance(sc, st, out);
        env_ns += static_cast<double>(dds::now_ns() - t_eval);
        ++steps;
        counters.steps.store(steps);
        const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        counters.steps_per_s.store(secs > 0 ? static_cast<double>(steps) / secs : 0.0);
      }
      if (i == sc.config().long_per_episode - 1) {
        // The episode's metrics rows reach the file before its last outcomes
        // are published: a checkpoint that counts the episode (taken when the
        // learner has both) never finds them missing after a kill.
        log->info("actor {} episode {}/{}: reward {:.4f}, mean sum utility {:.4g} bit/J, {:.0f} steps/s", cli.actor, e + 1,
                  cfg.episodes, metrics.episode_reward(), metrics.episode_mean_utility(), counters.steps_per_s.load());
        counters.last_episode_reward.store(metrics.episode_reward());
        counters.episodes_done.store(e + 1);
        metrics.end_episode(e);
      }
      write_outcome();
      msg::LongOutcome lo;
      lo.header(dds::make_header(cli.run_id, cli.actor, e, i, 0, ++seq_long_out));
      lo.airs_grid_index(grid_index);
      lo.airs_position_m(arr(st.airs.position));
      lo.g_last(g_at_start);
      lo.reward(long_reward);
      lo.episode_end(i == sc.config().long_per_episode - 1);
      w_long_out.write(lo);
      counters.published.fetch_add(1);
      last_long_reward = long_reward;
    }
  }
  // Let reliable writers deliver the last samples before leaving.
  for (auto* w : {w_outcome.get(), w_long_out.get()}) w->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(10, 0));
  counters.state.store(dds::kDone);
  heartbeat.publish_now();
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  auto pct_of = [](std::vector<double> v, double q) {
    if (v.empty()) return 0.0;
    const auto k = static_cast<std::size_t>(q * static_cast<double>(v.size() - 1));
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
    return v[k] / 1000.0;
  };
  auto pct = [&](double q) { return pct_of(decision_ns, q); };
  log->info("actor {}: done, {} steps in {:.2f} s ({:.0f} steps/s), decision latency p50 {:.1f} us p99 {:.1f} us, {} "
            "samples rejected, {} states sent again, peak RSS {} kB",
            cli.actor, steps, wall, steps / wall, pct(0.5), pct(0.99), rejects.total(), short_resent + long_resent,
            dds::peak_rss_kb());
  if (!cli.run_dir.empty()) {
    const auto num = [](double v) { return fmt::format("{}", v); };
    dds::write_summary((fs::path(cli.run_dir) / ("env_node_" + std::to_string(cli.actor) + "_summary.yaml")).string(),
                       {{"actor", std::to_string(cli.actor)},
                        {"steps", std::to_string(steps)},
                        {"wall_s", num(wall)},
                        {"steps_per_s", num(steps / wall)},
                        {"decision_latency_us", "{p50: " + num(pct(0.5)) + ", p90: " + num(pct(0.9)) + ", p99: " +
                                                    num(pct(0.99)) + ", max: " + num(pct(1.0)) + "}"},
                        {"agent_decide_us", "{p50: " + num(pct_of(agent_ns, 0.5)) + ", p99: " + num(pct_of(agent_ns, 0.99)) + "}"},
                        {"env_compute_us_mean", num(steps > 0 ? env_ns / 1000.0 / static_cast<double>(steps) : 0.0)},
                        {"short_states_resent", std::to_string(short_resent)},
                        {"long_states_resent", std::to_string(long_resent)},
                        {"repeated_answers", std::to_string(repeats)},
                        {"received", std::to_string(counters.received.load())}},
                       rejects);
  }
  return 0;
}

}  // namespace airs::env_node
