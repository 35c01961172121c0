// The step dump, schema `airs-mec-step/1` (DESIGN §1.5): one short interval
// as JSON with every input and result, for debugging a scenario and for
// checking the simulator against an independent implementation.
#pragma once

#include <nlohmann/json.hpp>

#include "airs/env/scenario.hpp"

namespace airs::env {

inline constexpr const char* kStepDumpSchema = "airs-mec-step/1";

// Complex matrix as {"re": [[...]], "im": [[...]]}, row-major.
nlohmann::ordered_json complex_matrix_json(const MatrixXc& m);

nlohmann::ordered_json dump_interval(const Scenario& sc, const State& st, const ShortAction& action,
                             const Outcome& out);

}  // namespace airs::env
