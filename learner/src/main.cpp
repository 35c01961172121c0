// learner: takes in every actor's step and long outcomes (learn::Intake: the
// sequence ledgers prove each arrived exactly once), checkpoints between
// episodes (learn::Checkpointer), and, when the launch file's agents are
// learned, trains them (learn::Trainer) and publishes versioned policy
// weights. This file only wires DDS to those cores (learn::Learner).
//
// DDS listeners validate each sample and take it in on their own thread, one
// input at a time under one mutex (learner.ingest: listener): the learner
// ingests, trains, publishes and checkpoints in arrival order (in lockstep
// with a policy lag, an input of an actor's next episode waits until its
// episode is complete: learn::EpisodeGate), so a checkpoint is always taken
// between two inputs. learner.ingest: queue, the reference, hands each sample
// to the main thread instead (one more thread wake-up per sample). The main
// thread serves checkpoint requests, the progress line and shutdown.
//
// Writing the weights from a listener adds no lock-order cycle: a listener
// holds Fast DDS's receive-side locks (its receiver's, its DataReader's)
// and then the ingest mutex and the weights writer's; no thread of Fast DDS
// 2.9 takes a writer's or its flow controller's locks and then waits for a
// receive-side lock of this participant's readers (the weights writer has no
// reader in this process), and this file never holds the ingest mutex while
// it creates or deletes an entity. Should the weights writer deadlock on its
// own (2.9.1's StatefulWriter::matched_reader_remove against the flow
// controller), the write blocks as it would on the main thread, and the
// heartbeat thread's watchdog ends the node after 60 s.
//
//   learner --config launch/local.yaml --actors 4 --run-dir runs/x
#include <atomic>
#include <exception>
#include <filesystem>
#include <mutex>
#include <thread>
#include <variant>

#include <CLI/CLI.hpp>
#include <yaml-cpp/yaml.h>

#include "airs/config/launch_file.hpp"
#include "airs/dds/node.hpp"
#include "airs/dds/validate.hpp"
#include "airs/env/config.hpp"
#include "airs/env/scenario.hpp"
#include "airs/learn/episode_gate.hpp"
#include "airs/learn/inference.hpp"
#include "airs/learn/learner.hpp"
#include "airs/learn/learning.hpp"
#include "airs/learn/trainer_node.hpp"

namespace {

namespace fs = std::filesystem;
namespace learn = airs::learn;
namespace msg = airs::msg;
using airs::dds::Channel;

struct Options {
  airs::dds::NodeCli cli;
  int actors = 1;
  bool resume = false;
};

using Event = std::variant<msg::StepOutcome, msg::ShortState, msg::LongOutcome, msg::LongState>;

learn::SampleKey key_of(const msg::SampleHeader& h) {
  return {h.actor_id(), h.seq(), h.episode(), h.long_index(), h.short_index()};
}

// A reliable reader of a data topic: admitted samples go to `deliver` (on the listener's thread).
template <typename T, typename PubSubType, typename Accept, typename Deliver>
std::unique_ptr<airs::dds::Reader<T, PubSubType>> make_reader(airs::dds::Participant& p, const char* topic, Accept& accept,
                                                              Deliver& deliver) {
  return std::make_unique<airs::dds::Reader<T, PubSubType>>(
      p, Channel::kData, topic, airs::dds::kReliableProfile, [&accept, &deliver, topic](T& s, const eprosima::fastdds::dds::SampleInfo&) {
        if (accept(s, topic)) deliver(Event(std::move(s)));
      });
}

int run(const Options& o) {
  const airs::dds::NodeCli& cli = o.cli;
  auto log = airs::dds::make_logger("learner", cli.run_dir);
  // Heartbeats ("starting") before the slow part (LibTorch, a checkpoint to
  // load): the launcher tells a node that is coming up from one that hangs.
  airs::dds::NodeCounters counters;
  auto part = airs::dds::make_participant(cli, "learner", airs::dds::kAllActorsPartition);
  airs::dds::HeartbeatPublisher heartbeat(*part, "learner", cli.run_id, 0, counters);
  const airs::env::Scenario sc(airs::env::load_scenario_file(cli.config, airs::dds::kLaunchSections));
  const YAML::Node root = airs::config::resolve_launch_file(cli.config);
  learn::Learner learner({cli.config, cli.run_dir, o.actors, o.resume}, root, sc, *log);
  const bool training = learner.training();
  if (!training && learner.config().nice_when_storing > 0) {
    const int n = airs::dds::lower_priority(learner.config().nice_when_storing);
    log->info("nothing to train: {} threads at niceness +{} (learner.nice_when_storing)", n,
              learner.config().nice_when_storing);
  }

  const airs::dds::Expected expect = airs::dds::expected_for(airs::env::sample_sizes(sc.config()), cli.run_id);
  airs::dds::RunControlListener control(*part, cli.run_id, "learner");
  airs::dds::RejectCounter rejects;
  std::mutex reject_mu;  // rejects is shared by the listener threads
  airs::dds::BlockingQueue<Event> events;
  std::optional<airs::dds::Writer<msg::PolicyWeights, msg::PolicyWeightsPubSubType>> w_weights;
  // Transient-local with the versions a lagging state may ask for (schedule.hpp).
  if (training) {
    w_weights.emplace(*part, Channel::kControl, airs::dds::kPolicyWeightsTopic, airs::dds::kWeightsProfile,
                      learn::weights_history_depth(learner.learning().policy_lag));
  }
  std::uint64_t weights_seq = 0;
  msg::PolicyWeights wmsg;
  auto write_weights = [&](const std::string& policy, std::uint64_t version, const std::string& blob) {
    wmsg.header(airs::dds::make_header(cli.run_id, 0, 0, 0, 0, ++weights_seq));
    wmsg.policy(policy);
    wmsg.version(version);
    wmsg.format(airs::tensors::kPolicyFormat);  // the blob is an airs-policy/2 network (inference.hpp)
    wmsg.blob().assign(blob.begin(), blob.end());
    wmsg.crc32(airs::dds::crc32_of(wmsg.blob()));
    w_weights->write(wmsg);
    counters.published.fetch_add(1);
  };
  auto publish = [&](const std::vector<learn::Publication>& pubs) {
    for (const auto& p : pubs) write_weights(p.policy, p.version, p.blob);
  };
  auto repair_for = [&](learn::WeightsRepair::StateKind kind, const msg::SampleHeader& h, std::uint64_t min_version) {
    for (const auto* held : learner.repair(kind, key_of(h), min_version, std::chrono::steady_clock::now())) {
      log->info("state {} of actor {} written again: {} weights version {} written again", h.seq(), h.actor_id(),
                held->policy, held->version);
      write_weights(held->policy, held->version, held->blob);
    }
  };
  auto accept = [&](const auto& s, const char* topic) {
    counters.received.fetch_add(1);
    airs::dds::Verdict v = airs::dds::check(s, expect);
    if (v.ok() && s.header().actor_id() >= static_cast<std::uint32_t>(o.actors)) {
      v = {airs::dds::Reject::kRange, "actor id " + std::to_string(s.header().actor_id()) + " not configured"};
    }
    if (!v.ok()) {
      std::lock_guard<std::mutex> lock(reject_mu);
      rejects.count(v.kind, topic, v.why, log.get());
      counters.rejected.store(rejects.total());
    }
    return v.ok();
  };

  // In lockstep with a policy lag the env may run into an episode before the
  // learner has all of the one before: its inputs wait (episode_gate.hpp).
  std::optional<learn::EpisodeGate<Event>> gate;
  if (learner.gated()) gate.emplace([&](std::uint32_t actor) { return learner.trainer()->episodes_complete(actor); });

  // The worker: DDS samples into the intake and the trainer, in arrival order.
  learn::ShortStepIn sin;
  learn::LongStepIn lin;
  std::vector<float> buf;
  auto handle = [&](Event& ev) {
    if (auto* s = std::get_if<msg::StepOutcome>(&ev)) {
      learn::short_state(s->workload_bits(), s->h_as(), s->h_ua(), s->prev_rate_bps(), s->airs_position_m(), sin.state);
      sin.action.assign(s->offload_ratio().begin(), s->offload_ratio().end());
      sin.action.insert(sin.action.end(), s->airs_phase().begin(), s->airs_phase().end());
      sin.reward = static_cast<float>(s->reward());
      sin.episode_end = s->episode_end();
      if (!learner.step_outcome(key_of(s->header()), sin)) return;  // a duplicate
    } else if (auto* st = std::get_if<msg::ShortState>(&ev)) {
      learn::short_state(st->workload_bits(), st->h_as(), st->h_ua(), st->prev_rate_bps(), st->airs_position_m(), buf);
      learner.short_state(key_of(st->header()), buf);
      repair_for(learn::WeightsRepair::StateKind::kShort, st->header(), st->min_policy_version());
    } else if (auto* lo = std::get_if<msg::LongOutcome>(&ev)) {
      lin.action = lo->airs_grid_index();
      lin.reward = static_cast<float>(lo->reward());
      lin.episode_end = lo->episode_end();
      if (!learner.long_outcome(key_of(lo->header()), lin)) return;
    } else if (auto* ls = std::get_if<msg::LongState>(&ev)) {
      learn::long_obs(sc, ls->airs_position_m(), ls->g_last().data(), ls->g_last().size(), buf);
      learner.long_state(key_of(ls->header()), buf);
      repair_for(learn::WeightsRepair::StateKind::kLong, ls->header(), ls->min_policy_version());
    }
    publish(learner.after_input(std::chrono::steady_clock::now()));
    if (counters.state.load() == airs::dds::kReady) counters.state.store(airs::dds::kRunning);
  };
  auto take_in = [&](Event& ev) {
    if (gate) {
      const auto& h = std::visit([](const auto& m) -> const msg::SampleHeader& { return m.header(); }, ev);
      if (!gate->admit(h.actor_id(), h.episode(), ev)) return;
    }
    handle(ev);
    if (gate) {
      while (auto next = gate->release()) handle(*next);
    }
  };

  // One input at a time, whichever thread delivers it: `ingest_mu` guards
  // the learner, the gate and `handled`. Closed at shutdown: later samples
  // are dropped (the final checkpoint holds what came before). An exception
  // of the cores (a full disk, say) closes it too and ends the node.
  std::mutex ingest_mu;
  bool ingest_open = true;
  std::exception_ptr ingest_error;
  std::atomic<bool> ingest_failed{false};
  std::uint64_t handled = 0;
  auto ingest = [&](Event& ev) {
    std::lock_guard<std::mutex> lock(ingest_mu);
    if (!ingest_open) return;
    try {
      take_in(ev);
      ++handled;
      if (gate) counters.lag.store(gate->held());
    } catch (...) {
      ingest_error = std::current_exception();
      ingest_open = false;
      ingest_failed.store(true);
    }
  };
  const bool in_listener = learner.config().ingest == learn::LearnerConfig::Ingest::kListener;
  auto deliver = [&](Event&& ev) {
    if (in_listener) {
      ingest(ev);
    } else {
      events.push(std::move(ev));
    }
  };

  publish(learner.current_publications());  // a restarted learner's newest weights, before any input
  auto r_out = make_reader<msg::StepOutcome, msg::StepOutcomePubSubType>(*part, airs::dds::kStepOutcomeTopic, accept, deliver);
  auto r_long = make_reader<msg::LongOutcome, msg::LongOutcomePubSubType>(*part, airs::dds::kLongOutcomeTopic, accept, deliver);
  // Successor states, needed only to train.
  auto r_short_state = training ? make_reader<msg::ShortState, msg::ShortStatePubSubType>(
                                      *part, airs::dds::kShortStateTopic, accept, deliver)
                                : nullptr;
  auto r_long_state = training ? make_reader<msg::LongState, msg::LongStatePubSubType>(
                                     *part, airs::dds::kLongStateTopic, accept, deliver)
                               : nullptr;

  log->info("waiting for {} actor(s){}", o.actors, learner.training_label());
  airs::dds::wait_until([&] { return r_out->matched() >= o.actors && r_long->matched() >= o.actors &&
                                     (!training || (r_short_state->matched() >= o.actors && r_long_state->matched() >= o.actors)) &&
                                     (!cli.wait_start || control.matched() >= 1); },
                        std::chrono::hours(24));
  if (!airs::dds::shutdown_requested()) counters.state.store(airs::dds::kReady);
  std::uint64_t seen_ckpt_requests = 0;
  const auto t0 = std::chrono::steady_clock::now();
  auto last_log = t0;
  while (!airs::dds::shutdown_requested() && !control.stopped() && !ingest_failed.load()) {
    if (in_listener) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    } else if (auto ev = events.pop(std::chrono::milliseconds(20))) {
      ingest(*ev);
      counters.lag.store(events.size());
    }
    if (control.checkpoints() != seen_ckpt_requests) {
      seen_ckpt_requests = control.checkpoints();
      std::lock_guard<std::mutex> lock(ingest_mu);
      learner.checkpoint();
    }
    const auto now = std::chrono::steady_clock::now();
    if (training && now - last_log > std::chrono::seconds(10)) {
      last_log = now;
      std::lock_guard<std::mutex> lock(ingest_mu);
      counters.steps.store(learner.trainer()->stats().short_transitions);
      log->info("{}", learn::progress_line(learner.trainer()->stats()));
    }
  }
  // What is queued already arrived: take it in before the final checkpoint.
  while (auto ev = events.pop(std::chrono::milliseconds(0))) ingest(*ev);
  std::unique_lock<std::mutex> closing(ingest_mu);
  ingest_open = false;
  if (ingest_error) std::rethrow_exception(ingest_error);
  if (learner.between_episodes(gate ? gate->held() : 0)) {
    learner.checkpoint();
  } else {
    log->warn("stopped inside an episode: {} keeps the state after episode {}",
              learner.checkpoints().ckpt_path().string(), learner.checkpoints().last_due_episodes());
  }
  counters.state.store(airs::dds::kDone);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!cli.run_dir.empty()) {
    airs::dds::write_summary((fs::path(cli.run_dir) / "learner_summary.yaml").string(), learner.summary_fields(wall),
                             rejects);
  }
  log->info("stopped: {} steps stored, {} events, {} samples rejected, peak RSS {} kB", learner.intake().total_steps(), handled,
            rejects.total(), airs::dds::peak_rss_kb());
  closing.unlock();  // before the readers go: a listener waiting for it returns
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"learner: sequence ledgers per actor, checkpoints, and (with learned agents) VAE pre-training, TD3/DDPG and "
               "DQN updates and versioned policy weights"};
  Options o;
  airs::dds::add_node_options(app, o.cli, /*with_actor=*/false);
  app.add_option("--actors", o.actors, "Number of env/agent actor pairs feeding this learner")->check(CLI::Range(1, 64));
  app.add_flag("--resume", o.resume, "Continue from <run-dir>/checkpoints/learner.ckpt");
  return airs::dds::node_main(app, argc, argv, "learner", [&] { return run(o); });
}
