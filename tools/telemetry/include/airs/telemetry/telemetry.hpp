// Measured AP telemetry: the rows an access point exports, one per short
// interval (docs/telemetry.md), parsed and checked against the configured
// sizes and clock so that airs_telemetry can publish them as the contract's
// ShortState / StepOutcome (and LongState / LongOutcome) samples.
//
// A TelemetryParser is fed one physical line at a time. It detects the format
// from the first line that is neither blank nor a comment: '{' starts JSON
// lines, anything else is a CSV header naming the columns. Each data line is
// either accepted (a Row) or rejected with a kind and a reason; a rejection
// never throws and never stops the parser. Only a bad CSV header is fatal
// (TelemetryFormatError), because no row after it can be read.
//
// LongTracker turns the accepted rows into long-interval boundaries: a long
// state where a row at j = 0 carries g_last, a long outcome when all J rows
// of that interval were accepted.
//
// LineReader cuts a stream into lines in bounded memory: a line longer than
// its limit is never held whole; the parser rejects it (too_long) by its
// number, from the first bytes kept.
//
// No DDS; the only I/O is LineReader's reading of a stream it is given. No
// class is thread-safe; parse one file per object.
#pragma once

#include <array>
#include <cstdint>
#include <istream>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace airs::telemetry {

class TelemetryFormatError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// What the rows must match: the scenario of the run.
struct Layout {
  std::uint32_t num_ues = 0;          // K
  std::uint32_t ap_antennas = 0;      // M
  std::uint32_t airs_elements = 0;    // N_A
  std::int32_t grid_size = 0;         // AIRS grid positions
  std::int32_t short_per_long = 1;    // J
  std::int32_t long_per_episode = 1;  // I
};

// One short interval as measured at the AP (units as in docs/topics.md).
struct Row {
  int episode = 0, long_index = 0, short_index = 0;
  std::vector<double> workload_bits;   // K, bits
  std::vector<float> h_as;             // 2 N_A M, interleaved (re, im), column-major
  std::vector<float> h_ua;             // 2 N_A K
  std::vector<double> prev_rate_bps;   // K, bit/s
  std::array<double, 3> airs_position_m{0.0, 0.0, 0.0};
  int airs_grid_index = 0;
  std::vector<double> offload_ratio;   // K, applied, in [0, 1]
  std::vector<double> airs_phase;      // N_A, applied, rad
  std::uint64_t policy_version = 0;    // of the policy that chose the action (0: unknown)
  std::vector<double> sinr, rate_bps, latency_s, energy_j, utility, r_out;  // K each
  double reward = 0.0;
  bool episode_end = false;
  std::vector<float> g_last;           // 2 M K on a row that starts a long interval; empty: none
};

enum class RowError : int { kNone = 0, kSyntax, kFields, kNumber, kNonFinite, kSize, kRange, kOrder, kTooLong, kCount };
const char* row_error_name(RowError e);

enum class Format { kAuto, kCsv, kJsonLines };
const char* format_name(Format f);

struct LineResult {
  enum class Kind { kSkip, kRow, kRejected };  // kSkip: blank, comment or the CSV header
  Kind kind = Kind::kSkip;
  RowError error = RowError::kNone;
  std::string why;
};

class TelemetryParser {
 public:
  explicit TelemetryParser(const Layout& layout, Format format = Format::kAuto);

  // Parses line `line_no` (1-based, for messages). On kRow, `row` holds the
  // accepted row; otherwise `row` is unspecified. Throws TelemetryFormatError
  // only for an unusable CSV header.
  LineResult feed(std::string_view line, std::size_t line_no, Row& row);
  // Line `line_no` was longer than `limit` bytes; `prefix` holds its first
  // bytes. A comment is skipped; any other line is rejected (too_long). Throws
  // TelemetryFormatError when the line would have been the CSV header.
  LineResult feed_too_long(std::string_view prefix, std::size_t line_no, std::size_t limit);

  Format format() const { return format_; }
  // The CSV header has a g_last column (JSON lines: some row had one).
  bool has_long() const { return has_long_; }

 private:
  LineResult parse_csv(std::string_view line, Row& row);
  LineResult parse_json(std::string_view line, Row& row);
  LineResult check(Row& row);
  void read_header(std::string_view line, std::size_t line_no);

  Layout layout_;
  Format format_;
  bool header_seen_ = false;
  bool has_long_ = false;
  std::vector<int> columns_;  // CSV: field index -> column id
  bool have_last_ = false;
  int last_[3] = {0, 0, 0};   // (episode, long, short) of the last accepted row
};

// The longest line a row of `layout` needs: 64 bytes per number (a double in
// full precision with its separator takes at most 26) plus 64 KiB for the
// names, the brackets and slack. About 330 kB at the paper's sizes.
std::size_t default_max_line_bytes(const Layout& layout);

// Lines of a stream, each at most `max_bytes` long in memory.
class LineReader {
 public:
  struct Line {
    std::string_view text;  // the line without its '\n', cut at max_bytes; valid until the next call
    bool too_long = false;  // the line was longer than max_bytes (text is its start)
    std::size_t bytes = 0;  // the whole line's length, without the '\n'
  };
  LineReader(std::istream& in, std::size_t max_bytes);
  // The next line; false at the end of the stream (a last line without '\n' is a line).
  bool next(Line& line);

 private:
  std::istream& in_;
  std::size_t max_;
  std::string buf_;
};

// A long interval's start (publish a LongState) or its end (a LongOutcome).
struct LongStart {
  int episode = 0, long_index = 0;
  std::array<double, 3> airs_position_m{0.0, 0.0, 0.0};
  int airs_grid_index = 0;
  std::vector<float> g_last;
  double last_long_reward = 0.0;  // the previous long interval's reward, 0 at an episode start or after a gap
};
struct LongEnd {
  int episode = 0, long_index = 0;
  std::array<double, 3> airs_position_m{0.0, 0.0, 0.0};
  int airs_grid_index = 0;
  std::vector<float> g_last;
  double reward = 0.0;  // sum of the J short rewards (paper eq. 16)
  bool episode_end = false;
};

class LongTracker {
 public:
  explicit LongTracker(const Layout& layout) : layout_(layout) {}
  // Call with every accepted row, in order.
  void on_row(const Row& row, std::optional<LongStart>& start, std::optional<LongEnd>& end);
  // Long intervals begun with a state but not finished with all J rows.
  std::uint64_t incomplete() const { return incomplete_; }

 private:
  Layout layout_;
  bool active_ = false;
  LongEnd cur_;
  int rows_ = 0;
  bool have_prev_ = false;
  int prev_episode_ = 0, prev_long_ = 0;
  double prev_reward_ = 0.0;
  std::uint64_t incomplete_ = 0;
};

}  // namespace airs::telemetry
