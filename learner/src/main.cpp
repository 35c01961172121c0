// learner: ingests every actor's step and long outcomes into replay buffers
// (one per actor), proves by sequence numbers that each arrived exactly once,
// checkpoints, and (with learning on) trains and publishes policy weights.
//
//   learner --config launch/local.yaml --actors 4 --run-dir runs/x
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>

#include <CLI/CLI.hpp>
#include <yaml-cpp/yaml.h>

#include "airs/dds/node.hpp"
#include "airs/dds/validate.hpp"
#include "airs/env/config.hpp"
#include "airs/env/scenario.hpp"
#include "airs/env/yaml_reader.hpp"
#include "airs/learn/replay.hpp"

namespace {

namespace fs = std::filesystem;
using airs::dds::Channel;

struct LearnerConfig {
  int replay_capacity = 10000;        // steps per actor (paper: 10 000)
  int checkpoint_every_episodes = 1;  // 0: only at the end
};

LearnerConfig parse_config(const std::string& file) {
  LearnerConfig c;
  YAML::Node root = YAML::LoadFile(file);
  airs::env::YamlReader r(root["learner"], "learner");
  r.read("replay_capacity", c.replay_capacity);
  r.read("checkpoint_every_episodes", c.checkpoint_every_episodes);
  r.finish();
  if (c.replay_capacity < 1) r.fail("replay_capacity", "must be >= 1");
  if (c.checkpoint_every_episodes < 0) r.fail("checkpoint_every_episodes", "must be >= 0");
  return c;
}

struct LongRecord {
  std::uint64_t seq;
  int episode, long_index, grid_index;
  float reward;
  bool episode_end;
};

class Learner {
 public:
  Learner(const airs::env::Scenario& sc, const LearnerConfig& cfg, int actors)
      : k_(static_cast<std::size_t>(sc.num_ues())), m_(static_cast<std::size_t>(sc.ap_antennas())),
        na_(static_cast<std::size_t>(sc.airs_elements())) {
    const std::size_t obs_dim = k_ + 2 * na_ * m_ + 2 * na_ * k_ + k_;
    const std::size_t act_dim = k_ + na_;
    for (int a = 0; a < actors; ++a) {
      replay_.emplace(static_cast<std::uint32_t>(a), airs::learn::ActorReplay(obs_dim, act_dim, static_cast<std::size_t>(cfg.replay_capacity)));
    }
  }

  // Returns true if the outcome ended an episode.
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
    return o.episode_end();
  }

  void ingest(const airs::msg::LongOutcome& o) {
    const std::uint32_t actor = o.header().actor_id();
    if (!long_ledger_.record(actor, o.header().seq())) return;
    long_[actor].push_back({o.header().seq(), o.header().episode(), o.header().long_index(), o.airs_grid_index(),
                            static_cast<float>(o.reward()), o.episode_end()});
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

int run(const Options& o) {
  const airs::dds::NodeCli& cli = o.cli;
  auto log = airs::dds::make_logger("learner", cli.run_dir);
  const airs::env::Scenario sc(airs::env::load_scenario_file(cli.config, airs::dds::kLaunchSections));
  const LearnerConfig cfg = parse_config(cli.config);
  Learner learner(sc, cfg, o.actors);
  const fs::path ckpt_dir = cli.run_dir.empty() ? fs::path() : fs::path(cli.run_dir) / "checkpoints";
  const std::string ckpt = cli.run_dir.empty() ? std::string() : (ckpt_dir / "learner.ckpt").string();
  if (o.resume) {
    if (ckpt.empty() || !fs::exists(ckpt)) {
      log->error("--resume: no checkpoint at {}", ckpt.empty() ? "(no --run-dir)" : ckpt);
      return 1;
    }
    learner.restore(airs::learn::read_checkpoint(ckpt));
    log->info("resumed from {} ({} steps)", ckpt, learner.total_steps());
  }

  const airs::dds::Expected expect = airs::dds::expected_for(sc, cli.run_id);

  airs::dds::NodeCounters counters;
  auto part = airs::dds::make_participant(cli, "learner", airs::dds::kAllActorsPartition);
  airs::dds::HeartbeatPublisher heartbeat(*part, "learner", cli.run_id, 0, counters);
  airs::dds::RunControlListener control(*part, cli.run_id, "learner");
  airs::dds::RejectCounter rejects;
  std::mutex mu;
  std::uint64_t episodes_done = 0, last_ckpt_episodes = 0;
  bool want_ckpt = false;

  auto checkpoint = [&] {
    if (ckpt.empty()) return;
    fs::create_directories(ckpt_dir);
    std::vector<std::uint8_t> bytes;
    {
      std::lock_guard<std::mutex> lock(mu);
      bytes = learner.serialise();
    }
    airs::learn::write_checkpoint(ckpt, bytes);
  };

  airs::dds::Reader<airs::msg::StepOutcome, airs::msg::StepOutcomePubSubType> r_out(
      *part, Channel::kData, airs::dds::kStepOutcomeTopic, airs::dds::kReliableProfile,
      [&](airs::msg::StepOutcome& s, const eprosima::fastdds::dds::SampleInfo&) {
        counters.received.fetch_add(1);
        const airs::dds::Verdict v = airs::dds::check(s, expect);
        std::lock_guard<std::mutex> lock(mu);
        if (!v.ok() || s.header().actor_id() >= static_cast<std::uint32_t>(o.actors)) {
          rejects.count(v.ok() ? airs::dds::Reject::kRange : v.kind, airs::dds::kStepOutcomeTopic,
                        v.ok() ? "actor id " + std::to_string(s.header().actor_id()) + " not configured" : v.why, log.get());
          counters.rejected.store(rejects.total());
          return;
        }
        if (learner.ingest(s)) {
          ++episodes_done;
          if (cfg.checkpoint_every_episodes > 0 && episodes_done - last_ckpt_episodes >= static_cast<std::uint64_t>(cfg.checkpoint_every_episodes)) {
            last_ckpt_episodes = episodes_done;
            want_ckpt = true;
          }
        }
        if (counters.state.load() == airs::dds::kReady) counters.state.store(airs::dds::kRunning);
      });
  airs::dds::Reader<airs::msg::LongOutcome, airs::msg::LongOutcomePubSubType> r_long(
      *part, Channel::kData, airs::dds::kLongOutcomeTopic, airs::dds::kReliableProfile,
      [&](airs::msg::LongOutcome& s, const eprosima::fastdds::dds::SampleInfo&) {
        std::lock_guard<std::mutex> lock(mu);
        if (airs::dds::admit(s, expect, nullptr, rejects, counters, airs::dds::kLongOutcomeTopic, log.get())) learner.ingest(s);
      });

  log->info("waiting for {} actor(s)", o.actors);
  airs::dds::wait_until([&] { return r_out.matched() >= o.actors && r_long.matched() >= o.actors &&
                                     (!cli.wait_start || control.matched() >= 1); },
                        std::chrono::hours(24));
  if (!airs::dds::shutdown_requested()) counters.state.store(airs::dds::kReady);
  std::uint64_t seen_ckpt_requests = 0;
  while (!airs::dds::shutdown_requested() && !control.stopped()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    bool now = false;
    {
      std::lock_guard<std::mutex> lock(mu);
      now = want_ckpt;
      want_ckpt = false;
    }
    if (control.checkpoints() != seen_ckpt_requests) {
      seen_ckpt_requests = control.checkpoints();
      now = true;
    }
    if (now) checkpoint();
  }
  checkpoint();
  counters.state.store(airs::dds::kDone);
  if (!cli.run_dir.empty()) {
    std::lock_guard<std::mutex> lock(mu);
    std::ostringstream actors;
    learner.write_summary(actors);
    airs::dds::write_summary((fs::path(cli.run_dir) / "learner_summary.yaml").string(), {{"actors", actors.str()}},
                             rejects);
  }
  log->info("stopped: {} steps stored, {} samples rejected, peak RSS {} kB", learner.total_steps(), rejects.total(),
            airs::dds::peak_rss_kb());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"learner: replay buffers per actor, checkpoints, and (with learning) TD3/DQN updates and policy weights"};
  Options o;
  airs::dds::add_node_options(app, o.cli, /*with_actor=*/false);
  app.add_option("--actors", o.actors, "Number of env/agent actor pairs feeding this learner")->check(CLI::Range(1, 64));
  app.add_flag("--resume", o.resume, "Continue from <run-dir>/checkpoints/learner.ckpt");
  return airs::dds::node_main(app, argc, argv, "learner", [&] { return run(o); });
}
