// airs_telemetry: publishes an access point's measured telemetry (a CSV or
// JSON-lines file, docs/telemetry.md) as the contract's samples, so that the
// agents and the learner run with no env_node: per row a ShortState and a
// StepOutcome, and where the file carries g_last a LongState at the start and
// a LongOutcome at the end of each complete long interval.
//
// Bad rows are dropped, logged with file name and line number (the first few
// of each kind) and counted by kind; the run goes on. A line longer than
// --max-line-bytes is rejected (too_long) without ever being held whole, so
// memory does not grow with the input; the summary keeps counts, the first
// rejected line numbers and a few examples per kind. Every published sample
// passes the receivers' own check() first.
//
//   airs_telemetry --config launch.yaml --file ap.csv --domain 7 --run-id 5 --stop-at-end
//   airs_telemetry --config launch.yaml --file ap.jsonl --check-only
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <new>
#include <sstream>
#include <thread>

#include <CLI/CLI.hpp>

#include "airs/dds/node.hpp"
#include "airs/env/config.hpp"
#include "airs/state/files.hpp"
#include "airs/telemetry/telemetry.hpp"

namespace {

namespace fs = std::filesystem;
namespace tel = airs::telemetry;
using airs::dds::Channel;

struct Options {
  airs::dds::NodeCli cli;
  std::string file;
  std::string format = "auto";
  int wait_readers = 1;        // matched readers of step_outcome and long_outcome before the first row
  bool wait_agents = false;    // also a short_state and a long_state reader
  double wait_timeout_s = 60.0;
  double rate_hz = 0.0;        // rows per second; 0: as fast as the readers take them
  bool stop_at_end = false;    // publish RUN_STOP for the run when the file is done
  bool check_only = false;     // parse and report, no DDS
  std::string summary;         // default: <run-dir>/telemetry_summary.yaml
  int log_per_kind = 20;
  std::size_t max_line_bytes = 0;  // 0: tel::default_max_line_bytes of the scenario
  int summary_examples = 5;        // rejected rows per kind quoted in the summary
};

constexpr std::size_t kSummaryLines = 1000;  // rejected line numbers listed in the summary
constexpr std::size_t kWhyBytes = 200;       // of a rejection's reason, in the log and the summary

std::string shorten(const std::string& why) { return why.size() <= kWhyBytes ? why : why.substr(0, kWhyBytes) + "..."; }

// A YAML double-quoted scalar.
std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (unsigned char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += static_cast<char>(c);
    } else if (c < 0x20 || c == 0x7f) {
      out += fmt::format("\\x{:02x}", c);
    } else {
      out += static_cast<char>(c);
    }
  }
  return out + "\"";
}

// Everything counted about a file.
struct Report {
  struct Example {
    std::size_t line;
    std::string why;
  };
  std::size_t lines = 0, rows = 0, accepted = 0;
  std::uint64_t by_kind[static_cast<int>(tel::RowError::kCount)] = {};
  std::vector<std::size_t> rejected_lines;  // the first kSummaryLines
  std::vector<Example> examples[static_cast<int>(tel::RowError::kCount)];  // the first few per kind
  std::uint64_t short_states = 0, step_outcomes = 0, long_states = 0, long_outcomes = 0, contract_rejects = 0;
  std::uint64_t long_incomplete = 0;
  std::uint64_t rejected() const {
    std::uint64_t n = 0;
    for (auto c : by_kind) n += c;
    return n;
  }
  // Counts a rejected row; keeps what the summary shows of it. Memory stays bounded.
  void reject(tel::RowError kind, std::size_t line, const std::string& why, int examples_per_kind) {
    const auto k = static_cast<int>(kind);
    ++by_kind[k];
    if (rejected_lines.size() < kSummaryLines) rejected_lines.push_back(line);
    if (static_cast<int>(examples[k].size()) < examples_per_kind) examples[k].push_back({line, shorten(why)});
  }
};

// Whole or not at all (PATH.tmp, fsync, rename), like every summary.
void write_report(const std::string& path, const Options& o, const tel::TelemetryParser& parser, const Report& r) {
  std::ostringstream f;
  f << "file: " << o.file << "\nformat: " << tel::format_name(parser.format()) << "\nlines: " << r.lines << "\nrows: " << r.rows
    << "\naccepted: " << r.accepted << "\nrejected: " << r.rejected() << "\nrejected_by_kind: {";
  for (int k = 1; k < static_cast<int>(tel::RowError::kCount); ++k) {
    f << (k > 1 ? ", " : "") << tel::row_error_name(static_cast<tel::RowError>(k)) << ": " << r.by_kind[k];
  }
  f << "}\nrejected_lines: [";
  for (std::size_t i = 0; i < r.rejected_lines.size(); ++i) f << (i ? ", " : "") << r.rejected_lines[i];
  f << "]\nrejected_lines_not_listed: " << r.rejected() - r.rejected_lines.size() << "\nrejected_examples:";
  bool any = false;
  for (int k = 1; k < static_cast<int>(tel::RowError::kCount); ++k) {
    if (r.examples[k].empty()) continue;
    any = true;
    f << "\n  " << tel::row_error_name(static_cast<tel::RowError>(k)) << ":";
    for (const auto& e : r.examples[k]) f << "\n    - {line: " << e.line << ", why: " << quoted(e.why) << "}";
  }
  f << (any ? "" : " {}") << "\nhas_long: " << (parser.has_long() ? "true" : "false") << "\nlong_incomplete: " << r.long_incomplete
    << "\npublished: {short_state: " << r.short_states << ", step_outcome: " << r.step_outcomes << ", long_state: " << r.long_states
    << ", long_outcome: " << r.long_outcomes << "}\nfailed_contract_check: " << r.contract_rejects << "\n";
  airs::state::write_file_atomic(path, f.str());
}

tel::Format parse_format(const std::string& s) {
  if (s == "auto") return tel::Format::kAuto;
  if (s == "csv") return tel::Format::kCsv;
  if (s == "jsonl") return tel::Format::kJsonLines;
  throw airs::config::ConfigError("--format: must be auto, csv or jsonl (got " + s + ")");
}

// The DDS side: writers of the data topics and the sample buffers.
class Publisher {
 public:
  Publisher(const Options& o, const airs::dds::Expected& expect, spdlog::logger& log)
      : o_(o), expect_(expect), log_(log),
        part_(airs::dds::make_participant(o.cli, "airs_telemetry", airs::dds::partition_of(o.cli.actor))),
        w_short_(*part_, Channel::kData, airs::dds::kShortStateTopic, airs::dds::kReliableProfile),
        w_out_(*part_, Channel::kData, airs::dds::kStepOutcomeTopic, airs::dds::kReliableProfile),
        w_long_(*part_, Channel::kData, airs::dds::kLongStateTopic, airs::dds::kReliableProfile),
        w_long_out_(*part_, Channel::kData, airs::dds::kLongOutcomeTopic, airs::dds::kReliableProfile),
        heartbeat_(*part_, "airs_telemetry", o.cli.run_id, o.cli.actor, counters_) {
    if (o.stop_at_end) w_control_.emplace(*part_, Channel::kControl, airs::dds::kRunControlTopic, airs::dds::kReliableProfile);
    if (o.cli.wait_start) control_.emplace(*part_, o.cli.run_id, "airs_telemetry");
  }

  airs::dds::NodeCounters& counters() { return counters_; }

  // Waits for the readers (and RUN_START with --wait-start). False on timeout.
  bool wait_ready() {
    const auto timeout = std::chrono::milliseconds(static_cast<long>(o_.wait_timeout_s * 1000.0));
    const int n = o_.wait_readers;
    const bool ok = airs::dds::wait_until(
        [&] {
          return w_out_.matched() >= n && w_long_out_.matched() >= n &&
                 (!o_.wait_agents || (w_short_.matched() >= 1 && w_long_.matched() >= 1)) &&
                 (!o_.stop_at_end || w_control_->matched() >= 1);
        },
        timeout);
    if (!ok) {
      log_.error("readers not matched within {} s: step_outcome {}, long_outcome {}, short_state {}, long_state {} (want {}{})",
                 o_.wait_timeout_s, w_out_.matched(), w_long_out_.matched(), w_short_.matched(), w_long_.matched(), n,
                 o_.wait_agents ? " and the agents" : "");
      return false;
    }
    if (control_ && !airs::dds::wait_until([&] { return control_->started(); }, std::chrono::hours(24))) return false;
    counters_.state.store(airs::dds::kRunning);
    return true;
  }

  void publish_row(const tel::Row& r, Report& rep) {
    const std::uint32_t actor = o_.cli.actor;
    fill_short_state(r);
    short_.header(airs::dds::make_header(o_.cli.run_id, actor, r.episode, r.long_index, r.short_index, short_seq_ + 1));
    airs::dds::Verdict v = airs::dds::check(short_, expect_);
    if (!v.ok()) {
      contract_reject(v, "short_state", rep);
      return;
    }
    fill_outcome(r);
    out_.header(airs::dds::make_header(o_.cli.run_id, actor, r.episode, r.long_index, r.short_index, out_seq_ + 1));
    v = airs::dds::check(out_, expect_);
    if (!v.ok()) {
      contract_reject(v, "step_outcome", rep);
      return;
    }
    ++short_seq_;
    short_.header().stamp_ns(airs::dds::now_ns());
    w_short_.write(short_);
    ++rep.short_states;
    ++out_seq_;
    out_.header().stamp_ns(airs::dds::now_ns());
    w_out_.write(out_);
    ++rep.step_outcomes;
    counters_.published.fetch_add(2);
    counters_.steps.fetch_add(1);
    if (r.episode_end) counters_.episodes_done.fetch_add(1);
  }

  void publish_long_state(const tel::LongStart& s, Report& rep) {
    airs::msg::LongState m;
    m.header(airs::dds::make_header(o_.cli.run_id, o_.cli.actor, s.episode, s.long_index, 0, long_seq_ + 1));
    m.num_ues(expect_.num_ues);
    m.ap_antennas(expect_.ap_antennas);
    m.airs_position_m(s.airs_position_m);
    m.airs_grid_index(s.airs_grid_index);
    m.grid_size(expect_.grid_size);
    m.g_last(s.g_last);
    m.last_long_reward(s.last_long_reward);
    m.min_policy_version(0);
    const airs::dds::Verdict v = airs::dds::check(m, expect_);
    if (!v.ok()) return contract_reject(v, "long_state", rep);
    ++long_seq_;
    w_long_.write(m);
    ++rep.long_states;
    counters_.published.fetch_add(1);
  }

  void publish_long_outcome(const tel::LongEnd& e, Report& rep) {
    airs::msg::LongOutcome m;
    m.header(airs::dds::make_header(o_.cli.run_id, o_.cli.actor, e.episode, e.long_index, 0, long_out_seq_ + 1));
    m.airs_grid_index(e.airs_grid_index);
    m.airs_position_m(e.airs_position_m);
    m.g_last(e.g_last);
    m.reward(e.reward);
    m.episode_end(e.episode_end);
    const airs::dds::Verdict v = airs::dds::check(m, expect_);
    if (!v.ok()) return contract_reject(v, "long_outcome", rep);
    ++long_out_seq_;
    w_long_out_.write(m);
    ++rep.long_outcomes;
    counters_.published.fetch_add(1);
  }

  // Waits until the readers hold every sample, then (with --stop-at-end) stops the run.
  void finish() {
    const eprosima::fastrtps::Duration_t wait(30, 0);
    for (auto* w : {w_short_.get(), w_out_.get(), w_long_.get(), w_long_out_.get()}) {
      if (w->wait_for_acknowledgments(wait) != ReturnCode_t::RETCODE_OK) log_.warn("not every sample was acknowledged within 30 s");
    }
    counters_.state.store(airs::dds::kDone);
    heartbeat_.publish_now();
    if (w_control_) {
      airs::msg::RunControl c;
      c.header(airs::dds::make_header(o_.cli.run_id, 0, 0, 0, 0, 1));
      c.command(airs::msg::RUN_STOP);
      c.target("");
      w_control_->write(c);
      w_control_->get()->wait_for_acknowledgments(wait);
      log_.info("published RUN_STOP for run {}", o_.cli.run_id);
    }
  }

 private:
  void fill_short_state(const tel::Row& r) {
    short_.num_ues(expect_.num_ues);
    short_.ap_antennas(expect_.ap_antennas);
    short_.airs_elements(expect_.airs_elements);
    short_.workload_bits(r.workload_bits);
    short_.h_as(r.h_as);
    short_.h_ua(r.h_ua);
    short_.prev_rate_bps(r.prev_rate_bps);
    short_.airs_position_m(r.airs_position_m);
    short_.airs_grid_index(r.airs_grid_index);
    short_.min_policy_version(0);
  }
  void fill_outcome(const tel::Row& r) {
    out_.num_ues(expect_.num_ues);
    out_.ap_antennas(expect_.ap_antennas);
    out_.airs_elements(expect_.airs_elements);
    out_.workload_bits(r.workload_bits);
    out_.h_as(r.h_as);
    out_.h_ua(r.h_ua);
    out_.prev_rate_bps(r.prev_rate_bps);
    out_.airs_position_m(r.airs_position_m);
    out_.airs_grid_index(r.airs_grid_index);
    out_.offload_ratio(r.offload_ratio);
    out_.airs_phase(r.airs_phase);
    out_.policy_version(r.policy_version);
    out_.sinr(r.sinr);
    out_.rate_bps(r.rate_bps);
    out_.latency_s(r.latency_s);
    out_.energy_j(r.energy_j);
    out_.utility(r.utility);
    out_.r_out(r.r_out);
    out_.reward(r.reward);
    out_.episode_end(r.episode_end);
  }
  void contract_reject(const airs::dds::Verdict& v, const char* topic, Report& rep) {
    ++rep.contract_rejects;
    log_.error("a row passed the telemetry checks but its {} fails the contract ({}): {}", topic, airs::dds::reject_name(v.kind), v.why);
  }

  const Options& o_;
  airs::dds::Expected expect_;
  spdlog::logger& log_;
  airs::dds::NodeCounters counters_;
  std::unique_ptr<airs::dds::Participant> part_;
  airs::dds::Writer<airs::msg::ShortState, airs::msg::ShortStatePubSubType> w_short_;
  airs::dds::Writer<airs::msg::StepOutcome, airs::msg::StepOutcomePubSubType> w_out_;
  airs::dds::Writer<airs::msg::LongState, airs::msg::LongStatePubSubType> w_long_;
  airs::dds::Writer<airs::msg::LongOutcome, airs::msg::LongOutcomePubSubType> w_long_out_;
  std::optional<airs::dds::Writer<airs::msg::RunControl, airs::msg::RunControlPubSubType>> w_control_;
  std::optional<airs::dds::RunControlListener> control_;
  airs::dds::HeartbeatPublisher heartbeat_;
  airs::msg::ShortState short_;
  airs::msg::StepOutcome out_;
  std::uint64_t short_seq_ = 0, out_seq_ = 0, long_seq_ = 0, long_out_seq_ = 0;
};

int run(const Options& o) {
  auto log = airs::dds::make_logger("airs_telemetry", o.cli.run_dir);
  const airs::dds::Expected expect = airs::dds::expected_for(
      airs::env::sample_sizes(airs::env::load_scenario_file(o.cli.config, airs::dds::kLaunchSections)), o.cli.run_id);
  tel::Layout layout;
  layout.num_ues = expect.num_ues;
  layout.ap_antennas = expect.ap_antennas;
  layout.airs_elements = expect.airs_elements;
  layout.grid_size = expect.grid_size;
  layout.short_per_long = expect.short_per_long;
  layout.long_per_episode = expect.long_per_episode;
  tel::TelemetryParser parser(layout, parse_format(o.format));
  tel::LongTracker longs(layout);
  const std::size_t max_line = o.max_line_bytes > 0 ? o.max_line_bytes : tel::default_max_line_bytes(layout);

  std::ifstream in(o.file, std::ios::binary);
  if (!in) throw airs::config::ConfigError("--file: cannot open " + o.file);
  tel::LineReader reader(in, max_line);
  const std::string fname = fs::path(o.file).filename().string();

  std::unique_ptr<Publisher> pub;
  if (!o.check_only) {
    pub = std::make_unique<Publisher>(o, expect, *log);
    log->info("waiting for readers (step_outcome and long_outcome: {}{})", o.wait_readers, o.wait_agents ? ", agents" : "");
    if (!pub->wait_ready()) return 1;
  }

  Report rep;
  tel::Row row;
  std::optional<tel::LongStart> start;
  std::optional<tel::LongEnd> end;
  tel::LineReader::Line line;
  const auto t0 = std::chrono::steady_clock::now();
  auto next = t0;
  const auto period = o.rate_hz > 0 ? std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(1.0 / o.rate_hz))
                                    : std::chrono::steady_clock::duration::zero();
  while (reader.next(line) && !airs::dds::shutdown_requested()) {
    ++rep.lines;
    tel::LineResult res;
    try {
      res = line.too_long ? parser.feed_too_long(line.text, rep.lines, max_line) : parser.feed(line.text, rep.lines, row);
    } catch (const tel::TelemetryFormatError& e) {
      throw airs::config::ConfigError(fname + ": " + e.what());
    } catch (const std::bad_alloc&) {
      // A row within the line limit should never get here; if one does, it is that row's fault.
      res = {tel::LineResult::Kind::kRejected, tel::RowError::kTooLong,
             "out of memory while parsing its " + std::to_string(line.bytes) + " bytes"};
    }
    if (res.kind == tel::LineResult::Kind::kSkip) continue;
    ++rep.rows;
    if (pub) pub->counters().received.fetch_add(1);
    if (res.kind == tel::LineResult::Kind::kRejected) {
      const auto k = static_cast<int>(res.error);
      if (rep.by_kind[k] < static_cast<std::uint64_t>(o.log_per_kind)) {
        log->warn("{}:{}: row rejected ({}): {}", fname, rep.lines, tel::row_error_name(res.error), shorten(res.why));
      }
      rep.reject(res.error, rep.lines, res.why, o.summary_examples);
      if (pub) pub->counters().rejected.store(rep.rejected());
      continue;
    }
    ++rep.accepted;
    longs.on_row(row, start, end);
    if (pub) {
      if (period.count() > 0) {
        std::this_thread::sleep_until(next);
        next += period;
      }
      if (start) pub->publish_long_state(*start, rep);
      pub->publish_row(row, rep);
      if (end) pub->publish_long_outcome(*end, rep);
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      if (s > 0) pub->counters().steps_per_s.store(static_cast<double>(rep.step_outcomes) / s);
    }
  }
  rep.long_incomplete = longs.incomplete();
  for (int k = 1; k < static_cast<int>(tel::RowError::kCount); ++k) {
    if (rep.by_kind[k] > static_cast<std::uint64_t>(o.log_per_kind)) {
      log->warn("{}: {} more '{}' rows rejected (counted in the summary, not logged)", fname,
                rep.by_kind[k] - static_cast<std::uint64_t>(o.log_per_kind), tel::row_error_name(static_cast<tel::RowError>(k)));
    }
  }
  if (pub) pub->finish();
  const std::string summary = !o.summary.empty() ? o.summary
                              : o.cli.run_dir.empty() ? std::string()
                                                      : (fs::path(o.cli.run_dir) / "telemetry_summary.yaml").string();
  if (!summary.empty()) write_report(summary, o, parser, rep);
  log->info("{}: {} rows, {} accepted, {} rejected; published {} short states, {} step outcomes, {} long states, {} long outcomes{}",
            fname, rep.rows, rep.accepted, rep.rejected(), rep.short_states, rep.step_outcomes, rep.long_states,
            rep.long_outcomes, rep.long_incomplete ? fmt::format(" ({} long intervals incomplete)", rep.long_incomplete) : "");
  return rep.contract_rejects == 0 ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"airs_telemetry: publishes an access point's measured telemetry (CSV or JSON lines, docs/telemetry.md) as "
               "short states and step outcomes (and long states/outcomes), so agents and learner run without env_node"};
  Options o;
  airs::dds::add_node_options(app, o.cli, /*with_actor=*/true);
  app.add_option("--file", o.file, "Telemetry file, one row per short interval")->required();
  app.add_option("--format", o.format, "auto (from the first line), csv or jsonl")->check(CLI::IsMember({"auto", "csv", "jsonl"}));
  app.add_option("--wait-readers", o.wait_readers, "Matched step_outcome and long_outcome readers to wait for (0: none)")->check(CLI::Range(0, 64));
  app.add_flag("--wait-agents", o.wait_agents, "Also wait for a short_state and a long_state reader");
  app.add_option("--wait-timeout-s", o.wait_timeout_s, "Give up (exit 1) if the readers are not matched within this many seconds")
      ->check(CLI::PositiveNumber);
  app.add_option("--rate-hz", o.rate_hz, "Rows per second (0: as fast as the readers take them)")->check(CLI::NonNegativeNumber);
  app.add_flag("--stop-at-end", o.stop_at_end, "Publish RUN_STOP for --run-id once every sample is acknowledged");
  app.add_flag("--check-only", o.check_only, "Parse and report the file; no DDS");
  app.add_option("--summary", o.summary, "Summary YAML (default: <run-dir>/telemetry_summary.yaml)");
  app.add_option("--log-per-kind", o.log_per_kind, "Rejected rows logged per kind (all are counted in the summary)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--max-line-bytes", o.max_line_bytes,
                 "Longest line read; a longer one is rejected (too_long) unread (default: 64 bytes per number of a row "
                 "of the scenario, plus 64 KiB)")
      ->check(CLI::Range(std::size_t{1}, std::size_t{1} << 30));
  app.add_option("--summary-examples", o.summary_examples, "Rejected rows per kind quoted in the summary")
      ->check(CLI::Range(0, 1000));
  return airs::dds::node_main(app, argc, argv, "airs_telemetry", [&] { return run(o); });
}
