// The one binary serialiser of the project's state files: a Writer and a
// Reader that share each structure's layout through one description,
//
//   template <class A> void io(A& a, Thing& t) { a(t.count)(t.name)(t.rows); }
//
// (a free function found by argument-dependent lookup, or a member
// `template <class A> void io(A& a)`), run by save() with a Writer and by
// load() with a Reader. A description may test `A::kLoading` for what only
// one direction does (a check after reading, a value computed before writing).
//
// On disk, in every direction and on every host:
// - integers and floating-point values: little-endian, sizeof(T) bytes (IEEE
//   754 floats and doubles); bool: one byte, 1 or 0 (any non-zero reads true);
// - std::string and vectors of numbers: a u64 count, then the bytes or the
//   values;
// - std::vector and std::deque of structures, std::map: a u64 count, then
//   each element (a map's as key, value), in order.
// The byte order is fixed at compile time (kBlockCopy): on a little-endian
// host numbers are copied as they are, on a big-endian one byte by byte, so
// both write and read the same bytes.
//
// A Reader never reads past its end: a short input throws FormatError naming
// what is read (the file, or "trainer checkpoint"), the part being read
// (Reader::part) and the offset. Counts are checked against the bytes left
// before anything is allocated (every element takes at least one byte).
//
// No shared state: Writer and Reader are thread-compatible.
#pragma once

#include <cstdint>
#include <cstring>
#include <deque>
#include <map>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "airs/state/files.hpp"

namespace airs::state {

// Bytes that are not what the reader expects (truncated, a bad magic, a
// count beyond the end, trailing bytes). A StateError, so file-level callers
// catch one type.
class FormatError : public StateError {
 public:
  using StateError::StateError;
};

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__ || __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__,
              "a host of mixed byte order");
inline constexpr bool kHostLittleEndian = __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__;
// Whether numbers in memory are their bytes on disk (copied as blocks). A
// build with AIRS_ARCHIVE_BYTEWISE takes the big-endian host's path, number
// by number, on any host (its test, unit_archive_bytewise).
#ifdef AIRS_ARCHIVE_BYTEWISE
inline constexpr bool kBlockCopy = false;
#else
inline constexpr bool kBlockCopy = kHostLittleEndian;
#endif

// Numbers the archive writes as themselves (bool included, as one byte).
template <class T>
inline constexpr bool kNumber = std::is_arithmetic_v<T> || std::is_enum_v<T>;

namespace le {

// The unsigned integer of N bytes (1, 2, 4 or 8).
template <std::size_t N>
using UintOf = std::conditional_t<N == 1, std::uint8_t,
                                  std::conditional_t<N == 2, std::uint16_t, std::conditional_t<N == 4, std::uint32_t, std::uint64_t>>>;

// The little-endian bytes of one number, byte by byte (any host).
template <class T>
void store(T v, std::uint8_t* dst) {
  static_assert(kNumber<T>);
  if constexpr (std::is_same_v<T, bool>) {
    dst[0] = v ? 1 : 0;
  } else {
    static_assert(sizeof(T) == 1 || sizeof(T) == 2 || sizeof(T) == 4 || sizeof(T) == 8);
    UintOf<sizeof(T)> u;
    std::memcpy(&u, &v, sizeof(T));
    for (std::size_t i = 0; i < sizeof(T); ++i) dst[i] = static_cast<std::uint8_t>(u >> (8 * i));
  }
}

template <class T>
T load(const std::uint8_t* src) {
  static_assert(kNumber<T>);
  if constexpr (std::is_same_v<T, bool>) {
    return src[0] != 0;
  } else {
    using U = UintOf<sizeof(T)>;
    U u = 0;
    for (std::size_t i = 0; i < sizeof(T); ++i) u = static_cast<U>(u | static_cast<U>(static_cast<U>(src[i]) << (8 * i)));
    T v;
    std::memcpy(&v, &u, sizeof(T));
    return v;
  }
}

// n numbers: one copy when kBlockCopy, store() / load() each otherwise.
template <class T>
void store_n(const T* v, std::size_t n, std::uint8_t* dst) {
  if constexpr (kBlockCopy && !std::is_same_v<T, bool>) {
    if (n > 0) std::memcpy(dst, v, n * sizeof(T));
  } else {
    for (std::size_t i = 0; i < n; ++i) store(v[i], dst + i * sizeof(T));
  }
}

template <class T>
void load_n(const std::uint8_t* src, std::size_t n, T* v) {
  if constexpr (kBlockCopy && !std::is_same_v<T, bool>) {
    if (n > 0) std::memcpy(v, src, n * sizeof(T));
  } else {
    for (std::size_t i = 0; i < n; ++i) v[i] = load<T>(src + i * sizeof(T));
  }
}

}  // namespace le

namespace archive_detail {

template <class T, class A, class = void>
struct HasMemberIo : std::false_type {};
template <class T, class A>
struct HasMemberIo<T, A, std::void_t<decltype(std::declval<T&>().io(std::declval<A&>()))>> : std::true_type {};

template <class T>
struct IsVector : std::false_type {};
template <class T, class Al>
struct IsVector<std::vector<T, Al>> : std::true_type {};
// A vector of numbers, written as one block (std::vector<bool> is not one).
template <class T>
struct IsNumbers : std::false_type {};
template <class T, class Al>
struct IsNumbers<std::vector<T, Al>> : std::bool_constant<kNumber<T> && !std::is_same_v<T, bool>> {};
template <class T>
struct IsDeque : std::false_type {};
template <class T, class Al>
struct IsDeque<std::deque<T, Al>> : std::true_type {};
template <class T>
struct IsMap : std::false_type {};
template <class K, class V, class C, class Al>
struct IsMap<std::map<K, V, C, Al>> : std::true_type {};

// The user's description: the member io() or io(a, x) by argument-dependent lookup.
template <class A, class T>
void describe(A& a, T& x) {
  if constexpr (HasMemberIo<T, A>::value) {
    x.io(a);
  } else {
    io(a, x);
  }
}

}  // namespace archive_detail

// Appends to a byte string (std::string or std::vector<std::uint8_t>).
template <class Bytes>
class BasicWriter {
 public:
  static constexpr bool kLoading = false;

  explicit BasicWriter(Bytes& out) : out_(out) {}

  // Descriptions take T& for both directions; a Writer only reads through it.
  template <class T>
  BasicWriter& operator()(const T& v) {
    if constexpr (kNumber<T>) {
      std::uint8_t b[sizeof(T)];
      le::store(v, b);
      raw(ByteSpan(b, sizeof(T)));
    } else if constexpr (std::is_same_v<T, std::string>) {
      count(v.size());
      raw(ByteSpan(v));
    } else if constexpr (archive_detail::IsNumbers<T>::value) {
      using E = typename T::value_type;
      count(v.size());
      if constexpr (kBlockCopy) {
        raw(ByteSpan(v.data(), v.size() * sizeof(E)));
      } else {
        const std::size_t at = out_.size();
        out_.resize(at + v.size() * sizeof(E));
        le::store_n(v.data(), v.size(), reinterpret_cast<std::uint8_t*>(out_.data() + at));
      }
    } else if constexpr (archive_detail::IsVector<T>::value || archive_detail::IsDeque<T>::value) {
      count(v.size());
      for (const auto& x : v) (*this)(x);
    } else if constexpr (archive_detail::IsMap<T>::value) {
      count(v.size());
      for (const auto& [k, x] : v) (*this)(k)(x);
    } else {
      archive_detail::describe(*this, const_cast<T&>(v));
    }
    return *this;
  }

  // `v` as a U (a std::size_t as a u64, say).
  template <class U, class T>
  BasicWriter& as(const T& v) {
    return (*this)(static_cast<U>(v));
  }
  // A value the reader requires to be `v` (a magic number, a flag).
  template <class T>
  BasicWriter& expect(const T& v, const std::string& /*mismatch*/) {
    return (*this)(v);
  }
  // Fixed bytes the reader requires (a magic string).
  BasicWriter& expect_bytes(ByteSpan b, const std::string& /*mismatch*/) {
    raw(b);
    return *this;
  }
  // A vector whose size the reader's already has (a ring of fixed capacity).
  template <class T>
  BasicWriter& fixed(const std::vector<T>& v, const std::string& /*mismatch*/) {
    return (*this)(v);
  }
  // A value that is not a member: get() is written, a Reader passes what it
  // reads to set().
  template <class T, class Get, class Set>
  BasicWriter& proxy(Get&& get, Set&& /*set*/) {
    return (*this)(static_cast<const T&>(get()));
  }
  BasicWriter& part(const char* /*name*/) { return *this; }
  // `n` bytes without a count (their length is written elsewhere): s, whose
  // size the caller has made n.
  BasicWriter& bytes(const std::string& s, std::uint64_t /*n*/) {
    raw(ByteSpan(s));
    return *this;
  }

  void raw(ByteSpan b) {
    if constexpr (std::is_same_v<Bytes, std::string>) {
      out_.append(reinterpret_cast<const char*>(b.data), b.size);
    } else {
      out_.insert(out_.end(), b.data, b.data + b.size);
    }
  }
  std::size_t size() const { return out_.size(); }
  // Room for `more` bytes after those written (one allocation for a string
  // whose bound is known once its first part is out).
  void reserve(std::size_t more) { out_.reserve(out_.size() + more); }

 private:
  void count(std::size_t n) { (*this)(static_cast<std::uint64_t>(n)); }
  Bytes& out_;
};

using Writer = BasicWriter<std::string>;

// Reads what a Writer wrote, from bytes that outlive it.
class Reader {
 public:
  static constexpr bool kLoading = true;

  // `what` names the bytes in errors: a path, "trainer checkpoint".
  Reader(ByteSpan bytes, std::string what) : p_(bytes.data), begin_(bytes.data), end_(bytes.data + bytes.size), what_(std::move(what)) {}

  template <class T>
  Reader& operator()(T& v) {
    if constexpr (kNumber<T>) {
      v = le::load<T>(take(sizeof(T)));
    } else if constexpr (std::is_same_v<T, std::string>) {
      const std::uint64_t n = count(1);
      const auto* b = take(n);
      v.assign(reinterpret_cast<const char*>(b), n);
    } else if constexpr (archive_detail::IsNumbers<T>::value) {
      using E = typename T::value_type;
      const std::uint64_t n = count(sizeof(E));
      const auto* b = take(n * sizeof(E));
      v.resize(n);
      le::load_n(b, n, v.data());
    } else if constexpr (archive_detail::IsVector<T>::value || archive_detail::IsDeque<T>::value) {
      // Element by element: a forged count runs out of bytes before it
      // allocates more than a few times what the input holds.
      v.clear();
      for (std::uint64_t n = count(1); n > 0; --n) (*this)(v.emplace_back());
    } else if constexpr (archive_detail::IsMap<T>::value) {
      v.clear();
      for (std::uint64_t n = count(1); n > 0; --n) {
        typename T::key_type k{};
        (*this)(k);
        auto [it, fresh] = v.try_emplace(k);
        if (!fresh) fail("a key repeated at byte " + std::to_string(offset()));
        (*this)(it->second);
      }
    } else {
      archive_detail::describe(*this, v);
    }
    return *this;
  }

  template <class U, class T>
  Reader& as(T& v) {
    U u{};
    (*this)(u);
    v = static_cast<T>(u);
    if (static_cast<U>(v) != u) fail(std::to_string(u) + " out of range at byte " + std::to_string(offset()));
    return *this;
  }
  template <class T>
  Reader& expect(const T& want, const std::string& mismatch) {
    T got{};
    (*this)(got);
    if (!(got == want)) fail(mismatch);
    return *this;
  }
  Reader& expect_bytes(ByteSpan want, const std::string& mismatch) {
    if (left() < want.size || std::memcmp(p_, want.data, want.size) != 0) fail(mismatch);
    p_ += want.size;
    return *this;
  }
  template <class T>
  Reader& fixed(std::vector<T>& v, const std::string& mismatch) {
    const std::uint8_t* at = p_;
    std::uint64_t n = 0;
    (*this)(n);
    if (n != v.size()) fail(mismatch);
    p_ = at;
    return (*this)(v);
  }
  template <class T, class Get, class Set>
  Reader& proxy(Get&& /*get*/, Set&& set) {
    T v{};
    (*this)(v);
    set(std::move(v));
    return *this;
  }
  Reader& part(const char* name) {
    part_ = name;
    return *this;
  }

  Reader& bytes(std::string& s, std::uint64_t n) {
    const auto* b = take(n);
    s.assign(reinterpret_cast<const char*>(b), static_cast<std::size_t>(n));
    return *this;
  }

  // The next n bytes, in place.
  ByteSpan raw(std::uint64_t n) { return ByteSpan(take(n), static_cast<std::size_t>(n)); }
  std::uint64_t left() const { return static_cast<std::uint64_t>(end_ - p_); }
  std::uint64_t offset() const { return static_cast<std::uint64_t>(p_ - begin_); }
  // Throws unless every byte was read.
  void finish() const {
    if (p_ != end_) fail(std::to_string(left()) + " trailing bytes after byte " + std::to_string(offset()));
  }
  [[noreturn]] void fail(const std::string& why) const {
    throw FormatError(what_ + ": " + why + (part_ != nullptr ? std::string(" (") + part_ + ")" : std::string()));
  }

 private:
  const std::uint8_t* take(std::uint64_t n) {
    if (left() < n) {
      fail("truncated at byte " + std::to_string(offset()) + ": " + std::to_string(n) + " bytes needed, " +
           std::to_string(left()) + " left");
    }
    const std::uint8_t* at = p_;
    p_ += n;
    return at;
  }
  // A u64 count of elements of at least `min_bytes` bytes each, checked
  // against the bytes left.
  std::uint64_t count(std::uint64_t min_bytes) {
    std::uint64_t n = 0;
    (*this)(n);
    if (n > left() / min_bytes) {
      fail("truncated at byte " + std::to_string(offset()) + ": a count of " + std::to_string(n) + " with " +
           std::to_string(left()) + " bytes left");
    }
    return n;
  }

  const std::uint8_t* p_;
  const std::uint8_t* begin_;
  const std::uint8_t* end_;
  std::string what_;
  const char* part_ = nullptr;
};

}  // namespace airs::state
