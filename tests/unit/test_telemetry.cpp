// The telemetry bridge's bounded reading (airs_telemetry_core): LineReader
// never holds more than its limit of a line, and the parser rejects an
// over-long line by its number (or refuses a file whose CSV header is one).
// No DDS.
#include <gtest/gtest.h>

#include <sstream>
#include <string>

#include "airs/telemetry/telemetry.hpp"

namespace {

namespace tel = airs::telemetry;

TEST(TelemetryLineReader, CutsLongLinesAndKeepsTheOthers) {
  const std::string huge(1 << 20, 'x');
  std::istringstream in("short\n" + huge + "\n\nlast without newline");
  tel::LineReader reader(in, 100);
  tel::LineReader::Line l;
  ASSERT_TRUE(reader.next(l));
  EXPECT_EQ(l.text, "short");
  EXPECT_FALSE(l.too_long);
  ASSERT_TRUE(reader.next(l));
  EXPECT_TRUE(l.too_long);
  EXPECT_EQ(l.bytes, huge.size());
  EXPECT_EQ(l.text, huge.substr(0, 100));  // its first bytes, nothing more
  ASSERT_TRUE(reader.next(l));
  EXPECT_EQ(l.text, "");
  EXPECT_FALSE(l.too_long);
  ASSERT_TRUE(reader.next(l));
  EXPECT_EQ(l.text, "last without newline");
  EXPECT_FALSE(reader.next(l));
}

TEST(TelemetryLineReader, ALineOfExactlyTheLimitIsNotTooLong) {
  std::istringstream in(std::string(64, 'a') + "\n" + std::string(65, 'b') + "\n");
  tel::LineReader reader(in, 64);
  tel::LineReader::Line l;
  ASSERT_TRUE(reader.next(l));
  EXPECT_FALSE(l.too_long);
  EXPECT_EQ(l.bytes, 64u);
  ASSERT_TRUE(reader.next(l));
  EXPECT_TRUE(l.too_long);
  EXPECT_EQ(l.bytes, 65u);
  EXPECT_EQ(l.text.size(), 64u);
}

tel::Layout layout() {
  tel::Layout l;
  l.num_ues = 2;
  l.ap_antennas = 4;
  l.airs_elements = 16;
  l.grid_size = 847;
  l.short_per_long = 5;
  l.long_per_episode = 4;
  return l;
}

TEST(TelemetryParser, RejectsAnOverlongJsonRowByKind) {
  tel::TelemetryParser p(layout());
  const auto r = p.feed_too_long("{\"episode\": 0, \"h_as\": [1, 2, 3", 7, 4096);
  EXPECT_EQ(r.kind, tel::LineResult::Kind::kRejected);
  EXPECT_EQ(r.error, tel::RowError::kTooLong);
  EXPECT_NE(r.why.find("4096 bytes"), std::string::npos) << r.why;
  EXPECT_EQ(p.format(), tel::Format::kJsonLines);
  EXPECT_STREQ(tel::row_error_name(tel::RowError::kTooLong), "too_long");
}

TEST(TelemetryParser, RejectsAnOverlongCsvRowAfterTheHeader) {
  tel::TelemetryParser p(layout());
  tel::Row row;
  p.feed("episode,long_index,short_index,workload_bits,h_as,h_ua,prev_rate_bps,airs_position_m,airs_grid_index,"
         "offload_ratio,airs_phase,sinr,rate_bps,latency_s,energy_j,utility,r_out,reward,episode_end",
         1, row);
  const auto r = p.feed_too_long("0,0,0,1;2,", 2, 100);
  EXPECT_EQ(r.error, tel::RowError::kTooLong);
  EXPECT_EQ(p.format(), tel::Format::kCsv);
}

TEST(TelemetryParser, AnOverlongCommentIsSkippedAndAnOverlongHeaderRefused) {
  tel::TelemetryParser p(layout());
  EXPECT_EQ(p.feed_too_long("  # a very long comment", 1, 10).kind, tel::LineResult::Kind::kSkip);
  EXPECT_THROW(p.feed_too_long("episode,long_index,", 2, 10), tel::TelemetryFormatError);
}

TEST(TelemetryParser, DefaultLineLimitFitsTheRows) {
  // A paper-sized row (K = 3, M = 12, N_A = 128) in full precision stays well below the default.
  tel::Layout l = layout();
  l.num_ues = 3;
  l.ap_antennas = 12;
  l.airs_elements = 128;
  const std::size_t numbers = 9 * 3 + 2 * 128 * 12 + 2 * 128 * 3 + 128 + 2 * 12 * 3 + 3 + 8;
  EXPECT_GE(tel::default_max_line_bytes(l), 26 * numbers + 4096);
  EXPECT_LT(tel::default_max_line_bytes(l), std::size_t{1} << 20);
}

}  // namespace
