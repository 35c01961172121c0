// Little helpers of the learner_core byte formats (the ledgers and the
// checkpoint framing): fixed-size values and length-prefixed vectors in host
// byte order (x86-64 and AArch64 Linux: little-endian), with reads that throw
// state::StateError("... truncated") instead of running past the end.
// Internal to learner_core.
#pragma once

#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "airs/state/files.hpp"

namespace airs::learn::bytes {

template <typename T>
void put(std::vector<std::uint8_t>& out, const T& v) {
  const auto* b = reinterpret_cast<const std::uint8_t*>(&v);
  out.insert(out.end(), b, b + sizeof(T));
}

template <typename T>
void put_vec(std::vector<std::uint8_t>& out, const std::vector<T>& v) {
  put<std::uint64_t>(out, v.size());
  const auto* b = reinterpret_cast<const std::uint8_t*>(v.data());
  out.insert(out.end(), b, b + v.size() * sizeof(T));
}

template <typename T>
T get(const std::uint8_t*& p, const std::uint8_t* end) {
  if (static_cast<std::size_t>(end - p) < sizeof(T)) throw state::StateError("checkpoint truncated");
  T v;
  std::memcpy(&v, p, sizeof(T));
  p += sizeof(T);
  return v;
}

template <typename T>
void get_vec(const std::uint8_t*& p, const std::uint8_t* end, std::vector<T>& v) {
  const auto n = get<std::uint64_t>(p, end);
  if (n > static_cast<std::uint64_t>(end - p) / sizeof(T)) throw state::StateError("checkpoint truncated");
  v.resize(n);
  std::memcpy(v.data(), p, n * sizeof(T));
  p += n * sizeof(T);
}

}  // namespace airs::learn::bytes
