// Writes the seed corpus of the fuzz targets: valid samples of every contract
// type for the scenario of fuzz_common.hpp (and one rejected variant each),
// airs-policy/2 networks and telemetry files in both formats.
//
//   airs_fuzz_seeds fuzz/corpus
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "airs/learn/inference.hpp"
#include "airs_mec.h"
#include "airs_mecPubSubTypes.h"
#include "fuzz_common.hpp"

namespace {

namespace fs = std::filesystem;
namespace msg = airs::msg;

fs::path g_root;

void write_file(const std::string& target, const std::string& name, const std::string& bytes) {
  fs::create_directories(g_root / target);
  std::ofstream(g_root / target / name, std::ios::binary) << bytes;
}

template <typename PubSubType, typename T>
void write_sample(const std::string& target, const std::string& name, T& s) {
  PubSubType type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(&s)());
  if (!type.serialize(&s, &payload)) throw std::runtime_error("cannot serialise a " + target + " seed");
  write_file(target, name, std::string(reinterpret_cast<const char*>(payload.data), payload.length));
}

msg::SampleHeader header(std::uint64_t seq) {
  msg::SampleHeader h;
  h.contract_version(msg::AIRS_CONTRACT_VERSION);
  h.run_id(1);
  h.actor_id(0);
  h.episode(0);
  h.long_index(1);
  h.short_index(2);
  h.seq(seq);
  h.stamp_ns(123456789);
  return h;
}

template <typename T>
std::vector<T> ramp(std::size_t n, double scale) {
  std::vector<T> v(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = static_cast<T>(scale * std::sin(0.7 * static_cast<double>(i) + 0.1));
  return v;
}

// The type's validator, or the header check for the types without one.
template <typename T>
auto verdict(const T& s, int) -> decltype(airs::dds::check(s, airs::fuzz::expected())) {
  return airs::dds::check(s, airs::fuzz::expected());
}
template <typename T>
airs::dds::Verdict verdict(const T& s, long) {
  return airs::dds::check_header(s.header(), airs::fuzz::expected());
}

template <typename PubSubType, typename T>
void valid_and_rejected(const std::string& target, T& s) {
  write_sample<PubSubType>(target, "valid", s);
  const airs::dds::Verdict v = verdict(s, 0);
  if (!v.ok()) throw std::runtime_error(target + " seed is not valid: " + v.why);
  s.header().run_id(2);
  write_sample<PubSubType>(target, "other_run", s);
  s.header().run_id(1);
}

std::string telemetry_csv() {
  // K = 1, M = 1, N_A = 2, J = 2, I = 2 (telemetry_row_fuzz.cpp).
  return "# AP telemetry\n"
         "episode,long_index,short_index,workload_bits,h_as,h_ua,prev_rate_bps,airs_position_m,airs_grid_index,"
         "offload_ratio,airs_phase,sinr,rate_bps,latency_s,energy_j,utility,r_out,reward,episode_end,g_last\n"
         "0,0,0,300000,0.1;0.2;-0.1;0.05,0.01;0.02;0.03;-0.04,0,0;190;100,1,0.5,0.1;3.0,30,1e7,0.05,0.01,3e7,-0.1,2.9,0,0;0\n"
         "0,0,1,310000,0.1;0.2;-0.1;0.05,0.01;0.02;0.03;-0.04,1e7,0;190;100,1,0.6,0.2;3.1,31,1.1e7,0.05,0.01,3e7,0,3.0,0,\n"
         "0,1,0,320000,0.1;0.2;-0.1;0.05,0.01;0.02;0.03;-0.04,1.1e7,0;190;100,2,0.7,0.3;3.2,32,1.2e7,0.05,0.01,3e7,0,3.1,0,1e-4;2e-4\n"
         "0,1,1,330000,0.1;0.2;-0.1;0.05,0.01;0.02;0.03;-0.04,1.2e7,0;190;100,2,0.8,0.4;3.3,33,1.3e7,0.05,0.01,3e7,-0.2,3.2,1,\n";
}

std::string telemetry_jsonl() {
  return "{\"episode\": 0, \"long_index\": 0, \"short_index\": 0, \"workload_bits\": [300000], \"h_as\": [0.1, 0.2, -0.1, 0.05], "
         "\"h_ua\": [0.01, 0.02, 0.03, -0.04], \"prev_rate_bps\": [0], \"airs_position_m\": [0, 190, 100], \"airs_grid_index\": 1, "
         "\"offload_ratio\": [0.5], \"airs_phase\": [0.1, 3.0], \"sinr\": [30], \"rate_bps\": [1e7], \"latency_s\": [0.05], "
         "\"energy_j\": [0.01], \"utility\": [3e7], \"r_out\": [-0.1], \"reward\": 2.9, \"episode_end\": false, \"g_last\": [0, 0]}\n"
         "{\"episode\": 0, \"long_index\": 0, \"short_index\": 1, \"workload_bits\": [310000], \"h_as\": [0.1, 0.2, -0.1, 0.05], "
         "\"h_ua\": [0.01, 0.02, 0.03, -0.04], \"prev_rate_bps\": [1e7], \"airs_position_m\": [0, 190, 100], \"airs_grid_index\": 1, "
         "\"offload_ratio\": [0.6], \"airs_phase\": [0.2, 3.1], \"sinr\": [31], \"rate_bps\": [1.1e7], \"latency_s\": [0.05], "
         "\"energy_j\": [0.01], \"utility\": [3e7], \"r_out\": [0], \"reward\": 3.0, \"episode_end\": 1, \"policy_version\": 4}\n";
}

airs::learn::DenseNet small_net(airs::learn::NetKind kind, int in, int hidden, int out) {
  airs::learn::DenseNet net;
  net.kind = kind;
  net.k = kind == airs::learn::NetKind::kActor ? 1 : 0;
  net.n = kind == airs::learn::NetKind::kActor ? static_cast<std::uint32_t>((out - 1) / 2) : 0;  // K + 2N outputs
  if (kind == airs::learn::NetKind::kEncoder) net.n = static_cast<std::uint32_t>(out / 2);
  for (auto [o, i] : {std::pair{hidden, in}, std::pair{out, hidden}}) {
    airs::learn::DenseLayer l;
    l.w = Eigen::MatrixXf::Constant(o, i, 0.125f);
    l.b = Eigen::VectorXf::Constant(o, -0.25f);
    net.layers.push_back(l);
  }
  if (kind == airs::learn::NetKind::kEncoder) {
    net.in_mean = Eigen::VectorXf::Zero(in);
    net.in_scale = Eigen::VectorXf::Ones(in);
  }
  return net;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: airs_fuzz_seeds CORPUS_DIR\n");
    return 2;
  }
  g_root = argv[1];
  const std::size_t k = 2, m = 4, na = 16;

  msg::ShortState ss;
  ss.header(header(3));
  ss.num_ues(k);
  ss.ap_antennas(m);
  ss.airs_elements(na);
  ss.workload_bits(ramp<double>(k, 1e5));
  for (auto& x : ss.workload_bits()) x = std::fabs(x) + 2e5;
  ss.h_as(ramp<float>(2 * na * m, 1e-3));
  ss.h_ua(ramp<float>(2 * na * k, 1e-3));
  ss.prev_rate_bps({1e7, 2e7});
  ss.airs_position_m({0.0, 190.0, 100.0});
  ss.airs_grid_index(12);
  valid_and_rejected<msg::ShortStatePubSubType>("short_state", ss);

  msg::ShortAction sa;
  sa.header(header(3));
  sa.state_seq(3);
  sa.offload_ratio({0.25, 0.75});
  sa.airs_phase(ramp<double>(na, 3.0));
  sa.policy_version(7);
  sa.decide_ns(1000);
  valid_and_rejected<msg::ShortActionPubSubType>("short_action", sa);

  msg::StepOutcome so;
  so.header(header(3));
  so.num_ues(k);
  so.ap_antennas(m);
  so.airs_elements(na);
  so.workload_bits(ss.workload_bits());
  so.h_as(ss.h_as());
  so.h_ua(ss.h_ua());
  so.prev_rate_bps(ss.prev_rate_bps());
  so.airs_position_m(ss.airs_position_m());
  so.airs_grid_index(12);
  so.offload_ratio(sa.offload_ratio());
  so.airs_phase(sa.airs_phase());
  so.sinr({30.0, 40.0});
  so.rate_bps({1e7, 1.1e7});
  so.latency_s({0.05, 0.06});
  so.energy_j({0.01, 0.02});
  so.utility({3e7, 2e7});
  so.r_out({-0.1, 0.0});
  so.reward(4.9);
  so.episode_end(false);
  valid_and_rejected<msg::StepOutcomePubSubType>("step_outcome", so);

  msg::LongState ls;
  ls.header(header(2));
  ls.header().short_index(0);
  ls.num_ues(k);
  ls.ap_antennas(m);
  ls.airs_position_m({0.0, 190.0, 100.0});
  ls.airs_grid_index(12);
  ls.grid_size(11 * 11 * 7);
  ls.g_last(ramp<float>(2 * m * k, 1e-4));
  ls.last_long_reward(12.5);
  valid_and_rejected<msg::LongStatePubSubType>("long_state", ls);

  msg::LongAction la;
  la.header(header(2));
  la.header().short_index(0);
  la.state_seq(2);
  la.airs_grid_index(40);
  valid_and_rejected<msg::LongActionPubSubType>("long_action", la);

  msg::LongOutcome lo;
  lo.header(header(2));
  lo.header().short_index(0);
  lo.airs_grid_index(40);
  lo.airs_position_m({0.0, 190.0, 100.0});
  lo.g_last(ls.g_last());
  lo.reward(24.0);
  lo.episode_end(true);
  valid_and_rejected<msg::LongOutcomePubSubType>("long_outcome", lo);

  msg::PolicyWeights pw;
  pw.header(header(1));
  pw.header().long_index(0);
  pw.header().short_index(0);
  pw.policy("short_actor");
  pw.version(3);
  pw.format(airs::tensors::kPolicyFormat);
  const std::string blob = airs::learn::serialise(small_net(airs::learn::NetKind::kActor, 4, 3, 3));
  pw.blob().assign(blob.begin(), blob.end());
  pw.crc32(airs::dds::crc32_of(pw.blob()));
  valid_and_rejected<msg::PolicyWeightsPubSubType>("policy_weights", pw);

  msg::RunControl rc;
  rc.header(header(1));
  rc.command(msg::RUN_STOP);
  rc.target("learner");
  valid_and_rejected<msg::RunControlPubSubType>("run_control", rc);

  msg::Heartbeat hb;
  hb.header(header(9));
  hb.node("env_node");
  hb.state("running");
  hb.received(10);
  hb.published(20);
  hb.steps_per_s(150.5);
  hb.rss_kb(40000);
  hb.steps(60);
  hb.episodes_done(3);
  hb.last_episode_reward(-2.5);
  valid_and_rejected<msg::HeartbeatPubSubType>("heartbeat", hb);

  write_file("dense_net", "actor", blob);
  write_file("dense_net", "encoder", airs::learn::serialise(small_net(airs::learn::NetKind::kEncoder, 5, 4, 4)));
  write_file("dense_net", "q", airs::learn::serialise(small_net(airs::learn::NetKind::kQ, 6, 4, 3)));

  write_file("telemetry_row", "rows.csv", telemetry_csv());
  write_file("telemetry_row", "rows.jsonl", telemetry_jsonl());
  std::printf("seed corpus written to %s\n", g_root.string().c_str());
  return 0;
}
