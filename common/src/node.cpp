#include "airs/dds/node.hpp"

#include <filesystem>

#include <spdlog/cfg/env.h>
#include <spdlog/sinks/basic_file_sink.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <system_error>

#include "airs/config/error.hpp"
#include "airs/config/exit_codes.hpp"
#include "airs/dds/validate.hpp"
#include "airs/state/files.hpp"

namespace airs::dds {

namespace fs = std::filesystem;

void add_node_options(CLI::App& app, NodeCli& cli, bool with_actor) {
  app.add_option("--config", cli.config, "Launch YAML (scenario: and this node's section)")->required()->check(CLI::ExistingFile);
  app.add_option("--run-dir", cli.run_dir, "Run directory for logs and outputs");
  app.add_option("--domain", cli.domain, "DDS domain id")->check(CLI::Range(0, 232));
  app.add_option("--run-id", cli.run_id, "Run id carried by every sample; samples of other runs are dropped");
  if (with_actor) app.add_option("--actor", cli.actor, "Actor id (env/agent pair)");
  app.add_option("--profiles", cli.profiles, "Fast DDS XML profiles (default: dds_profiles.xml next to --config)");
  app.add_option("--participant-profile", cli.participant_profile, "Participant profile name in the XML");
  app.add_flag("--wait-start", cli.wait_start, "Wait for RUN_START on airs/run_control before running");
}

std::shared_ptr<spdlog::logger> make_logger(const std::string& name, const std::string& run_dir) {
  std::vector<spdlog::sink_ptr> sinks{std::make_shared<spdlog::sinks::stderr_color_sink_mt>()};
  if (!run_dir.empty()) {
    fs::create_directories(fs::path(run_dir) / "logs");
    sinks.push_back(std::make_shared<spdlog::sinks::basic_file_sink_mt>((fs::path(run_dir) / "logs" / (name + ".log")).string()));
  }
  auto log = std::make_shared<spdlog::logger>(name, sinks.begin(), sinks.end());
  log->set_pattern("[%H:%M:%S.%e] [%n] [%^%l%$] %v");
  spdlog::register_logger(log);
  spdlog::cfg::load_env_levels();
  log->flush_on(spdlog::level::warn);
  return log;
}

std::string partition_of(std::uint32_t actor) { return "actor_" + std::to_string(actor); }

namespace {
std::string profiles_for(const NodeCli& cli) {
  if (!cli.profiles.empty()) return cli.profiles;
  const fs::path p = fs::path(cli.config).parent_path() / "dds_profiles.xml";
  return fs::exists(p) ? p.string() : std::string();
}
}  // namespace

std::unique_ptr<Participant> make_participant(const NodeCli& cli, const std::string& name,
                                              const std::string& data_partition) {
  ParticipantOptions o;
  o.domain_id = cli.domain;
  o.profiles_file = profiles_for(cli);
  o.participant_profile = cli.participant_profile;
  o.name = name;
  o.data_partition = data_partition;
  return std::make_unique<Participant>(o);
}

msg::SampleHeader make_header(std::uint64_t run_id, std::uint32_t actor, int episode, int long_index, int short_index,
                              std::uint64_t seq) {
  msg::SampleHeader h;
  h.contract_version(msg::AIRS_CONTRACT_VERSION);
  h.run_id(run_id);
  h.actor_id(actor);
  h.episode(episode);
  h.long_index(long_index);
  h.short_index(short_index);
  h.seq(seq);
  h.stamp_ns(now_ns());
  return h;
}

HeartbeatPublisher::HeartbeatPublisher(Participant& p, std::string node, std::uint64_t run_id,
                                       std::uint32_t actor, const NodeCounters& counters)
    : writer_(p, Channel::kControl, kHeartbeatTopic, kHeartbeatProfile),
      node_(std::move(node)),
      run_id_(run_id),
      actor_(actor),
      counters_(counters) {
  thread_ = std::thread([this] { loop(); });
}

HeartbeatPublisher::~HeartbeatPublisher() {
  stop_.store(true);
  thread_.join();
  publish_now();
}

void HeartbeatPublisher::exit_if_a_write_is_stuck() {
  const double stuck_s = static_cast<double>(WriteWatch::oldest_age_ns(now_ns())) / 1e9;
  if (stuck_s < kStuckWriteS) return;
  // The writing thread holds Fast DDS's locks: nothing can unwind it. Fail
  // loudly (the launcher restarts the run from its last checkpoint) rather
  // than heartbeat a node that will never step again.
  spdlog::apply_all([&](const std::shared_ptr<spdlog::logger>& l) {
    l->critical("a DDS write has not returned for {:.0f} s (a reliable write returns within its max_blocking_time): "
                "Fast DDS deadlocked this process (docs/recording.md); exiting",
                stuck_s);
    l->flush();
  });
  std::fflush(stderr);
  std::_Exit(config::kExitFailed);
}

void HeartbeatPublisher::publish_now() {
  std::lock_guard<std::mutex> lock(mu_);
  msg::Heartbeat hb;
  hb.header(make_header(run_id_, actor_, 0, 0, 0, ++seq_));
  hb.node(node_);
  hb.state(kNodeStates[counters_.state.load()]);
  hb.received(counters_.received.load());
  hb.rejected(counters_.rejected.load());
  hb.published(counters_.published.load());
  hb.lag(counters_.lag.load());
  hb.steps_per_s(counters_.steps_per_s.load());
  hb.rss_kb(peak_rss_kb());
  hb.steps(counters_.steps.load());
  hb.episodes_done(counters_.episodes_done.load());
  hb.last_episode_reward(counters_.last_episode_reward.load());
  writer_.write(hb);
}

void HeartbeatPublisher::loop() {
  int last_state = -1;
  auto next = std::chrono::steady_clock::now();
  while (!stop_.load()) {
    const int s = counters_.state.load();
    if (std::chrono::steady_clock::now() >= next || s != last_state) {
      exit_if_a_write_is_stuck();
      publish_now();
      last_state = s;
      next = std::chrono::steady_clock::now() + std::chrono::seconds(1);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

RunControlListener::RunControlListener(Participant& p, std::uint64_t run_id, std::string node)
    : reader_(p, Channel::kControl, kRunControlTopic, kReliableProfile,
              [this, run_id, node](msg::RunControl& c, const eprosima::fastdds::dds::SampleInfo&) {
                if (c.header().contract_version() != msg::AIRS_CONTRACT_VERSION || c.header().run_id() != run_id) return;
                if (!c.target().empty() && c.target() != node) return;
                switch (c.command()) {
                  case msg::RUN_START: started_.store(true); break;
                  case msg::RUN_STOP: stopped_.store(true); break;
                  case msg::RUN_CHECKPOINT: checkpoints_.fetch_add(1); break;
                }
              }) {}

Expected expected_for(const protocol::SampleSizes& sizes, std::uint64_t run_id) {
  return Expected{sizes, run_id};
}

void write_summary(const std::string& path, const std::vector<std::pair<std::string, std::string>>& fields,
                   const RejectCounter& rejects) {
  std::ostringstream f;
  for (const auto& [k, v] : fields) f << k << ": " << v << "\n";
  f << "rejected: " << rejects.total() << "\nrejected_by_kind: {";
  for (int k = 1; k < static_cast<int>(Reject::kCount); ++k) {
    f << (k > 1 ? ", " : "") << reject_name(static_cast<Reject>(k)) << ": " << rejects.of(static_cast<Reject>(k));
  }
  f << "}\npeak_rss_kb: " << peak_rss_kb() << "\n";
  state::write_file_atomic(path, f.str());
}

void serve_until_stopped(NodeCounters& counters, const RunControlListener& control, const std::function<bool()>& matched) {
  wait_until(matched, std::chrono::hours(24));
  if (!shutdown_requested()) counters.state.store(kReady);
  wait_until([&] { return control.stopped(); }, std::chrono::hours(24 * 365));
  counters.state.store(kDone);
}

void exit_if_stop_hangs(std::shared_ptr<spdlog::logger> log, std::chrono::milliseconds limit) {
  std::thread([log = std::move(log), limit] {
    std::this_thread::sleep_for(limit);
    log->warn("stop did not end {:.1f} s after the outputs were complete (stuck in Fast DDS teardown): exiting without it",
             std::chrono::duration<double>(limit).count());
    log->flush();
    std::fflush(nullptr);
    std::_Exit(0);
  }).detach();
}

int exit_code_for(const std::exception& e) {
  if (dynamic_cast<const config::ConfigError*>(&e) != nullptr) return config::kExitUsage;
  if (dynamic_cast<const state::StateError*>(&e) != nullptr) return config::kExitNoRestart;
  if (const auto* se = dynamic_cast<const std::system_error*>(&e)) {
    const std::error_code c = se->code();
    const bool errno_code = c.category() == std::generic_category() || c.category() == std::system_category();
    if (errno_code && (c.value() == ENOSPC || c.value() == EDQUOT)) return config::kExitNoRestart;
  }
  return config::kExitFailed;
}

int node_main(CLI::App& app, int argc, char** argv, const char* node, const std::function<int()>& run) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : config::kExitUsage;
  }
  install_shutdown_handlers();
  try {
    return run();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: %s\n", node, e.what());
    return exit_code_for(e);
  }
}

}  // namespace airs::dds
