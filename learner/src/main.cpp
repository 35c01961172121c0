// learner: ingests every actor's step and long outcomes into replay buffers
// (one per actor), proves by sequence numbers that each arrived exactly once,
// checkpoints, and, when the launch file's agents are learned, trains them
// (airs::learn::Trainer) and publishes versioned policy weights.
//
// DDS listeners only validate and queue; one worker thread ingests, trains,
// publishes and checkpoints in arrival order, so a checkpoint is always taken
// between two inputs.
//
//   learner --config launch/local.yaml --actors 4 --run-dir runs/x
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <numeric>
#include <sstream>
#include <variant>

#include <CLI/CLI.hpp>
#include <yaml-cpp/yaml.h>

#include "airs/config/launch_file.hpp"
#include "airs/dds/node.hpp"
#include "airs/dds/validate.hpp"
#include "airs/env/config.hpp"
#include "airs/env/scenario.hpp"
#include "airs/learn/learner_config.hpp"
#include "airs/learn/inference.hpp"
#include "airs/learn/learning.hpp"
#include "airs/learn/replay.hpp"
#include "airs/learn/trainer.hpp"
#include "airs/state/manifest.hpp"

namespace {

namespace fs = std::filesystem;
using airs::dds::Channel;

using airs::learn::LearnerConfig;

struct LongRecord {
  std::uint64_t seq;
  int episode, long_index, grid_index;
  float reward;
  bool episode_end;
};

class Learner {
 public:
  Learner(const airs::env::Scenario& sc, const LearnerConfig& cfg, int actors)
      : per_episode_(static_cast<std::uint64_t>(sc.config().short_per_long) * sc.config().long_per_episode),
        long_per_episode_(static_cast<std::uint64_t>(sc.config().long_per_episode)),
        k_(static_cast<std::size_t>(sc.num_ues())), m_(static_cast<std::size_t>(sc.ap_antennas())),
        na_(static_cast<std::size_t>(sc.airs_elements())) {
    const std::size_t obs_dim = k_ + 2 * na_ * m_ + 2 * na_ * k_ + k_;
    const std::size_t act_dim = k_ + na_;
    for (int a = 0; a < actors; ++a) {
      replay_.emplace(static_cast<std::uint32_t>(a), airs::learn::ActorReplay(obs_dim, act_dim, static_cast<std::size_t>(cfg.replay_capacity)));
    }
  }

  // Returns false for a duplicate (or an actor not configured).
  bool ingest(const airs::msg::StepOutcome& o) {
    const std::uint32_t actor = o.header().actor_id();
    auto it = replay_.find(actor);
    if (it == replay_.end()) return false;
    if (!ledger_.record(actor, o.header().seq())) return false;  // duplicate: never stored twice
    rec_.seq = o.header().seq();
    rec_.episode = o.header().episode();
    rec_.long_index = o.header().long_index();
    rec_.short_index = o.header().short_index();
    rec_.obs.clear();
    rec_.obs.insert(rec_.obs.end(), o.workload_bits().begin(), o.workload_bits().end());
    rec_.obs.insert(rec_.obs.end(), o.h_as().begin(), o.h_as().end());
    rec_.obs.insert(rec_.obs.end(), o.h_ua().begin(), o.h_ua().end());
    rec_.obs.insert(rec_.obs.end(), o.prev_rate_bps().begin(), o.prev_rate_bps().end());
    rec_.action.clear();
    rec_.action.insert(rec_.action.end(), o.offload_ratio().begin(), o.offload_ratio().end());
    rec_.action.insert(rec_.action.end(), o.airs_phase().begin(), o.airs_phase().end());
    rec_.reward = static_cast<float>(o.reward());
    rec_.episode_end = o.episode_end();
    it->second.push(rec_);
    return true;
  }

  bool ingest(const airs::msg::LongOutcome& o) {
    const std::uint32_t actor = o.header().actor_id();
    if (replay_.count(actor) == 0 || !long_ledger_.record(actor, o.header().seq())) return false;
    long_[actor].push_back({o.header().seq(), o.header().episode(), o.header().long_index(), o.airs_grid_index(),
                            static_cast<float>(o.reward()), o.episode_end()});
    return true;
  }

  // Episodes whose every short and long outcome has arrived, per actor (index
  // = actor id) and over all actors.
  std::vector<std::uint64_t> episodes_per_actor() const {
    std::vector<std::uint64_t> n;
    for (const auto& kv : replay_) {
      n.push_back(std::min(ledger_.counts(kv.first).unique / per_episode_, long_ledger_.counts(kv.first).unique / long_per_episode_));
    }
    return n;
  }
  std::uint64_t episodes_done() const {
    const auto per = episodes_per_actor();
    return std::accumulate(per.begin(), per.end(), std::uint64_t{0});
  }
  // Whether every actor's outcomes so far make whole episodes.
  bool at_episode_boundary() const {
    for (const auto& kv : replay_) {
      const auto s = ledger_.counts(kv.first).unique, l = long_ledger_.counts(kv.first).unique;
      if (s % per_episode_ != 0 || l % long_per_episode_ != 0 || s / per_episode_ != l / long_per_episode_) return false;
    }
    return true;
  }

  std::vector<std::uint8_t> serialise() const {
    std::vector<std::uint8_t> out;
    ledger_.save(out);
    long_ledger_.save(out);
    const std::uint64_t n = replay_.size();
    out.insert(out.end(), reinterpret_cast<const std::uint8_t*>(&n), reinterpret_cast<const std::uint8_t*>(&n) + 8);
    for (const auto& [actor, r] : replay_) {
      out.insert(out.end(), reinterpret_cast<const std::uint8_t*>(&actor), reinterpret_cast<const std::uint8_t*>(&actor) + 4);
      r.save(out);
    }
    return out;
  }

  void restore(const std::vector<std::uint8_t>& bytes) {
    const std::uint8_t* p = bytes.data();
    const std::uint8_t* end = p + bytes.size();
    ledger_.load(p, end);
    long_ledger_.load(p, end);
    std::uint64_t n = 0;
    if (end - p < 8) throw std::runtime_error("checkpoint truncated");
    std::memcpy(&n, p, 8);
    p += 8;
    for (std::uint64_t i = 0; i < n; ++i) {
      std::uint32_t actor = 0;
      if (end - p < 4) throw std::runtime_error("checkpoint truncated");
      std::memcpy(&actor, p, 4);
      p += 4;
      auto it = replay_.find(actor);
      if (it == replay_.end()) throw std::runtime_error("checkpoint has actor " + std::to_string(actor) + ", not configured");
      it->second.load(p, end);
    }
  }

  // The per-actor YAML list (starting on a new line).
  void write_summary(std::ostream& f) const {
    f << "\n";
    for (const auto& [actor, r] : replay_) {
      const auto c = ledger_.counts(actor);
      const auto lc = long_ledger_.counts(actor);
      f << "  - actor: " << actor << "\n    step_outcomes: {received: " << c.received << ", unique: " << c.unique
        << ", duplicates: " << c.duplicates << ", max_seq: " << c.max_seq << ", missing: " << c.missing << "}\n"
        << "    long_outcomes: {received: " << lc.received << ", unique: " << lc.unique << ", duplicates: " << lc.duplicates
        << ", max_seq: " << lc.max_seq << ", missing: " << lc.missing << "}\n"
        << "    replay: {steps: " << r.steps() << ", transitions: " << r.transitions() << ", capacity: " << r.capacity()
        << ", obs_dim: " << r.obs_dim() << ", act_dim: " << r.act_dim() << "}\n";
    }
  }

  std::uint64_t total_steps() const {
    std::uint64_t n = 0;
    for (const auto& kv : replay_) n += ledger_.counts(kv.first).unique;
    return n;
  }

 private:
  std::uint64_t per_episode_, long_per_episode_;
  std::size_t k_, m_, na_;
  std::map<std::uint32_t, airs::learn::ActorReplay> replay_;
  std::map<std::uint32_t, std::vector<LongRecord>> long_;
  airs::learn::SeqLedger ledger_, long_ledger_;
  airs::learn::StepRecord rec_;
};

struct Options {
  airs::dds::NodeCli cli;
  int actors = 1;
  bool resume = false;
};

using Event = std::variant<airs::msg::StepOutcome, airs::msg::ShortState, airs::msg::LongOutcome, airs::msg::LongState>;

// Checkpoint payload: the replay/ledger bytes, then the trainer's (if any).
std::vector<std::uint8_t> pack(const std::vector<std::uint8_t>& replay, const std::string& trainer) {
  std::vector<std::uint8_t> out;
  const std::uint64_t n = replay.size();
  out.insert(out.end(), reinterpret_cast<const std::uint8_t*>(&n), reinterpret_cast<const std::uint8_t*>(&n) + 8);
  out.insert(out.end(), replay.begin(), replay.end());
  out.insert(out.end(), trainer.begin(), trainer.end());
  return out;
}

std::string percent(double part, double whole) { return whole > 0 ? fmt::format("{:.1f}", 100.0 * part / whole) : "0"; }

double median(std::vector<float> v) {
  if (v.empty()) return 0.0;
  const auto k = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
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
  const LearnerConfig cfg =
      airs::learn::parse_learner_config(airs::config::child_or_null(root, "learner"), airs::learn::short_state_dim(sc));
  const bool train_short = airs::learn::short_learned(root), train_long = airs::learn::long_learned(root);
  const bool training = train_short || train_long;
  if (!training && cfg.nice_when_storing > 0) {
    const int n = airs::dds::lower_priority(cfg.nice_when_storing);
    log->info("nothing to train: {} threads at niceness +{} (learner.nice_when_storing)", n, cfg.nice_when_storing);
  }
  Learner learner(sc, cfg, o.actors);
  const fs::path ckpt_dir = cli.run_dir.empty() ? fs::path() : fs::path(cli.run_dir) / "checkpoints";
  const std::string ckpt = cli.run_dir.empty() ? std::string() : (ckpt_dir / "learner.ckpt").string();
  std::unique_ptr<airs::learn::Trainer> trainer;
  airs::learn::LearningConfig lcfg;
  if (training) {
    airs::learn::set_torch_threads(1);
    if (cfg.blas_threads > 0 && !airs::learn::set_blas_threads(cfg.blas_threads)) {
      log->warn("learner.blas_threads: the BLAS is not OpenBLAS; left as it is");
    }
    lcfg = airs::learn::parse_learning_config(airs::config::child_or_null(root, "learning"), sc);
    const fs::path store = cli.run_dir.empty() ? fs::temp_directory_path() / ("airs_learner_" + std::to_string(::getpid()))
                                               : fs::path(cli.run_dir) / "learner";
    trainer = std::make_unique<airs::learn::Trainer>(lcfg, sc, train_short, train_long, store.string(), o.resume);
  }
  // The run this learner's checkpoints belong to (airs_launch --resume and a
  // resumed learner compare it).
  const airs::state::RunIdentity identity{
      airs::state::config_fingerprint_of_text(airs::state::read_file(cli.config), cli.config), o.actors,
      airs::state::mode_of(root)};
  std::uint64_t episodes_done = 0;
  if (o.resume) {
    if (ckpt.empty()) {
      log->error("--resume: no checkpoint (no --run-dir)");
      return 1;
    }
    // Nothing is trusted unverified: the manifest, learner.ckpt and the VAE
    // store it lists (airs_launch checked them too; this learner may have been
    // started by hand).
    const airs::state::CheckpointManifest manifest = *airs::state::read_verified_manifest(cli.run_dir);
    if (manifest.source.extension() == ".tmp") {
      // The checkpoint a kill interrupted between its two renames: finish it.
      fs::rename(manifest.source, ckpt_dir / "learner.yaml");
      log->warn("{}: the manifest of learner.ckpt, renamed into place", manifest.source.string());
    }
    const std::string other = airs::state::identity_mismatch(manifest.run, identity, root, std::nullopt);
    if (!other.empty()) {
      log->error("--resume: {}", other);
      return 2;
    }
    const std::vector<std::uint8_t> bytes = airs::learn::read_checkpoint(ckpt);
    std::uint64_t n = 0;
    if (bytes.size() < 8) throw std::runtime_error("checkpoint truncated");
    std::memcpy(&n, bytes.data(), 8);
    if (bytes.size() < 8 + n) throw std::runtime_error("checkpoint truncated");
    learner.restore(std::vector<std::uint8_t>(bytes.begin() + 8, bytes.begin() + 8 + static_cast<std::ptrdiff_t>(n)));
    const std::string rest(bytes.begin() + 8 + static_cast<std::ptrdiff_t>(n), bytes.end());
    if (trainer) {
      trainer->load(rest);
    } else if (!rest.empty()) {
      throw std::runtime_error("checkpoint holds a trainer but no policy of this launch file is learned");
    }
    episodes_done = learner.episodes_done();
    if (episodes_done != manifest.episodes_done || learner.total_steps() != manifest.steps) {
      throw airs::state::StateError(ckpt + ": holds " + std::to_string(episodes_done) + " episodes and " +
                                    std::to_string(learner.total_steps()) + " steps, its manifest " +
                                    std::to_string(manifest.episodes_done) + " and " + std::to_string(manifest.steps));
    }
    log->info("resumed from {} ({} steps, {} episodes)", ckpt, learner.total_steps(), episodes_done);
  }

  const airs::dds::Expected expect = airs::dds::expected_for(sc, cli.run_id);
  const std::uint64_t per_episode = static_cast<std::uint64_t>(sc.config().short_per_long) * sc.config().long_per_episode;
  auto short_step = [&](const airs::msg::SampleHeader& h) {
    return static_cast<std::uint64_t>(h.episode()) * per_episode +
           static_cast<std::uint64_t>(h.long_index()) * sc.config().short_per_long + h.short_index();
  };
  auto long_step = [&](const airs::msg::SampleHeader& h) {
    return static_cast<std::uint64_t>(h.episode()) * sc.config().long_per_episode + h.long_index();
  };

  airs::dds::RunControlListener control(*part, cli.run_id, "learner");
  airs::dds::RejectCounter rejects;
  std::mutex reject_mu;  // rejects is shared by the listener threads
  airs::dds::BlockingQueue<Event> events;
  std::optional<airs::dds::Writer<airs::msg::PolicyWeights, airs::msg::PolicyWeightsPubSubType>> w_weights;
  if (training) w_weights.emplace(*part, Channel::kControl, airs::dds::kPolicyWeightsTopic, airs::dds::kWeightsProfile);
  std::uint64_t weights_seq = 0, last_ckpt_episodes = episodes_done;
  double ckpt_ms_total = 0.0;
  std::uint64_t ckpts_written = 0;
  std::chrono::steady_clock::time_point last_ckpt_at{};  // long ago: the first episode is checkpointed
  airs::msg::PolicyWeights wmsg;

  // learner.ckpt and its manifest learner.yaml (with the CRC-32 of each file
  // the checkpoint needs) are both written and synced before either is
  // renamed into place: a full disk leaves the previous pair, and a kill
  // between the renames leaves a learner.yaml.tmp that readers take.
  auto checkpoint = [&] {
    if (ckpt.empty()) return;
    const auto t0 = std::chrono::steady_clock::now();
    fs::create_directories(ckpt_dir);
    airs::state::CheckpointManifest manifest;
    if (airs::learn::StateStore* store = trainer ? trainer->store() : nullptr) {
      store->sync();
      manifest.files.push_back({fs::path(store->path()).lexically_relative(cli.run_dir).string(), store->bytes(),
                                store->crc(), /*prefix=*/true});
    }
    airs::state::AtomicFile file(ckpt);
    airs::learn::write_checkpoint(file, pack(learner.serialise(), trainer ? trainer->save() : std::string()));
    manifest.files.insert(manifest.files.begin(), {"checkpoints/learner.ckpt", file.bytes(), file.crc(), false});
    manifest.episodes_done = learner.episodes_done();
    manifest.episodes_per_actor = learner.episodes_per_actor();
    manifest.steps = learner.total_steps();
    manifest.run = identity;
    airs::state::AtomicFile meta(ckpt_dir / "learner.yaml");
    meta.write(manifest.to_text());
    file.sync();
    meta.sync();
    file.commit();
    meta.commit();
    last_ckpt_at = std::chrono::steady_clock::now();
    ckpt_ms_total += std::chrono::duration<double, std::milli>(last_ckpt_at - t0).count();
    ++ckpts_written;
  };
  auto publish = [&](const std::vector<airs::learn::Publication>& pubs) {
    for (const auto& p : pubs) {
      wmsg.header(airs::dds::make_header(cli.run_id, 0, 0, 0, 0, ++weights_seq));
      wmsg.policy(p.policy);
      wmsg.version(p.version);
      wmsg.format(airs::learn::kMlpFormat);  // the blob is an airs-mlp/1 network (inference.hpp)
      wmsg.blob().assign(p.blob.begin(), p.blob.end());
      wmsg.crc32(airs::dds::crc32_of(wmsg.blob()));
      w_weights->write(wmsg);
      counters.published.fetch_add(1);
    }
  };
  auto reject = [&](const airs::dds::Verdict& v, const char* topic) {
    std::lock_guard<std::mutex> lock(reject_mu);
    rejects.count(v.kind, topic, v.why, log.get());
    counters.rejected.store(rejects.total());
  };
  auto accept = [&](const auto& s, const char* topic) {
    counters.received.fetch_add(1);
    airs::dds::Verdict v = airs::dds::check(s, expect);
    if (v.ok() && s.header().actor_id() >= static_cast<std::uint32_t>(o.actors)) {
      v = {airs::dds::Reject::kRange, "actor id " + std::to_string(s.header().actor_id()) + " not configured"};
    }
    if (!v.ok()) reject(v, topic);
    return v.ok();
  };

  // The worker: everything that touches the learner and the trainer.
  airs::learn::ShortStepIn sin;
  airs::learn::LongStepIn lin;
  std::vector<float> buf;
  auto handle = [&](Event& ev) {
    if (auto* s = std::get_if<airs::msg::StepOutcome>(&ev)) {
      if (!learner.ingest(*s)) return;  // a duplicate
      if (trainer) {
        sin.actor = s->header().actor_id();
        sin.step = short_step(s->header());
        airs::learn::short_state(s->workload_bits(), s->h_as(), s->h_ua(), s->prev_rate_bps(), s->airs_position_m(), sin.state);
        sin.action.assign(s->offload_ratio().begin(), s->offload_ratio().end());
        sin.action.insert(sin.action.end(), s->airs_phase().begin(), s->airs_phase().end());
        sin.reward = static_cast<float>(s->reward());
        sin.episode_end = s->episode_end();
        trainer->on_step_outcome(sin);
      }
    } else if (auto* st = std::get_if<airs::msg::ShortState>(&ev)) {
      airs::learn::short_state(st->workload_bits(), st->h_as(), st->h_ua(), st->prev_rate_bps(), st->airs_position_m(), buf);
      trainer->on_short_state(st->header().actor_id(), short_step(st->header()), buf);
    } else if (auto* lo = std::get_if<airs::msg::LongOutcome>(&ev)) {
      if (!learner.ingest(*lo)) return;
      if (trainer) {
        lin.actor = lo->header().actor_id();
        lin.step = long_step(lo->header());
        lin.action = lo->airs_grid_index();
        lin.reward = static_cast<float>(lo->reward());
        lin.episode_end = lo->episode_end();
        trainer->on_long_outcome(lin);
      }
    } else if (auto* ls = std::get_if<airs::msg::LongState>(&ev)) {
      airs::learn::long_obs(sc, ls->airs_position_m(), ls->g_last().data(), ls->g_last().size(), buf);
      trainer->on_long_state(ls->header().actor_id(), long_step(ls->header()), buf);
    }
    if (trainer) publish(trainer->take_publications());
    // Checkpoint once every actor's episode has fully arrived (both of its
    // terminal outcomes): the state between two episodes.
    if (learner.episodes_done() != episodes_done) {
      episodes_done = learner.episodes_done();
      if (cfg.checkpoint_every_episodes > 0 &&
          episodes_done - last_ckpt_episodes >= static_cast<std::uint64_t>(cfg.checkpoint_every_episodes) &&
          std::chrono::duration<double>(std::chrono::steady_clock::now() - last_ckpt_at).count() >=
              cfg.checkpoint_min_interval_s) {
        last_ckpt_episodes = episodes_done;
        checkpoint();
      }
    }
    if (counters.state.load() == airs::dds::kReady) counters.state.store(airs::dds::kRunning);
  };

  airs::dds::Reader<airs::msg::StepOutcome, airs::msg::StepOutcomePubSubType> r_out(
      *part, Channel::kData, airs::dds::kStepOutcomeTopic, airs::dds::kReliableProfile,
      [&](airs::msg::StepOutcome& s, const eprosima::fastdds::dds::SampleInfo&) {
        if (accept(s, airs::dds::kStepOutcomeTopic)) events.push(std::move(s));
      });
  airs::dds::Reader<airs::msg::LongOutcome, airs::msg::LongOutcomePubSubType> r_long(
      *part, Channel::kData, airs::dds::kLongOutcomeTopic, airs::dds::kReliableProfile,
      [&](airs::msg::LongOutcome& s, const eprosima::fastdds::dds::SampleInfo&) {
        if (accept(s, airs::dds::kLongOutcomeTopic)) events.push(std::move(s));
      });
  // Successor states, needed only to train.
  std::optional<airs::dds::Reader<airs::msg::ShortState, airs::msg::ShortStatePubSubType>> r_short_state;
  std::optional<airs::dds::Reader<airs::msg::LongState, airs::msg::LongStatePubSubType>> r_long_state;
  if (training) {
    r_short_state.emplace(*part, Channel::kData, airs::dds::kShortStateTopic, airs::dds::kReliableProfile,
                          [&](airs::msg::ShortState& s, const eprosima::fastdds::dds::SampleInfo&) {
                            if (accept(s, airs::dds::kShortStateTopic)) events.push(std::move(s));
                          });
    r_long_state.emplace(*part, Channel::kData, airs::dds::kLongStateTopic, airs::dds::kReliableProfile,
                         [&](airs::msg::LongState& s, const eprosima::fastdds::dds::SampleInfo&) {
                           if (accept(s, airs::dds::kLongStateTopic)) events.push(std::move(s));
                         });
  }
  if (trainer) publish(trainer->current_publications());  // a restarted learner's newest weights

  log->info("waiting for {} actor(s){}", o.actors,
            training ? fmt::format(" (training{}{})", train_short ? " short " + lcfg.short_algorithm + "-vae" : "",
                                   train_long ? " long dqn" : "")
                     : "");
  airs::dds::wait_until([&] { return r_out.matched() >= o.actors && r_long.matched() >= o.actors &&
                                     (!training || (r_short_state->matched() >= o.actors && r_long_state->matched() >= o.actors)) &&
                                     (!cli.wait_start || control.matched() >= 1); },
                        std::chrono::hours(24));
  if (!airs::dds::shutdown_requested()) counters.state.store(airs::dds::kReady);
  std::uint64_t seen_ckpt_requests = 0, handled = 0;
  const auto t0 = std::chrono::steady_clock::now();
  auto last_log = t0;
  while (!airs::dds::shutdown_requested() && !control.stopped()) {
    auto ev = events.pop(std::chrono::milliseconds(20));
    if (ev) {
      handle(*ev);
      ++handled;
      counters.lag.store(events.size());
    }
    if (control.checkpoints() != seen_ckpt_requests) {
      seen_ckpt_requests = control.checkpoints();
      checkpoint();
    }
    const auto now = std::chrono::steady_clock::now();
    if (trainer && now - last_log > std::chrono::seconds(10)) {
      last_log = now;
      const auto& st = trainer->stats();
      counters.steps.store(st.short_transitions);
      log->info("{} short / {} long transitions, {} / {} updates, critic loss {:.4g}, q {:.4g}, dqn loss {:.4g}",
                st.short_transitions, st.long_transitions, st.short_updates, st.long_updates, st.last_critic_loss,
                st.last_q, st.last_dqn_loss);
    }
  }
  // What is queued already arrived: take it in before the final checkpoint.
  while (auto ev = events.pop(std::chrono::milliseconds(0))) handle(*ev);
  if (learner.at_episode_boundary()) {
    checkpoint();
  } else {
    log->warn("stopped inside an episode: {} keeps the state after episode {}", ckpt, last_ckpt_episodes);
  }
  counters.state.store(airs::dds::kDone);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!cli.run_dir.empty()) {
    std::ostringstream actors;
    learner.write_summary(actors);
    std::vector<std::pair<std::string, std::string>> fields = {
        {"actors", actors.str()},
        {"checkpoints", fmt::format("{{written: {}, ms_total: {:.1f}}}", ckpts_written, ckpt_ms_total)}};
    if (trainer) {
      const auto& st = trainer->stats();
      const auto num = [](double v) { return fmt::format("{}", v); };
      fields.push_back({"training", fmt::format(
          "\n  short_transitions: {}\n  long_transitions: {}\n  short_updates: {}\n  long_updates: {}\n"
          "  encoder_trained: {}\n  vae_pretrain_s: {}\n  vae_loss_first_epoch: {}\n  vae_loss_last_epoch: {}\n"
          "  update_ms_mean: {}\n  td3_update_ms_median: {}\n  dqn_update_ms_median: {}\n  update_share_percent: {}\n  publish_ms_total: {}\n  checkpoint_ms_total: {}\n"
          "  wall_s: {}\n  last_critic_loss: {}\n  last_actor_loss: {}\n  last_dqn_loss: {}\n"
          "  reward_shift: {}\n  reward_scale: {}\n  long_reward_shift: {}\n  long_reward_scale: {}",
          st.short_transitions, st.long_transitions, st.short_updates, st.long_updates, st.encoder_trained ? "true" : "false",
          num(st.pretrain_s), num(st.vae_first_loss), num(st.vae_last_loss),
          num(st.short_updates + st.long_updates > 0 ? st.update_ms_total / static_cast<double>(st.short_updates + st.long_updates) : 0.0),
          num(median(st.short_update_ms)), num(median(st.long_update_ms)),
          percent(st.update_ms_total / 1000.0, wall), num(st.publish_ms_total), num(ckpt_ms_total), num(wall),
          num(st.last_critic_loss), num(st.last_actor_loss), num(st.last_dqn_loss), num(st.reward_shift),
          num(st.reward_scale), num(st.long_reward_shift), num(st.long_reward_scale))});
    }
    airs::dds::write_summary((fs::path(cli.run_dir) / "learner_summary.yaml").string(), fields, rejects);
  }
  log->info("stopped: {} steps stored, {} events, {} samples rejected, peak RSS {} kB", learner.total_steps(), handled,
            rejects.total(), airs::dds::peak_rss_kb());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"learner: replay buffers per actor, checkpoints, and (with learned agents) VAE pre-training, TD3/DDPG and DQN "
               "updates and versioned policy weights"};
  Options o;
  airs::dds::add_node_options(app, o.cli, /*with_actor=*/false);
  app.add_option("--actors", o.actors, "Number of env/agent actor pairs feeding this learner")->check(CLI::Range(1, 64));
  app.add_flag("--resume", o.resume, "Continue from <run-dir>/checkpoints/learner.ckpt");
  return airs::dds::node_main(app, argc, argv, "learner", [&] { return run(o); });
}
