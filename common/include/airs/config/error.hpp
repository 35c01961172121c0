// The one exception of configuration: a value, key or file that cannot be
// used. what() names the key path (`scenario.radio.bandwidth_hz: ...`) or the
// file. Every program catches it in main, prints that one line and exits 2.
#pragma once

#include <stdexcept>

namespace airs::config {

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace airs::config
