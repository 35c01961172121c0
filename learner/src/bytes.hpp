// Little helpers of the intake's byte formats (ledger.cpp): numbers and
// length-prefixed vectors of numbers in the archive's encoding
// (airs/state/archive.hpp: little-endian on every host), with reads that
// throw state::StateError("checkpoint truncated") instead of running past
// the end. Internal to learner_core; new formats describe themselves with
// io() and state::Writer / state::Reader instead.
#pragma once

#include <cstdint>
#include <vector>

#include "airs/state/archive.hpp"

namespace airs::learn::bytes {

template <typename T>
void put(std::vector<std::uint8_t>& out, const T& v) {
  state::BasicWriter<std::vector<std::uint8_t>> w(out);
  w(v);
}

template <typename T>
void put_vec(std::vector<std::uint8_t>& out, const std::vector<T>& v) {
  static_assert(state::kNumber<T>);
  state::BasicWriter<std::vector<std::uint8_t>> w(out);
  w(v);
}

template <typename T>
T get(const std::uint8_t*& p, const std::uint8_t* end) {
  static_assert(state::kNumber<T>);
  if (static_cast<std::size_t>(end - p) < sizeof(T)) throw state::StateError("checkpoint truncated");
  const T v = state::le::load<T>(p);
  p += sizeof(T);
  return v;
}

template <typename T>
void get_vec(const std::uint8_t*& p, const std::uint8_t* end, std::vector<T>& v) {
  const auto n = get<std::uint64_t>(p, end);
  if (n > static_cast<std::uint64_t>(end - p) / sizeof(T)) throw state::StateError("checkpoint truncated");
  v.resize(n);
  state::le::load_n(p, n, v.data());
  p += n * sizeof(T);
}

}  // namespace airs::learn::bytes
