// Compatibility names: the strict YAML reader lives in the configuration
// library (airs/config/yaml_reader.hpp). Include that header in new code.
#pragma once

#include "airs/config/yaml_reader.hpp"
#include "airs/env/config.hpp"

namespace airs::env {

using config::YamlReader;
using config::describe;

}  // namespace airs::env
