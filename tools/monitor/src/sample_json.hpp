// The contract's samples as JSON objects (airs_monitor echo): one key per IDL
// field, in IDL order. Long sequences are summarised unless `full` is set.
// Pure functions.
#pragma once

#include <nlohmann/json.hpp>

#include "airs_mec.h"

namespace airs::ops {

struct JsonOptions {
  bool full = false;            // print every element of every sequence
  std::size_t max_inline = 8;   // without `full`, longer sequences become {len, min, max, mean, head}
};

nlohmann::ordered_json to_json(const msg::SampleHeader& h);
nlohmann::ordered_json to_json(const msg::ShortState& s, const JsonOptions& o);
nlohmann::ordered_json to_json(const msg::ShortAction& s, const JsonOptions& o);
nlohmann::ordered_json to_json(const msg::StepOutcome& s, const JsonOptions& o);
nlohmann::ordered_json to_json(const msg::LongState& s, const JsonOptions& o);
nlohmann::ordered_json to_json(const msg::LongAction& s, const JsonOptions& o);
nlohmann::ordered_json to_json(const msg::LongOutcome& s, const JsonOptions& o);
nlohmann::ordered_json to_json(const msg::PolicyWeights& s, const JsonOptions& o);
nlohmann::ordered_json to_json(const msg::RunControl& s, const JsonOptions& o);
nlohmann::ordered_json to_json(const msg::Heartbeat& s, const JsonOptions& o);

}  // namespace airs::ops
