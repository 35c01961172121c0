#include "airs/telemetry/telemetry.hpp"

#include <algorithm>
#include <charconv>
#include <cfloat>
#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>

#include <nlohmann/json.hpp>

namespace airs::telemetry {

const char* row_error_name(RowError e) {
  switch (e) {
    case RowError::kNone: return "none";
    case RowError::kSyntax: return "syntax";
    case RowError::kFields: return "fields";
    case RowError::kNumber: return "number";
    case RowError::kNonFinite: return "non_finite";
    case RowError::kSize: return "size";
    case RowError::kRange: return "range";
    case RowError::kOrder: return "order";
    case RowError::kTooLong: return "too_long";
    case RowError::kCount: break;
  }
  return "?";
}

const char* format_name(Format f) {
  switch (f) {
    case Format::kAuto: return "auto";
    case Format::kCsv: return "csv";
    case Format::kJsonLines: return "jsonl";
  }
  return "?";
}

namespace {

// The columns (CSV) and keys (JSON lines) of a row, in the documented order.
enum Column : int {
  kEpisode, kLongIndex, kShortIndex, kWorkload, kHAs, kHUa, kPrevRate, kPosition, kGridIndex, kOffloadRatio,
  kAirsPhase, kSinr, kRate, kLatency, kEnergy, kUtility, kROut, kReward, kEpisodeEnd, kGLast, kPolicyVersion,
  kNumColumns
};
constexpr const char* kColumnNames[kNumColumns] = {
    "episode", "long_index", "short_index", "workload_bits", "h_as", "h_ua", "prev_rate_bps", "airs_position_m",
    "airs_grid_index", "offload_ratio", "airs_phase", "sinr", "rate_bps", "latency_s", "energy_j", "utility", "r_out",
    "reward", "episode_end", "g_last", "policy_version"};
constexpr bool optional_column(int c) { return c == kGLast || c == kPolicyVersion; }

int column_of(std::string_view name) {
  for (int c = 0; c < kNumColumns; ++c) {
    if (name == kColumnNames[c]) return c;
  }
  return -1;
}

LineResult reject(RowError e, std::string why) { return {LineResult::Kind::kRejected, e, std::move(why)}; }

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r' || s.back() == '\n')) s.remove_suffix(1);
  return s;
}

bool parse_double(std::string_view s, double& out) {
  s = trim(s);
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  if (s.empty()) return false;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), out);
  // from_chars reports out-of-range magnitudes without storing: those are no measurement either.
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

bool parse_int64(std::string_view s, std::int64_t& out) {
  s = trim(s);
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  if (s.empty()) return false;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), out);
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

// Whole-number fields: the value must also fit the contract's 32-bit field.
LineResult to_int(std::int64_t v, const char* name, int& out) {
  if (v < std::numeric_limits<std::int32_t>::min() || v > std::numeric_limits<std::int32_t>::max()) {
    return reject(RowError::kRange, std::string(name) + " = " + std::to_string(v) + " does not fit 32 bits");
  }
  out = static_cast<int>(v);
  return {LineResult::Kind::kRow, RowError::kNone, {}};
}

// A double to the contract's float: beyond FLT_MAX is a range error (the cast would be undefined).
bool to_float(double x, float& out) {
  if (std::isfinite(x) && std::fabs(x) > static_cast<double>(FLT_MAX)) return false;
  out = static_cast<float>(x);
  return true;
}

bool ok(const LineResult& r) { return r.kind != LineResult::Kind::kRejected; }

#define AIRS_TRY(expr)              \
  do {                              \
    LineResult r_ = (expr);         \
    if (!ok(r_)) return r_;         \
  } while (false)

// ---- value checks shared by both formats ------------------------------------------------------

template <typename V>
LineResult sized(const V& v, std::size_t n, const char* name) {
  if (v.size() != n) {
    return reject(RowError::kSize, std::string(name) + " has " + std::to_string(v.size()) + " values, expected " + std::to_string(n));
  }
  return {};
}

template <typename V>
LineResult finite(const V& v, const char* name) {
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (!std::isfinite(static_cast<double>(v[i]))) {
      return reject(RowError::kNonFinite, std::string(name) + "[" + std::to_string(i) + "] is not finite");
    }
  }
  return {};
}

template <typename V>
LineResult within(const V& v, double lo, double hi, const char* name) {
  for (std::size_t i = 0; i < v.size(); ++i) {
    const double x = static_cast<double>(v[i]);
    if (!(x >= lo && x <= hi)) {
      std::ostringstream os;
      os << name << "[" << i << "] = " << x << " is outside [" << lo << ", " << hi << "]";
      return reject(RowError::kRange, os.str());
    }
  }
  return {};
}

// ---- CSV cells --------------------------------------------------------------------------------

LineResult cell_doubles(std::string_view cell, const char* name, std::vector<double>& out) {
  out.clear();
  cell = trim(cell);
  if (cell.empty()) return {};
  std::size_t pos = 0;
  while (true) {
    const std::size_t end = cell.find(';', pos);
    const std::string_view item = cell.substr(pos, end == std::string_view::npos ? std::string_view::npos : end - pos);
    double x = 0.0;
    if (!parse_double(item, x)) {
      return reject(RowError::kNumber, std::string(name) + "[" + std::to_string(out.size()) + "] '" +
                                           std::string(trim(item).substr(0, 32)) + "' is not a number");
    }
    out.push_back(x);
    if (end == std::string_view::npos) break;
    pos = end + 1;
  }
  return {};
}

LineResult cell_floats(std::string_view cell, const char* name, std::vector<float>& out, std::vector<double>& scratch) {
  AIRS_TRY(cell_doubles(cell, name, scratch));
  out.resize(scratch.size());
  for (std::size_t i = 0; i < scratch.size(); ++i) {
    if (!to_float(scratch[i], out[i])) return reject(RowError::kRange, std::string(name) + "[" + std::to_string(i) + "] exceeds the float range");
  }
  return {};
}

LineResult cell_double(std::string_view cell, const char* name, double& out) {
  if (!parse_double(cell, out)) return reject(RowError::kNumber, std::string(name) + " '" + std::string(trim(cell).substr(0, 32)) + "' is not a number");
  return {};
}

LineResult cell_int(std::string_view cell, const char* name, int& out) {
  std::int64_t v = 0;
  if (!parse_int64(cell, v)) return reject(RowError::kNumber, std::string(name) + " '" + std::string(trim(cell).substr(0, 32)) + "' is not an integer");
  return to_int(v, name, out);
}

LineResult cell_bool(std::string_view cell, const char* name, bool& out) {
  cell = trim(cell);
  if (cell == "1" || cell == "true") {
    out = true;
  } else if (cell == "0" || cell == "false") {
    out = false;
  } else {
    return reject(RowError::kNumber, std::string(name) + " '" + std::string(cell.substr(0, 32)) + "' is not 0/1/true/false");
  }
  return {};
}

// ---- JSON values ------------------------------------------------------------------------------

using nlohmann::json;

LineResult json_double(const json& v, const char* name, double& out) {
  if (!v.is_number()) return reject(RowError::kNumber, std::string(name) + " is not a number");
  out = v.get<double>();
  return {};
}

LineResult json_doubles(const json& v, const char* name, std::vector<double>& out) {
  out.clear();
  if (!v.is_array()) return reject(RowError::kNumber, std::string(name) + " is not an array of numbers");
  for (const auto& x : v) {
    if (!x.is_number()) return reject(RowError::kNumber, std::string(name) + "[" + std::to_string(out.size()) + "] is not a number");
    out.push_back(x.get<double>());
  }
  return {};
}

LineResult json_floats(const json& v, const char* name, std::vector<float>& out, std::vector<double>& scratch) {
  AIRS_TRY(json_doubles(v, name, scratch));
  out.resize(scratch.size());
  for (std::size_t i = 0; i < scratch.size(); ++i) {
    if (!to_float(scratch[i], out[i])) return reject(RowError::kRange, std::string(name) + "[" + std::to_string(i) + "] exceeds the float range");
  }
  return {};
}

LineResult json_int(const json& v, const char* name, int& out) {
  if (v.is_number_unsigned()) {
    const std::uint64_t u = v.get<std::uint64_t>();
    if (u > static_cast<std::uint64_t>(std::numeric_limits<std::int32_t>::max())) {
      return reject(RowError::kRange, std::string(name) + " = " + std::to_string(u) + " does not fit 32 bits");
    }
    out = static_cast<int>(u);
    return {};
  }
  if (!v.is_number_integer()) return reject(RowError::kNumber, std::string(name) + " is not an integer");
  return to_int(v.get<std::int64_t>(), name, out);
}

}  // namespace

TelemetryParser::TelemetryParser(const Layout& layout, Format format) : layout_(layout), format_(format) {}

void TelemetryParser::read_header(std::string_view line, std::size_t line_no) {
  std::vector<bool> seen(kNumColumns, false);
  std::size_t pos = 0;
  const std::string where = "line " + std::to_string(line_no) + ": CSV header: ";
  while (true) {
    const std::size_t end = line.find(',', pos);
    const std::string_view name = trim(line.substr(pos, end == std::string_view::npos ? std::string_view::npos : end - pos));
    const int c = column_of(name);
    if (c < 0) throw TelemetryFormatError(where + "unknown column '" + std::string(name.substr(0, 64)) + "'");
    if (seen[c]) throw TelemetryFormatError(where + "column '" + std::string(name) + "' appears twice");
    seen[c] = true;
    columns_.push_back(c);
    if (end == std::string_view::npos) break;
    pos = end + 1;
  }
  for (int c = 0; c < kNumColumns; ++c) {
    if (!seen[c] && !optional_column(c)) throw TelemetryFormatError(where + "column '" + kColumnNames[c] + "' is missing");
  }
  has_long_ = seen[kGLast];
  header_seen_ = true;
}

LineResult TelemetryParser::feed(std::string_view line, std::size_t line_no, Row& row) {
  const std::string_view t = trim(line);
  if (t.empty() || t.front() == '#') return {};
  if (format_ == Format::kAuto) format_ = t.front() == '{' ? Format::kJsonLines : Format::kCsv;
  if (format_ == Format::kCsv) {
    if (!header_seen_) {
      read_header(t, line_no);
      return {};
    }
    AIRS_TRY(parse_csv(t, row));
  } else {
    AIRS_TRY(parse_json(t, row));
  }
  return check(row);
}

LineResult TelemetryParser::feed_too_long(std::string_view prefix, std::size_t line_no, std::size_t limit) {
  std::string_view t = prefix;
  while (!t.empty() && (t.front() == ' ' || t.front() == '\t')) t.remove_prefix(1);
  if (!t.empty() && t.front() == '#') return {};
  if (format_ == Format::kAuto && !t.empty()) format_ = t.front() == '{' ? Format::kJsonLines : Format::kCsv;
  if ((format_ == Format::kCsv || format_ == Format::kAuto) && !header_seen_) {
    throw TelemetryFormatError("line " + std::to_string(line_no) + ": the CSV header is longer than " + std::to_string(limit) +
                               " bytes");
  }
  return reject(RowError::kTooLong, "longer than " + std::to_string(limit) + " bytes (the rows of this scenario need less)");
}

LineResult TelemetryParser::parse_csv(std::string_view line, Row& row) {
  std::size_t fields = 1;
  for (char ch : line) fields += ch == ',' ? 1 : 0;
  if (fields != columns_.size()) {
    return reject(RowError::kFields, std::to_string(fields) + " fields, the header has " + std::to_string(columns_.size()));
  }
  row = Row{};
  std::vector<double> scratch;
  std::size_t pos = 0;
  for (const int c : columns_) {
    const std::size_t end = line.find(',', pos);
    const std::string_view cell = line.substr(pos, end == std::string_view::npos ? std::string_view::npos : end - pos);
    pos = end == std::string_view::npos ? line.size() : end + 1;
    const char* name = kColumnNames[c];
    switch (c) {
      case kEpisode: AIRS_TRY(cell_int(cell, name, row.episode)); break;
      case kLongIndex: AIRS_TRY(cell_int(cell, name, row.long_index)); break;
      case kShortIndex: AIRS_TRY(cell_int(cell, name, row.short_index)); break;
      case kWorkload: AIRS_TRY(cell_doubles(cell, name, row.workload_bits)); break;
      case kHAs: AIRS_TRY(cell_floats(cell, name, row.h_as, scratch)); break;
      case kHUa: AIRS_TRY(cell_floats(cell, name, row.h_ua, scratch)); break;
      case kPrevRate: AIRS_TRY(cell_doubles(cell, name, row.prev_rate_bps)); break;
      case kPosition:
        AIRS_TRY(cell_doubles(cell, name, scratch));
        AIRS_TRY(sized(scratch, 3, name));
        for (int i = 0; i < 3; ++i) row.airs_position_m[static_cast<std::size_t>(i)] = scratch[static_cast<std::size_t>(i)];
        break;
      case kGridIndex: AIRS_TRY(cell_int(cell, name, row.airs_grid_index)); break;
      case kOffloadRatio: AIRS_TRY(cell_doubles(cell, name, row.offload_ratio)); break;
      case kAirsPhase: AIRS_TRY(cell_doubles(cell, name, row.airs_phase)); break;
      case kSinr: AIRS_TRY(cell_doubles(cell, name, row.sinr)); break;
      case kRate: AIRS_TRY(cell_doubles(cell, name, row.rate_bps)); break;
      case kLatency: AIRS_TRY(cell_doubles(cell, name, row.latency_s)); break;
      case kEnergy: AIRS_TRY(cell_doubles(cell, name, row.energy_j)); break;
      case kUtility: AIRS_TRY(cell_doubles(cell, name, row.utility)); break;
      case kROut: AIRS_TRY(cell_doubles(cell, name, row.r_out)); break;
      case kReward: AIRS_TRY(cell_double(cell, name, row.reward)); break;
      case kEpisodeEnd: AIRS_TRY(cell_bool(cell, name, row.episode_end)); break;
      case kGLast: AIRS_TRY(cell_floats(cell, name, row.g_last, scratch)); break;
      case kPolicyVersion: {
        std::int64_t v = 0;
        if (!parse_int64(cell, v) || v < 0) return reject(RowError::kNumber, "policy_version is not a non-negative integer");
        row.policy_version = static_cast<std::uint64_t>(v);
        break;
      }
      default: break;
    }
  }
  return {};
}

LineResult TelemetryParser::parse_json(std::string_view line, Row& row) {
  const json j = json::parse(line.begin(), line.end(), nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) return reject(RowError::kSyntax, "not valid JSON");
  if (!j.is_object()) return reject(RowError::kSyntax, "not a JSON object");
  row = Row{};
  std::vector<double> scratch;
  std::vector<bool> seen(kNumColumns, false);
  for (auto it = j.begin(); it != j.end(); ++it) {
    const int c = column_of(it.key());
    if (c < 0) return reject(RowError::kFields, "unknown key '" + it.key().substr(0, 64) + "'");
    seen[static_cast<std::size_t>(c)] = true;
    const json& v = it.value();
    const char* name = kColumnNames[c];
    switch (c) {
      case kEpisode: AIRS_TRY(json_int(v, name, row.episode)); break;
      case kLongIndex: AIRS_TRY(json_int(v, name, row.long_index)); break;
      case kShortIndex: AIRS_TRY(json_int(v, name, row.short_index)); break;
      case kWorkload: AIRS_TRY(json_doubles(v, name, row.workload_bits)); break;
      case kHAs: AIRS_TRY(json_floats(v, name, row.h_as, scratch)); break;
      case kHUa: AIRS_TRY(json_floats(v, name, row.h_ua, scratch)); break;
      case kPrevRate: AIRS_TRY(json_doubles(v, name, row.prev_rate_bps)); break;
      case kPosition:
        AIRS_TRY(json_doubles(v, name, scratch));
        AIRS_TRY(sized(scratch, 3, name));
        for (int i = 0; i < 3; ++i) row.airs_position_m[static_cast<std::size_t>(i)] = scratch[static_cast<std::size_t>(i)];
        break;
      case kGridIndex: AIRS_TRY(json_int(v, name, row.airs_grid_index)); break;
      case kOffloadRatio: AIRS_TRY(json_doubles(v, name, row.offload_ratio)); break;
      case kAirsPhase: AIRS_TRY(json_doubles(v, name, row.airs_phase)); break;
      case kSinr: AIRS_TRY(json_doubles(v, name, row.sinr)); break;
      case kRate: AIRS_TRY(json_doubles(v, name, row.rate_bps)); break;
      case kLatency: AIRS_TRY(json_doubles(v, name, row.latency_s)); break;
      case kEnergy: AIRS_TRY(json_doubles(v, name, row.energy_j)); break;
      case kUtility: AIRS_TRY(json_doubles(v, name, row.utility)); break;
      case kROut: AIRS_TRY(json_doubles(v, name, row.r_out)); break;
      case kReward: AIRS_TRY(json_double(v, name, row.reward)); break;
      case kEpisodeEnd:
        if (v.is_boolean()) {
          row.episode_end = v.get<bool>();
        } else if (v.is_number_integer() && (v.get<std::int64_t>() == 0 || v.get<std::int64_t>() == 1)) {
          row.episode_end = v.get<std::int64_t>() == 1;
        } else {
          return reject(RowError::kNumber, "episode_end is not a boolean");
        }
        break;
      case kGLast:
        AIRS_TRY(json_floats(v, name, row.g_last, scratch));
        has_long_ = has_long_ || !row.g_last.empty();
        break;
      case kPolicyVersion:
        if (!v.is_number_unsigned()) return reject(RowError::kNumber, "policy_version is not a non-negative integer");
        row.policy_version = v.get<std::uint64_t>();
        break;
      default: break;
    }
  }
  for (int c = 0; c < kNumColumns; ++c) {
    if (!seen[static_cast<std::size_t>(c)] && !optional_column(c)) return reject(RowError::kFields, std::string("key '") + kColumnNames[c] + "' is missing");
  }
  return {};
}

LineResult TelemetryParser::check(Row& r) {
  const Layout& l = layout_;
  const std::size_t k = l.num_ues, m = l.ap_antennas, na = l.airs_elements;
  AIRS_TRY(sized(r.workload_bits, k, "workload_bits"));
  AIRS_TRY(sized(r.h_as, 2 * na * m, "h_as"));
  AIRS_TRY(sized(r.h_ua, 2 * na * k, "h_ua"));
  AIRS_TRY(sized(r.prev_rate_bps, k, "prev_rate_bps"));
  AIRS_TRY(sized(r.offload_ratio, k, "offload_ratio"));
  AIRS_TRY(sized(r.airs_phase, na, "airs_phase"));
  AIRS_TRY(sized(r.sinr, k, "sinr"));
  AIRS_TRY(sized(r.rate_bps, k, "rate_bps"));
  AIRS_TRY(sized(r.latency_s, k, "latency_s"));
  AIRS_TRY(sized(r.energy_j, k, "energy_j"));
  AIRS_TRY(sized(r.utility, k, "utility"));
  AIRS_TRY(sized(r.r_out, k, "r_out"));
  // A CSV with a g_last column fills it where a long interval starts; anywhere it is given it is G (M x K).
  if (!r.g_last.empty() || (format_ == Format::kCsv && has_long_ && r.short_index == 0)) {
    AIRS_TRY(sized(r.g_last, 2 * m * k, "g_last"));
  }

  AIRS_TRY(finite(r.workload_bits, "workload_bits"));
  AIRS_TRY(finite(r.h_as, "h_as"));
  AIRS_TRY(finite(r.h_ua, "h_ua"));
  AIRS_TRY(finite(r.prev_rate_bps, "prev_rate_bps"));
  AIRS_TRY(finite(r.airs_position_m, "airs_position_m"));
  AIRS_TRY(finite(r.offload_ratio, "offload_ratio"));
  AIRS_TRY(finite(r.airs_phase, "airs_phase"));
  AIRS_TRY(finite(r.sinr, "sinr"));
  AIRS_TRY(finite(r.rate_bps, "rate_bps"));
  AIRS_TRY(finite(r.latency_s, "latency_s"));
  AIRS_TRY(finite(r.energy_j, "energy_j"));
  AIRS_TRY(finite(r.utility, "utility"));
  AIRS_TRY(finite(r.r_out, "r_out"));
  AIRS_TRY(finite(r.g_last, "g_last"));
  if (!std::isfinite(r.reward)) return reject(RowError::kNonFinite, "reward is not finite");

  if (r.episode < 0 || r.long_index < 0 || r.long_index >= l.long_per_episode || r.short_index < 0 ||
      r.short_index >= l.short_per_long) {
    std::ostringstream os;
    os << "clock (" << r.episode << ", " << r.long_index << ", " << r.short_index << ") outside episode >= 0, long_index in [0, "
       << l.long_per_episode << "), short_index in [0, " << l.short_per_long << ")";
    return reject(RowError::kRange, os.str());
  }
  if (r.airs_grid_index < 0 || r.airs_grid_index >= l.grid_size) {
    return reject(RowError::kRange, "airs_grid_index " + std::to_string(r.airs_grid_index) + " outside [0, " + std::to_string(l.grid_size) + ")");
  }
  AIRS_TRY(within(r.workload_bits, 0.0, 1e12, "workload_bits"));
  AIRS_TRY(within(r.prev_rate_bps, 0.0, 1e15, "prev_rate_bps"));
  AIRS_TRY(within(r.offload_ratio, 0.0, 1.0, "offload_ratio"));
  AIRS_TRY(within(r.r_out, -1.0, 0.0, "r_out"));
  constexpr double kBig = std::numeric_limits<double>::max();
  AIRS_TRY(within(r.sinr, 0.0, kBig, "sinr"));
  AIRS_TRY(within(r.rate_bps, 0.0, kBig, "rate_bps"));
  AIRS_TRY(within(r.latency_s, 0.0, kBig, "latency_s"));
  AIRS_TRY(within(r.energy_j, 0.0, kBig, "energy_j"));

  // Strictly after the last accepted row (gaps are lost measurements, not errors).
  const int cur[3] = {r.episode, r.long_index, r.short_index};
  if (have_last_ && !std::lexicographical_compare(last_, last_ + 3, cur, cur + 3)) {
    std::ostringstream os;
    os << "clock (" << cur[0] << ", " << cur[1] << ", " << cur[2] << ") is not after the previous row's (" << last_[0] << ", "
       << last_[1] << ", " << last_[2] << ")";
    return reject(RowError::kOrder, os.str());
  }
  have_last_ = true;
  for (int i = 0; i < 3; ++i) last_[i] = cur[i];
  return {LineResult::Kind::kRow, RowError::kNone, {}};
}

void LongTracker::on_row(const Row& row, std::optional<LongStart>& start, std::optional<LongEnd>& end) {
  start.reset();
  end.reset();
  if (active_ && (row.episode != cur_.episode || row.long_index != cur_.long_index)) {
    ++incomplete_;  // a gap took this interval's last rows
    active_ = false;
  }
  if (row.short_index == 0 && !row.g_last.empty()) {
    active_ = true;
    rows_ = 0;
    cur_ = LongEnd{};
    cur_.episode = row.episode;
    cur_.long_index = row.long_index;
    cur_.airs_position_m = row.airs_position_m;
    cur_.airs_grid_index = row.airs_grid_index;
    cur_.g_last = row.g_last;
    LongStart s;
    s.episode = row.episode;
    s.long_index = row.long_index;
    s.airs_position_m = row.airs_position_m;
    s.airs_grid_index = row.airs_grid_index;
    s.g_last = row.g_last;
    const bool follows = have_prev_ && prev_episode_ == row.episode && prev_long_ + 1 == row.long_index;
    s.last_long_reward = follows ? prev_reward_ : 0.0;
    start = std::move(s);
  }
  if (!active_) return;
  cur_.reward += row.reward;
  ++rows_;
  if (row.short_index == layout_.short_per_long - 1) {
    active_ = false;
    if (rows_ == layout_.short_per_long) {
      cur_.episode_end = row.episode_end;
      have_prev_ = true;
      prev_episode_ = cur_.episode;
      prev_long_ = cur_.long_index;
      prev_reward_ = cur_.reward;
      end = cur_;
    } else {
      ++incomplete_;
    }
  }
}

std::size_t default_max_line_bytes(const Layout& l) {
  const std::size_t k = l.num_ues, m = l.ap_antennas, na = l.airs_elements;
  // workload, prev_rate, ratio and the six results: K each; h_as, h_ua, the
  // phases, g_last; the position and the scalars.
  const std::size_t numbers = 9 * k + 2 * na * m + 2 * na * k + na + 2 * m * k + 3 + 8;
  return 64 * numbers + 64 * 1024;
}

LineReader::LineReader(std::istream& in, std::size_t max_bytes) : in_(in), max_(max_bytes) {}

bool LineReader::next(Line& line) {
  buf_.clear();
  std::size_t bytes = 0;
  bool any = false;
  std::streambuf* sb = in_.rdbuf();
  if (sb == nullptr) return false;
  for (int c = sb->sbumpc(); c != std::char_traits<char>::eof(); c = sb->sbumpc()) {
    any = true;
    if (c == '\n') break;
    if (bytes < max_) buf_.push_back(static_cast<char>(c));
    ++bytes;
  }
  if (!any) return false;
  line.text = buf_;
  line.too_long = bytes > max_;
  line.bytes = bytes;
  return true;
}

}  // namespace airs::telemetry
