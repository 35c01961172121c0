// The plain sample sizes (airs/protocol/sample_sizes.hpp) against the
// simulator's: env::sample_sizes() of a scenario names what the simulator's
// own arrays hold, and a ShortState sized from those arrays (as env_node
// sends them) passes the validator's size checks for dds::expected_for() of
// those sizes. This is what lets airs_dds and the tools that only carry
// samples drop env_core: their sizes can never drift from the simulator's.
// For the committed launch files and scenarios of other sizes.
#include <gtest/gtest.h>

#include <cstdlib>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include "airs/dds/node.hpp"
#include "airs/dds/validate.hpp"
#include "airs/env/config.hpp"
#include "airs/env/scenario.hpp"

namespace {

namespace env = airs::env;
namespace msg = airs::msg;

std::string launch_dir() {
  const char* s = std::getenv("AIRS_SOURCE_DIR");
  return std::string(s != nullptr ? s : AIRS_SOURCE_DIR_DEFAULT) + "/launch";
}

// The simulator's sizes, read from its arrays (not from its config).
struct Drawn {
  std::size_t h_as_rows, h_as_cols, h_ua_rows, h_ua_cols, h_us_rows, h_us_cols, workload;
  int grid_positions;
};

Drawn drawn(const env::Scenario& sc) {
  env::State st = sc.initial_state();
  env::begin_interval(sc, st);
  std::set<std::tuple<double, double, double>> positions;
  const env::AirsGrid& g = sc.config().grid;
  for (int i = 0; i < g.nx() * g.ny() * g.nz(); ++i) {
    const env::Vec3 p = g.position(i);
    positions.insert({p.x(), p.y(), p.z()});
  }
  return {static_cast<std::size_t>(st.ch.h_as.rows()), static_cast<std::size_t>(st.ch.h_as.cols()),
          static_cast<std::size_t>(st.ch.h_ua.rows()), static_cast<std::size_t>(st.ch.h_ua.cols()),
          static_cast<std::size_t>(st.ch.h_us.rows()), static_cast<std::size_t>(st.ch.h_us.cols()),
          static_cast<std::size_t>(st.workload_bits.size()), static_cast<int>(positions.size())};
}

void expect_sizes_match(const env::ScenarioConfig& cfg, const std::string& what) {
  SCOPED_TRACE(what);
  const env::Scenario sc(cfg);
  const airs::protocol::SampleSizes s = env::sample_sizes(sc.config());
  const Drawn d = drawn(sc);
  EXPECT_EQ(s.num_ues, d.workload);
  EXPECT_EQ(s.num_ues, d.h_us_cols);
  EXPECT_EQ(s.ap_antennas, d.h_us_rows);
  EXPECT_EQ(s.ap_antennas, d.h_as_cols);
  EXPECT_EQ(s.airs_elements, d.h_as_rows);
  EXPECT_EQ(s.airs_elements, d.h_ua_rows);
  EXPECT_EQ(s.num_ues, d.h_ua_cols);
  EXPECT_EQ(s.grid_size, d.grid_positions);
  EXPECT_EQ(s.short_per_long, sc.config().short_per_long);
  EXPECT_EQ(s.long_per_episode, sc.config().long_per_episode);

  // A state as env_node sends it (re, im of every entry), sized from the
  // simulator's arrays, passes the checks made with the plain sizes.
  const airs::dds::Expected e = airs::dds::expected_for(s, 5);
  msg::ShortState m;
  m.header(airs::dds::make_header(5, 0, 0, s.long_per_episode - 1, s.short_per_long - 1, 1));
  m.num_ues(static_cast<std::uint32_t>(d.workload));
  m.ap_antennas(static_cast<std::uint32_t>(d.h_us_rows));
  m.airs_elements(static_cast<std::uint32_t>(d.h_as_rows));
  m.workload_bits(std::vector<double>(d.workload, 1e4));
  m.h_as(std::vector<float>(2 * d.h_as_rows * d.h_as_cols, 0.0f));
  m.h_ua(std::vector<float>(2 * d.h_ua_rows * d.h_ua_cols, 0.0f));
  m.prev_rate_bps(std::vector<double>(d.workload, 0.0));
  m.airs_position_m({0.0, 0.0, 0.0});
  m.airs_grid_index(d.grid_positions - 1);
  const airs::dds::Verdict v = airs::dds::check(m, e);
  EXPECT_TRUE(v.ok()) << v.why;
  EXPECT_EQ(e.run_id, 5u);
  EXPECT_TRUE(static_cast<const airs::protocol::SampleSizes&>(e) == s);
}

TEST(SampleSizes, CommittedLaunchFilesMatchTheSimulator) {
  for (const char* f : {"paper.yaml", "paper_calibrated.yaml", "local.yaml", "two_hosts.yaml"}) {
    expect_sizes_match(env::load_scenario_file(launch_dir() + "/" + f, env::kLaunchFileSections), f);
  }
}

TEST(SampleSizes, OtherSizesMatchTheSimulator) {
  env::ScenarioConfig c;
  c.num_ues = 5;
  c.ap_antennas = 7;
  c.airs_elements = 24;
  c.dirs_elements = 64;
  c.grid.step_m = 100.0;
  c.short_per_long = 3;
  c.long_per_episode = 2;
  c.finalize();
  expect_sizes_match(c, "K=5 M=7 N_A=24, 100 m grid");
  c.airs_elements = 0;  // no AIRS
  c.finalize();
  expect_sizes_match(c, "no AIRS");
}

TEST(SampleSizes, ExpectedForCarriesEverySize) {
  airs::protocol::SampleSizes s;
  s.num_ues = 2;
  s.ap_antennas = 3;
  s.airs_elements = 4;
  s.grid_size = 10;
  s.short_per_long = 5;
  s.long_per_episode = 4;
  const airs::dds::Expected e = airs::dds::expected_for(s, 77);
  EXPECT_EQ(e.num_ues, 2u);
  EXPECT_EQ(e.ap_antennas, 3u);
  EXPECT_EQ(e.airs_elements, 4u);
  EXPECT_EQ(e.grid_size, 10);
  EXPECT_EQ(e.short_per_long, 5);
  EXPECT_EQ(e.long_per_episode, 4);
  EXPECT_EQ(e.run_id, 77u);
  airs::protocol::SampleSizes other = s;
  other.grid_size = 11;
  EXPECT_TRUE(other != s);
}

}  // namespace
