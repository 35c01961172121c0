// The binary archive (airs/state/archive.hpp): the bytes it writes, spelled
// out by hand; the fast block copy against the byte-by-byte encoding a
// big-endian host uses; one description for save and load; and the refusal
// of truncated, foreign and trailing input with an error naming it.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <deque>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "airs/state/archive.hpp"

namespace {

using airs::state::ByteSpan;
using airs::state::FormatError;
using airs::state::Reader;
using airs::state::Writer;
namespace le = airs::state::le;

std::string bytes(std::initializer_list<int> b) {
  std::string s;
  for (int v : b) s.push_back(static_cast<char>(v));
  return s;
}

template <class T>
std::string written(const T& v) {
  std::string out;
  Writer w(out);
  w(v);
  return out;
}

template <class T>
T read_back(const std::string& s) {
  T v{};
  Reader r(s, "test bytes");
  r(v);
  r.finish();
  return v;
}

TEST(Archive, NumbersAreLittleEndian) {
  EXPECT_EQ(written(std::uint32_t{0x01020304}), bytes({4, 3, 2, 1}));
  EXPECT_EQ(written(std::uint16_t{0xA1B2}), bytes({0xB2, 0xA1}));
  EXPECT_EQ(written(std::int32_t{-2}), bytes({0xFE, 0xFF, 0xFF, 0xFF}));
  EXPECT_EQ(written(std::uint64_t{0x0102030405060708}), bytes({8, 7, 6, 5, 4, 3, 2, 1}));
  EXPECT_EQ(written(1.0f), bytes({0, 0, 0x80, 0x3F}));                  // IEEE 754 0x3F800000
  EXPECT_EQ(written(-2.5), bytes({0, 0, 0, 0, 0, 0, 0x04, 0xC0}));     // 0xC004000000000000
  EXPECT_EQ(written(true), bytes({1}));
  EXPECT_EQ(written(false), bytes({0}));
  EXPECT_EQ(read_back<std::uint32_t>(bytes({4, 3, 2, 1})), 0x01020304u);
  EXPECT_EQ(read_back<double>(bytes({0, 0, 0, 0, 0, 0, 0x04, 0xC0})), -2.5);
  EXPECT_EQ(read_back<std::int32_t>(bytes({0xFE, 0xFF, 0xFF, 0xFF})), -2);
  EXPECT_TRUE(read_back<bool>(bytes({7})));
}

// store_n / load_n copy blocks on this host; a big-endian host runs store()
// / load() per number, which must give the same bytes.
TEST(Archive, BlockCopyEqualsTheByteByByteEncoding) {
  const std::vector<float> f = {1.0f, -0.0f, 3.25e-7f, std::numeric_limits<float>::infinity(), -1e30f};
  const std::vector<std::int64_t> i = {0, -1, std::numeric_limits<std::int64_t>::min(), 0x0102030405060708};
  std::vector<std::uint8_t> block(f.size() * 4), each(f.size() * 4);
  le::store_n(f.data(), f.size(), block.data());
  for (std::size_t k = 0; k < f.size(); ++k) le::store(f[k], each.data() + 4 * k);
  EXPECT_EQ(block, each);
  // Both against the bytes by arithmetic, which holds on any host (and so
  // also fails the bytewise build, where store_n is store() per number).
  for (std::size_t k = 0; k < f.size(); ++k) {
    std::uint32_t u = 0;
    std::memcpy(&u, &f[k], 4);
    for (int b = 0; b < 4; ++b) EXPECT_EQ(block[4 * k + b], (u >> (8 * b)) & 0xFFu) << "float " << k << " byte " << b;
  }
  std::vector<std::uint8_t> block8(i.size() * 8), each8(i.size() * 8);
  le::store_n(i.data(), i.size(), block8.data());
  for (std::size_t k = 0; k < i.size(); ++k) le::store(i[k], each8.data() + 8 * k);
  EXPECT_EQ(block8, each8);
  std::vector<float> back(f.size());
  le::load_n(each.data(), f.size(), back.data());
  EXPECT_EQ(back, f);
  for (std::size_t k = 0; k < f.size(); ++k) EXPECT_EQ(le::load<float>(each.data() + 4 * k), f[k]);
  // A vector of numbers: its count, then the block.
  EXPECT_EQ(written(std::vector<std::uint16_t>{1, 0x0203}), bytes({2, 0, 0, 0, 0, 0, 0, 0, 1, 0, 3, 2}));
  // Into a byte vector, an empty vector of numbers included: the same bytes.
  std::vector<std::uint8_t> into;
  airs::state::BasicWriter<std::vector<std::uint8_t>> wv(into);
  wv(std::vector<float>{})(f);
  std::string s;
  Writer ws(s);
  ws(std::vector<float>{})(f);
  EXPECT_EQ(std::string(into.begin(), into.end()), s);
}

TEST(Archive, StringsVectorsAndMapsAreCounted) {
  EXPECT_EQ(written(std::string("ab")), bytes({2, 0, 0, 0, 0, 0, 0, 0, 'a', 'b'}));
  const std::map<std::uint32_t, std::string> m = {{2, "x"}, {1, ""}};
  EXPECT_EQ(written(m), bytes({2, 0, 0, 0, 0, 0, 0, 0,                         // count
                               1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0,            // 1: ""
                               2, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0, 'x'}));    // 2: "x"
  EXPECT_EQ((read_back<std::map<std::uint32_t, std::string>>(written(m))), m);
  const std::deque<std::string> d = {"p", "qr"};
  EXPECT_EQ(read_back<std::deque<std::string>>(written(d)), d);
  const std::vector<std::vector<float>> nested = {{1.0f}, {}, {2.0f, 3.0f}};
  EXPECT_EQ(read_back<std::vector<std::vector<float>>>(written(nested)), nested);
}

// A structure described once, with a member io() and a free one.
struct Inner {
  std::int32_t a = 0;
  std::vector<double> xs;
  bool operator==(const Inner& o) const { return a == o.a && xs == o.xs; }
};
template <class A>
void io(A& ar, Inner& x) {
  ar(x.a)(x.xs);
}

struct Outer {
  std::uint64_t id = 0;
  std::size_t n = 0;
  std::map<std::uint64_t, Inner> inner;
  std::vector<float> fixed = std::vector<float>(3);
  bool flag = false;
  template <class A>
  void io(A& ar) {
    ar.part("head").expect(std::uint32_t{0xABCD}, "bad magic");
    ar(id).template as<std::uint64_t>(n);
    ar.part("body")(inner).fixed(fixed, "another width")(flag);
  }
};

Outer sample() {
  Outer o;
  o.id = 77;
  o.n = 5;
  o.inner[3] = {-4, {0.5, 1.5}};
  o.inner[9] = {8, {}};
  o.fixed = {1.0f, 2.0f, 3.0f};
  o.flag = true;
  return o;
}

TEST(Archive, OneDescriptionSavesAndLoads) {
  const Outer o = sample();
  const std::string s = written(o);
  EXPECT_EQ(s.substr(0, 4), bytes({0xCD, 0xAB, 0, 0}));
  const Outer back = read_back<Outer>(s);
  EXPECT_EQ(back.id, 77u);
  EXPECT_EQ(back.n, 5u);
  EXPECT_EQ(back.inner, o.inner);
  EXPECT_EQ(back.fixed, o.fixed);
  EXPECT_TRUE(back.flag);
  EXPECT_EQ(written(back), s);
  // 4 (magic) + 8 + 8 + map (8 + 2 * (8 + 4 + 8) + 2 * 8) + fixed (8 + 12) + 1
  EXPECT_EQ(s.size(), 4u + 16u + 8u + 40u + 16u + 20u + 1u);
}

std::string error_of(const std::string& s) {
  try {
    read_back<Outer>(s);
  } catch (const FormatError& e) {
    return e.what();
  }
  return "read";
}

TEST(Archive, RefusesTruncatedForeignAndTrailingBytes) {
  const std::string s = written(sample());
  ASSERT_EQ(error_of(s), "read");
  // Every cut is refused as truncated, naming the bytes and the part.
  for (std::size_t cut = 0; cut < s.size(); ++cut) {
    const std::string e = error_of(s.substr(0, cut));
    EXPECT_EQ(e.rfind("test bytes: truncated at byte ", 0), 0u) << "cut " << cut << ": " << e;
    EXPECT_NE(e.find(cut < 20 ? "(head)" : "(body)"), std::string::npos) << e;
  }
  EXPECT_EQ(error_of(s.substr(0, 2)), "test bytes: truncated at byte 0: 4 bytes needed, 2 left (head)");
  std::string magic = s;
  magic[0] ^= 1;
  EXPECT_EQ(error_of(magic), "test bytes: bad magic (head)");
  EXPECT_EQ(error_of(s + "zz"), "test bytes: 2 trailing bytes after byte " + std::to_string(s.size()) + " (body)");
  // The fixed vector of another length.
  Outer wide = sample();
  wide.fixed.push_back(4.0f);
  EXPECT_EQ(error_of(written(wide)), "test bytes: another width (body)");
}

struct Narrow {
  std::uint8_t v = 0;
  template <class A>
  void io(A& a) {
    a.template as<std::uint64_t>(v);
  }
};

TEST(Archive, CountsBeyondTheEndAllocateNothing) {
  // A count of 2^60 floats with 3 bytes behind it.
  std::string s = bytes({0, 0, 0, 0, 0, 0, 0, 0x10, 1, 2, 3});
  try {
    read_back<std::vector<float>>(s);
    ADD_FAILURE() << "read";
  } catch (const FormatError& e) {
    EXPECT_STREQ(e.what(), "test bytes: truncated at byte 8: a count of 1152921504606846976 with 3 bytes left");
  }
  EXPECT_THROW(read_back<std::vector<std::vector<float>>>(s), FormatError);
  EXPECT_THROW(read_back<std::string>(s), FormatError);
  // A map with a key twice.
  std::string twice = bytes({2, 0, 0, 0, 0, 0, 0, 0, 5, 0, 0, 0, 1, 5, 0, 0, 0, 0});
  EXPECT_THROW((read_back<std::map<std::uint32_t, bool>>(twice)), FormatError);
  // as<U>: a value the field cannot hold.
  EXPECT_THROW(read_back<Narrow>(written(std::uint64_t{300})), FormatError);
  EXPECT_EQ(read_back<Narrow>(written(std::uint64_t{200})).v, 200);
}

TEST(Archive, AFormatErrorIsAStateError) {
  try {
    read_back<std::uint64_t>(bytes({1}));
  } catch (const airs::state::StateError& e) {
    EXPECT_STREQ(e.what(), "test bytes: truncated at byte 0: 8 bytes needed, 1 left");
    return;
  }
  ADD_FAILURE() << "no StateError";
}

}  // namespace
