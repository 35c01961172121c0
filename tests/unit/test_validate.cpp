// The sample validators of common/src/validate.cpp, the service's security
// boundary: every check of every message kind, table-driven. Each row starts
// from a valid sample, breaks one field and names the rejection kind and a
// piece of the reason it must give; the valid sample itself must pass. No DDS
// entity is created.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <spdlog/sinks/ostream_sink.h>
#include <spdlog/spdlog.h>

#include "airs/config/limits.hpp"
#include "airs/dds/validate.hpp"

namespace {

using airs::dds::Expected;
using airs::dds::Reject;
using airs::dds::Verdict;
namespace msg = airs::msg;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr float kNaNf = std::numeric_limits<float>::quiet_NaN();
constexpr double kMaxWorkload = airs::config::limits::kMaxWorkloadBits;  // the bounds both the config and the validators use
constexpr double kMaxRate = airs::config::limits::kMaxRateBps;

// K = 2, M = 3, N_A = 4, a grid of 10 positions, J = 5, I = 4.
Expected expected() {
  Expected e;
  e.run_id = 77;
  e.num_ues = 2;
  e.ap_antennas = 3;
  e.airs_elements = 4;
  e.grid_size = 10;
  e.short_per_long = 5;
  e.long_per_episode = 4;
  return e;
}

msg::SampleHeader good_header() {
  msg::SampleHeader h;
  h.contract_version(msg::AIRS_CONTRACT_VERSION);
  h.run_id(77);
  h.actor_id(0);
  h.episode(3);
  h.long_index(3);   // the last long interval (I - 1)
  h.short_index(4);  // the last short interval (J - 1)
  h.seq(1);
  return h;
}

// The fields a ShortState and a StepOutcome share, valid for expected().
template <typename T>
T with_good_state(std::int32_t grid_index) {
  T m;
  m.header(good_header());
  m.num_ues(2);
  m.ap_antennas(3);
  m.airs_elements(4);
  m.workload_bits({2e4, 4e4});
  m.h_as(std::vector<float>(2 * 4 * 3, 0.5f));
  m.h_ua(std::vector<float>(2 * 4 * 2, -0.5f));
  m.prev_rate_bps({0.0, 1e6});
  m.airs_position_m({0.0, 190.0, 100.0});
  m.airs_grid_index(grid_index);
  return m;
}

msg::ShortState good_short_state() { return with_good_state<msg::ShortState>(9); }

msg::ShortAction good_short_action() {
  msg::ShortAction a;
  a.header(good_header());
  a.offload_ratio({0.0, 1.0});
  a.airs_phase({0.0, 1.0, -3.0, 6.0});  // phases are not range-checked (any real is an angle)
  return a;
}

msg::StepOutcome good_outcome() {
  auto o = with_good_state<msg::StepOutcome>(0);
  o.offload_ratio({0.5, 1.0});
  o.airs_phase({0.0, 1.0, 2.0, 3.0});
  o.sinr({3.0, 4.0});
  o.rate_bps({1e6, 2e6});
  o.latency_s({0.01, 0.02});
  o.energy_j({0.1, 0.2});
  o.utility({1e6, 2e6});
  o.r_out({0.0, -1.0});
  o.reward(1.5);
  return o;
}

msg::LongState good_long_state() {
  msg::LongState s;
  s.header(good_header());
  s.num_ues(2);
  s.ap_antennas(3);
  s.airs_position_m({0.0, 190.0, 100.0});
  s.airs_grid_index(5);
  s.grid_size(10);
  s.g_last(std::vector<float>(2 * 3 * 2, 0.25f));
  s.last_long_reward(-2.0);
  return s;
}

msg::LongAction good_long_action() {
  msg::LongAction a;
  a.header(good_header());
  a.airs_grid_index(0);
  return a;
}

msg::LongOutcome good_long_outcome() {
  msg::LongOutcome o;
  o.header(good_header());
  o.airs_grid_index(9);
  o.airs_position_m({0.0, 190.0, 100.0});
  o.g_last(std::vector<float>(2 * 3 * 2, 0.25f));
  o.reward(3.0);
  return o;
}

msg::PolicyWeights good_weights(const std::string& policy = "short_actor") {
  msg::PolicyWeights w;
  w.header(good_header());
  w.policy(policy);
  w.format("airs-policy/2");
  w.blob({1, 2, 3, 4, 5});
  w.crc32(airs::dds::crc32_of(w.blob()));
  return w;
}

// One broken field: what it breaks, the kind expected, a piece of the reason.
template <typename T>
struct Case {
  std::string name;
  std::function<void(T&)> breaks;
  Reject kind;
  std::string why;
};

template <typename T>
void expect_rejections(const T& good, const std::vector<Case<T>>& cases) {
  const Expected e = expected();
  const Verdict ok = airs::dds::check(good, e);
  ASSERT_TRUE(ok.ok()) << "the valid sample is rejected: " << ok.why;
  for (const auto& c : cases) {
    T bad = good;
    c.breaks(bad);
    const Verdict v = airs::dds::check(bad, e);
    EXPECT_EQ(v.kind, c.kind) << c.name << ": got " << airs::dds::reject_name(v.kind) << " (" << v.why << ")";
    EXPECT_NE(v.why.find(c.why), std::string::npos) << c.name << ": reason '" << v.why << "' does not mention '" << c.why << "'";
  }
}

// The header rows, for any message with a header(): each is checked on every kind.
template <typename T>
std::vector<Case<T>> header_cases() {
  auto edit = [](auto f) {
    return [f](T& m) {
      msg::SampleHeader h = m.header();
      f(h);
      m.header(h);
    };
  };
  return {
      {"old contract", edit([](msg::SampleHeader& h) { h.contract_version(msg::AIRS_CONTRACT_VERSION - 1); }), Reject::kContract, "contract version"},
      {"newer contract", edit([](msg::SampleHeader& h) { h.contract_version(msg::AIRS_CONTRACT_VERSION + 1); }), Reject::kContract, "contract version"},
      {"another run", edit([](msg::SampleHeader& h) { h.run_id(78); }), Reject::kRunId, "not ours"},
      {"run id 0", edit([](msg::SampleHeader& h) { h.run_id(0); }), Reject::kRunId, "not ours"},
      {"seq 0", edit([](msg::SampleHeader& h) { h.seq(0); }), Reject::kRange, "seq 0"},
      {"negative episode", edit([](msg::SampleHeader& h) { h.episode(-1); }), Reject::kRange, "clock"},
      {"negative long index", edit([](msg::SampleHeader& h) { h.long_index(-1); }), Reject::kRange, "clock"},
      {"long index I", edit([](msg::SampleHeader& h) { h.long_index(4); }), Reject::kRange, "clock"},
      {"negative short index", edit([](msg::SampleHeader& h) { h.short_index(-1); }), Reject::kRange, "clock"},
      {"short index J", edit([](msg::SampleHeader& h) { h.short_index(5); }), Reject::kRange, "clock"},
  };
}

template <typename T>
std::vector<Case<T>> with_header_cases(std::vector<Case<T>> cases) {
  auto h = header_cases<T>();
  cases.insert(cases.begin(), h.begin(), h.end());
  return cases;
}

TEST(Validate, HeaderAlone) {
  const Expected e = expected();
  EXPECT_TRUE(airs::dds::check_header(good_header(), e).ok());
  msg::SampleHeader h = good_header();
  h.episode(1000000);  // episodes have no upper bound in the header
  h.seq(~0ULL);
  EXPECT_TRUE(airs::dds::check_header(h, e).ok());
}

TEST(Validate, ShortState) {
  using S = msg::ShortState;
  expect_rejections<S>(good_short_state(), with_header_cases<S>({
      {"K", [](S& s) { s.num_ues(3); }, Reject::kSize, "sizes K=3"},
      {"M", [](S& s) { s.ap_antennas(4); }, Reject::kSize, "M=4"},
      {"N_A", [](S& s) { s.airs_elements(5); }, Reject::kSize, "N_A=5"},
      {"workload size", [](S& s) { s.workload_bits().push_back(1.0); }, Reject::kSize, "workload_bits has 3"},
      {"h_as size", [](S& s) { s.h_as().pop_back(); }, Reject::kSize, "h_as has 23"},
      {"h_ua size", [](S& s) { s.h_ua().clear(); }, Reject::kSize, "h_ua has 0"},
      {"prev_rate size", [](S& s) { s.prev_rate_bps().pop_back(); }, Reject::kSize, "prev_rate_bps has 1"},
      {"workload NaN", [](S& s) { s.workload_bits()[1] = kNaN; }, Reject::kNonFinite, "workload_bits[1]"},
      {"workload inf", [](S& s) { s.workload_bits()[0] = kInf; }, Reject::kNonFinite, "workload_bits[0]"},
      {"h_as NaN", [](S& s) { s.h_as()[7] = kNaNf; }, Reject::kNonFinite, "h_as[7]"},
      {"h_ua inf", [](S& s) { s.h_ua()[15] = -std::numeric_limits<float>::infinity(); }, Reject::kNonFinite, "h_ua[15]"},
      {"prev_rate NaN", [](S& s) { s.prev_rate_bps()[0] = kNaN; }, Reject::kNonFinite, "prev_rate_bps[0]"},
      {"negative workload", [](S& s) { s.workload_bits()[0] = -1.0; }, Reject::kRange, "workload_bits[0] = -1"},
      {"huge workload", [](S& s) { s.workload_bits()[1] = 2 * kMaxWorkload; }, Reject::kRange, "workload_bits[1]"},
      {"negative rate", [](S& s) { s.prev_rate_bps()[1] = -1.0; }, Reject::kRange, "prev_rate_bps[1]"},
      {"huge rate", [](S& s) { s.prev_rate_bps()[0] = 2 * kMaxRate; }, Reject::kRange, "prev_rate_bps[0]"},
      {"position NaN", [](S& s) { s.airs_position_m()[2] = kNaN; }, Reject::kNonFinite, "airs_position_m"},
      {"position inf", [](S& s) { s.airs_position_m()[0] = -kInf; }, Reject::kNonFinite, "airs_position_m"},
      {"negative grid index", [](S& s) { s.airs_grid_index(-1); }, Reject::kRange, "airs_grid_index -1"},
      {"grid index past the grid", [](S& s) { s.airs_grid_index(10); }, Reject::kRange, "airs_grid_index 10"},
  }));
}

TEST(Validate, ShortStateRangeEnds) {
  // The ends of the ranges are allowed.
  msg::ShortState s = good_short_state();
  s.workload_bits({0.0, kMaxWorkload});
  s.prev_rate_bps({0.0, kMaxRate});
  EXPECT_TRUE(airs::dds::check(s, expected()).ok());
}

TEST(Validate, ShortAction) {
  using A = msg::ShortAction;
  expect_rejections<A>(good_short_action(), with_header_cases<A>({
      {"ratio size", [](A& a) { a.offload_ratio().push_back(0.5); }, Reject::kSize, "offload_ratio has 3"},
      {"phase size", [](A& a) { a.airs_phase().pop_back(); }, Reject::kSize, "airs_phase has 3"},
      {"ratio NaN", [](A& a) { a.offload_ratio()[1] = kNaN; }, Reject::kNonFinite, "offload_ratio[1]"},
      {"phase inf", [](A& a) { a.airs_phase()[3] = kInf; }, Reject::kNonFinite, "airs_phase[3]"},
      {"negative ratio", [](A& a) { a.offload_ratio()[0] = -1e-9; }, Reject::kRange, "offload_ratio[0]"},
      {"ratio above 1", [](A& a) { a.offload_ratio()[1] = 1.0 + 1e-9; }, Reject::kRange, "offload_ratio[1]"},
  }));
}

TEST(Validate, StepOutcome) {
  using O = msg::StepOutcome;
  expect_rejections<O>(good_outcome(), with_header_cases<O>({
      {"K", [](O& o) { o.num_ues(1); }, Reject::kSize, "sizes K=1"},
      {"M", [](O& o) { o.ap_antennas(2); }, Reject::kSize, "M=2"},
      {"N_A", [](O& o) { o.airs_elements(8); }, Reject::kSize, "N_A=8"},
      {"workload size", [](O& o) { o.workload_bits().pop_back(); }, Reject::kSize, "workload_bits"},
      {"h_as size", [](O& o) { o.h_as().push_back(0.f); }, Reject::kSize, "h_as"},
      {"h_ua size", [](O& o) { o.h_ua().pop_back(); }, Reject::kSize, "h_ua"},
      {"prev_rate size", [](O& o) { o.prev_rate_bps().clear(); }, Reject::kSize, "prev_rate_bps"},
      {"ratio size", [](O& o) { o.offload_ratio().pop_back(); }, Reject::kSize, "offload_ratio"},
      {"phase size", [](O& o) { o.airs_phase().push_back(0.0); }, Reject::kSize, "airs_phase"},
      {"sinr size", [](O& o) { o.sinr().pop_back(); }, Reject::kSize, "per-UE result"},
      {"rate size", [](O& o) { o.rate_bps().push_back(1.0); }, Reject::kSize, "per-UE result"},
      {"energy size", [](O& o) { o.energy_j().clear(); }, Reject::kSize, "per-UE result"},
      {"utility size", [](O& o) { o.utility().pop_back(); }, Reject::kSize, "per-UE result"},
      {"r_out size", [](O& o) { o.r_out().push_back(0.0); }, Reject::kSize, "per-UE result"},
      {"latency size", [](O& o) { o.latency_s().pop_back(); }, Reject::kSize, "latency_s"},
      {"workload NaN", [](O& o) { o.workload_bits()[0] = kNaN; }, Reject::kNonFinite, "workload_bits[0]"},
      {"h_as NaN", [](O& o) { o.h_as()[0] = kNaNf; }, Reject::kNonFinite, "h_as[0]"},
      {"h_ua NaN", [](O& o) { o.h_ua()[3] = kNaNf; }, Reject::kNonFinite, "h_ua[3]"},
      {"prev_rate inf", [](O& o) { o.prev_rate_bps()[1] = kInf; }, Reject::kNonFinite, "prev_rate_bps[1]"},
      {"ratio NaN", [](O& o) { o.offload_ratio()[0] = kNaN; }, Reject::kNonFinite, "offload_ratio[0]"},
      {"phase NaN", [](O& o) { o.airs_phase()[2] = kNaN; }, Reject::kNonFinite, "airs_phase[2]"},
      {"sinr NaN", [](O& o) { o.sinr()[1] = kNaN; }, Reject::kNonFinite, "sinr[1]"},
      {"rate inf", [](O& o) { o.rate_bps()[0] = kInf; }, Reject::kNonFinite, "rate_bps[0]"},
      {"utility NaN", [](O& o) { o.utility()[1] = kNaN; }, Reject::kNonFinite, "utility[1]"},
      {"r_out NaN", [](O& o) { o.r_out()[0] = kNaN; }, Reject::kNonFinite, "r_out[0]"},
      {"ratio above 1", [](O& o) { o.offload_ratio()[0] = 2.0; }, Reject::kRange, "offload_ratio[0]"},
      {"negative ratio", [](O& o) { o.offload_ratio()[1] = -0.5; }, Reject::kRange, "offload_ratio[1]"},
      {"r_out above 0", [](O& o) { o.r_out()[0] = 0.1; }, Reject::kRange, "r_out[0]"},
      {"r_out below -1", [](O& o) { o.r_out()[1] = -1.5; }, Reject::kRange, "r_out[1]"},
      {"reward NaN", [](O& o) { o.reward(kNaN); }, Reject::kNonFinite, "reward"},
      {"reward inf", [](O& o) { o.reward(-kInf); }, Reject::kNonFinite, "reward"},
      {"position NaN", [](O& o) { o.airs_position_m()[1] = kNaN; }, Reject::kNonFinite, "airs_position_m"},
      {"negative grid index", [](O& o) { o.airs_grid_index(-5); }, Reject::kRange, "airs_grid_index -5"},
      {"grid index past the grid", [](O& o) { o.airs_grid_index(11); }, Reject::kRange, "airs_grid_index 11"},
  }));
}

TEST(Validate, StepOutcomeUnboundedCosts) {
  // Latency and energy are infinite where a UE offloads at a zero rate (DESIGN
  // §1.3, T_o = χL/R): the validator checks their sizes only.
  msg::StepOutcome o = good_outcome();
  o.latency_s({kInf, 0.02});
  o.energy_j({0.1, kInf});
  EXPECT_TRUE(airs::dds::check(o, expected()).ok());
}

TEST(Validate, LongState) {
  using S = msg::LongState;
  expect_rejections<S>(good_long_state(), with_header_cases<S>({
      {"K", [](S& s) { s.num_ues(3); }, Reject::kSize, "sizes K, M"},
      {"M", [](S& s) { s.ap_antennas(1); }, Reject::kSize, "sizes K, M"},
      {"grid size", [](S& s) { s.grid_size(847); }, Reject::kSize, "grid_size 847"},
      {"g_last size", [](S& s) { s.g_last().pop_back(); }, Reject::kSize, "g_last has 11"},
      {"g_last NaN", [](S& s) { s.g_last()[4] = kNaNf; }, Reject::kNonFinite, "g_last[4]"},
      {"reward NaN", [](S& s) { s.last_long_reward(kNaN); }, Reject::kNonFinite, "last_long_reward"},
      {"reward inf", [](S& s) { s.last_long_reward(kInf); }, Reject::kNonFinite, "last_long_reward"},
      {"position inf", [](S& s) { s.airs_position_m()[1] = kInf; }, Reject::kNonFinite, "airs_position_m"},
      {"negative grid index", [](S& s) { s.airs_grid_index(-1); }, Reject::kRange, "airs_grid_index"},
      {"grid index past the grid", [](S& s) { s.airs_grid_index(10); }, Reject::kRange, "airs_grid_index"},
  }));
}

TEST(Validate, LongAction) {
  using A = msg::LongAction;
  expect_rejections<A>(good_long_action(), with_header_cases<A>({
      {"negative grid index", [](A& a) { a.airs_grid_index(-1); }, Reject::kRange, "airs_grid_index -1"},
      {"grid index past the grid", [](A& a) { a.airs_grid_index(10); }, Reject::kRange, "outside [0, 10)"},
  }));
}

TEST(Validate, LongOutcome) {
  using O = msg::LongOutcome;
  expect_rejections<O>(good_long_outcome(), with_header_cases<O>({
      {"negative grid index", [](O& o) { o.airs_grid_index(-2); }, Reject::kRange, "airs_grid_index -2"},
      {"grid index past the grid", [](O& o) { o.airs_grid_index(10); }, Reject::kRange, "airs_grid_index 10"},
      {"g_last size", [](O& o) { o.g_last().push_back(0.f); }, Reject::kSize, "g_last has 13"},
      {"g_last inf", [](O& o) { o.g_last()[0] = std::numeric_limits<float>::infinity(); }, Reject::kNonFinite, "g_last[0]"},
      {"reward NaN", [](O& o) { o.reward(kNaN); }, Reject::kNonFinite, "reward"},
  }));
}

TEST(Validate, PolicyWeights) {
  using W = msg::PolicyWeights;
  for (const char* policy : {"short_actor", "short_encoder", "long"}) {
    EXPECT_TRUE(airs::dds::check(good_weights(policy), expected()).ok()) << policy;
  }
  expect_rejections<W>(good_weights(), with_header_cases<W>({
      {"unknown policy", [](W& w) { w.policy("short_critic"); }, Reject::kRange, "unknown policy 'short_critic'"},
      {"empty policy", [](W& w) { w.policy(""); }, Reject::kRange, "unknown policy ''"},
      {"flipped bit in the blob", [](W& w) { w.blob()[2] ^= 0x10; }, Reject::kRange, "checksum mismatch"},
      {"blob cut short", [](W& w) { w.blob().pop_back(); }, Reject::kRange, "checksum mismatch"},
      {"wrong checksum", [](W& w) { w.crc32(w.crc32() ^ 1u); }, Reject::kRange, "checksum mismatch"},
      {"the old format", [](W& w) { w.format("airs-mlp/1"); }, Reject::kRange, "weights format 'airs-mlp/1', this build reads airs-policy/2 only"},
      {"a later format", [](W& w) { w.format("airs-policy/3"); }, Reject::kRange, "weights format 'airs-policy/3'"},
      {"no format", [](W& w) { w.format(""); }, Reject::kRange, "weights format ''"},
  }));
}

TEST(Validate, Crc32IsZlibs) {
  // The CRC-32 check value of the ASCII digits 1..9 (IEEE 802.3, as zlib).
  const std::string digits = "123456789";
  EXPECT_EQ(airs::dds::crc32_of(std::vector<std::uint8_t>(digits.begin(), digits.end())), 0xCBF43926u);
  EXPECT_EQ(airs::dds::crc32_of({}), 0u);
}

TEST(Validate, EveryKindHasAName) {
  const std::vector<std::pair<Reject, std::string>> names = {
      {Reject::kNone, "none"},   {Reject::kContract, "contract"},     {Reject::kRunId, "run_id"}, {Reject::kSize, "size"},
      {Reject::kRange, "range"}, {Reject::kNonFinite, "non_finite"}, {Reject::kStale, "stale"},
  };
  ASSERT_EQ(names.size(), static_cast<std::size_t>(Reject::kCount));
  for (const auto& [kind, name] : names) EXPECT_EQ(airs::dds::reject_name(kind), name);
}

TEST(Validate, SeqTrackerIsStrictPerActor) {
  airs::dds::SeqTracker t;
  EXPECT_EQ(t.last(0), 0u);
  EXPECT_TRUE(t.accept(0, 1));
  EXPECT_TRUE(t.accept(0, 5));  // gaps are fine
  EXPECT_FALSE(t.accept(0, 5)); // a repeat is stale
  EXPECT_FALSE(t.accept(0, 4)); // so is an older one
  EXPECT_EQ(t.last(0), 5u);
  EXPECT_TRUE(t.accept(1, 2));  // another actor has its own sequence
  EXPECT_FALSE(t.accept(1, 1));
  EXPECT_EQ(t.last(1), 2u);
  EXPECT_FALSE(t.accept(2, 0)); // nothing is older than the start
}

TEST(Validate, RejectCounterCountsEveryKindAndLogsTheFirstPerTopic) {
  std::ostringstream out;
  auto log = std::make_shared<spdlog::logger>("validate_test", std::make_shared<spdlog::sinks::ostream_sink_mt>(out));
  log->set_pattern("%v");
  airs::dds::RejectCounter c;
  c.count(Reject::kSize, "airs/short_state", "first", log.get());
  c.count(Reject::kSize, "airs/short_state", "second", log.get());
  c.count(Reject::kRange, "airs/short_state", "third", log.get());
  c.count(Reject::kSize, "airs/step_outcome", "fourth", log.get());
  c.count(Reject::kStale, "airs/short_state", "fifth", nullptr);
  EXPECT_EQ(c.of(Reject::kSize), 3u);
  EXPECT_EQ(c.of(Reject::kRange), 1u);
  EXPECT_EQ(c.of(Reject::kStale), 1u);
  EXPECT_EQ(c.of(Reject::kContract), 0u);
  EXPECT_EQ(c.total(), 5u);
  const std::string text = out.str();
  for (const char* logged : {"first", "third", "fourth"}) EXPECT_NE(text.find(logged), std::string::npos) << logged;
  for (const char* quiet : {"second", "fifth"}) EXPECT_EQ(text.find(quiet), std::string::npos) << quiet;
}

}  // namespace
