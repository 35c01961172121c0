// libFuzzer target: the telemetry row parser and long-interval tracker
// (tools/telemetry). The input is a file (CSV or JSON lines, docs/telemetry.md)
// for a small scenario (K = 1, M = 1, N_A = 2, J = 2, I = 2, 4 grid points).
// Nothing may crash or throw except TelemetryFormatError for a bad CSV header;
// an accepted row has the configured sizes, finite values in range and a
// clock after the previous accepted row's.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <optional>
#include <string_view>

#include "airs/telemetry/telemetry.hpp"

namespace tel = airs::telemetry;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  tel::Layout l;
  l.num_ues = 1;
  l.ap_antennas = 1;
  l.airs_elements = 2;
  l.grid_size = 4;
  l.short_per_long = 2;
  l.long_per_episode = 2;
  tel::TelemetryParser parser(l);
  tel::LongTracker longs(l);
  std::optional<tel::LongStart> start;
  std::optional<tel::LongEnd> end;
  tel::Row row;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  std::size_t pos = 0, line_no = 0;
  bool have_prev = false;
  int prev[3] = {0, 0, 0};
  while (pos <= text.size()) {
    const std::size_t nl = text.find('\n', pos);
    const std::string_view line = text.substr(pos, nl == std::string_view::npos ? std::string_view::npos : nl - pos);
    ++line_no;
    tel::LineResult r;
    try {
      r = parser.feed(line, line_no, row);
    } catch (const tel::TelemetryFormatError&) {
      return 0;
    }
    if (r.kind == tel::LineResult::Kind::kRejected && (r.error == tel::RowError::kNone || r.why.empty())) std::abort();
    if (r.kind == tel::LineResult::Kind::kRow) {
      if (row.workload_bits.size() != 1 || row.h_as.size() != 4 || row.h_ua.size() != 4 || row.offload_ratio.size() != 1 ||
          row.airs_phase.size() != 2 || row.r_out.size() != 1) {
        std::abort();
      }
      if (!(row.offload_ratio[0] >= 0.0 && row.offload_ratio[0] <= 1.0) || !std::isfinite(row.reward)) std::abort();
      if (row.long_index < 0 || row.long_index >= 2 || row.short_index < 0 || row.short_index >= 2) std::abort();
      const int cur[3] = {row.episode, row.long_index, row.short_index};
      if (have_prev && !std::lexicographical_compare(prev, prev + 3, cur, cur + 3)) std::abort();
      have_prev = true;
      for (int i = 0; i < 3; ++i) prev[i] = cur[i];
      longs.on_row(row, start, end);
      if (end && end->g_last.size() != 2) std::abort();
    }
    if (nl == std::string_view::npos) break;
    pos = nl + 1;
  }
  return 0;
}
