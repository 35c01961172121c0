// The safetensors reader and writer (common/include/airs/tensors/
// safetensors.hpp): the bytes of a file written by hand from the public
// layout, the writer's layout, round trips, and every rejection of the reader.
#include <gtest/gtest.h>

#include <cstring>
#include <string>
#include <vector>

#include "airs/tensors/safetensors.hpp"

namespace {

using airs::tensors::Dtype;
using airs::tensors::SafetensorsError;
using airs::tensors::Tensor;
using airs::tensors::TensorFile;

std::string le64(std::uint64_t v) {
  std::string s;
  for (int i = 0; i < 8; ++i) s.push_back(static_cast<char>(v >> (8 * i) & 0xff));
  return s;
}

// A file of `header` (unpadded) and `data`.
std::string file_of(const std::string& header, const std::string& data) { return le64(header.size()) + header + data; }

std::string f32_bytes(std::initializer_list<float> v) {
  std::string s;
  for (float f : v) {
    std::uint32_t bits = 0;
    std::memcpy(&bits, &f, 4);
    for (int b = 0; b < 4; ++b) s.push_back(static_cast<char>(bits >> (8 * b) & 0xff));
  }
  return s;
}

TEST(Safetensors, ReadsAFileWrittenFromTheLayout) {
  const std::string data = f32_bytes({1.0f, -2.5f, 3.0f, 0.25f, 7.0f, 8.0f});
  const std::string bytes = file_of(
      R"({"__metadata__":{"format":"x/1"},"w":{"dtype":"F32","shape":[2,2],"data_offsets":[0,16]},)"
      R"("b":{"dtype":"F32","shape":[2],"data_offsets":[16,24]}}   )",
      data);
  const TensorFile f = airs::tensors::read_safetensors(bytes);
  ASSERT_EQ(f.tensors.size(), 2u);
  EXPECT_EQ(f.metadata.at("format"), "x/1");
  EXPECT_EQ(f.tensors.at("w").shape, (std::vector<std::uint64_t>{2, 2}));
  EXPECT_EQ(airs::tensors::f32_values(f.tensors.at("w")), (std::vector<float>{1.0f, -2.5f, 3.0f, 0.25f}));
  EXPECT_EQ(airs::tensors::f32_values(f.tensors.at("b")), (std::vector<float>{7.0f, 8.0f}));
}

TEST(Safetensors, WritesTheReferenceLayout) {
  TensorFile f;
  f.metadata["format"] = "x/1";
  const float a[2] = {1.0f, 2.0f};
  f.tensors["b"] = airs::tensors::f32_tensor({2}, a);
  f.tensors["a"] = airs::tensors::f32_tensor({1, 2}, a);
  Tensor d;
  d.dtype = Dtype::kF64;
  d.shape = {1};
  d.bytes = std::string(8, '\x01');
  f.tensors["z"] = d;
  const std::string bytes = airs::tensors::write_safetensors(f);
  // Metadata first, then larger elements first, then by name; the header
  // padded with spaces to a multiple of 8.
  const std::string json = R"({"__metadata__":{"format":"x/1"},"z":{"dtype":"F64","shape":[1],"data_offsets":[0,8]},)"
                           R"("a":{"dtype":"F32","shape":[1,2],"data_offsets":[8,16]},)"
                           R"("b":{"dtype":"F32","shape":[2],"data_offsets":[16,24]}})";
  const std::string padded = json + std::string((8 - json.size() % 8) % 8, ' ');
  EXPECT_EQ(bytes, le64(padded.size()) + padded + d.bytes + f32_bytes({1.0f, 2.0f, 1.0f, 2.0f}));
  const TensorFile back = airs::tensors::read_safetensors(bytes);
  EXPECT_EQ(back.metadata, f.metadata);
  ASSERT_EQ(back.tensors.size(), 3u);
  for (const auto& [name, t] : f.tensors) {
    EXPECT_EQ(back.tensors.at(name).dtype, t.dtype) << name;
    EXPECT_EQ(back.tensors.at(name).shape, t.shape) << name;
    EXPECT_EQ(back.tensors.at(name).bytes, t.bytes) << name;
  }
}

TEST(Safetensors, RoundTripsScalarsEmptyTensorsAndNoMetadata) {
  TensorFile f;
  const float one = 1.5f;
  f.tensors["s"] = airs::tensors::f32_tensor({}, &one);
  f.tensors["e"] = airs::tensors::f32_tensor({0, 3}, nullptr);
  const std::string bytes = airs::tensors::write_safetensors(f);
  EXPECT_EQ(bytes.find("__metadata__"), std::string::npos);
  const TensorFile back = airs::tensors::read_safetensors(bytes);
  EXPECT_EQ(airs::tensors::f32_values(back.tensors.at("s")), std::vector<float>{1.5f});
  EXPECT_EQ(back.tensors.at("e").shape, (std::vector<std::uint64_t>{0, 3}));
  EXPECT_TRUE(back.metadata.empty());
}

TEST(Safetensors, WriterRejectsTensorsItCannotLayOut) {
  TensorFile f;
  Tensor t;
  t.shape = {3};
  t.bytes = std::string(8, '\0');  // 2 floats for 3
  f.tensors["t"] = t;
  EXPECT_THROW(airs::tensors::write_safetensors(f), SafetensorsError);
  TensorFile g;
  g.tensors["__metadata__"] = airs::tensors::f32_tensor({0}, nullptr);
  EXPECT_THROW(airs::tensors::write_safetensors(g), SafetensorsError);
  TensorFile unnamed;
  unnamed.tensors[""] = airs::tensors::f32_tensor({0}, nullptr);
  EXPECT_THROW(airs::tensors::write_safetensors(unnamed), SafetensorsError);
  TensorFile not_utf8;  // nlohmann's dump() throws its own type_error for these
  not_utf8.metadata["kind"] = "\xff";
  EXPECT_THROW(airs::tensors::write_safetensors(not_utf8), SafetensorsError);
}

// A reader of untrusted samples passes a smaller header limit than the
// reference's (the agents: tensors::kMaxPolicyHeaderBytes).
TEST(Safetensors, ReaderTakesASmallerHeaderLimit) {
  const std::string f = file_of(R"({"__metadata__":{"a":"12345678"}})", "");
  const std::uint64_t header = f.size() - 8;
  EXPECT_NO_THROW(airs::tensors::read_safetensors(f, header));
  try {
    airs::tensors::read_safetensors(f, header - 1);
    ADD_FAILURE() << "a header over the limit was read";
  } catch (const SafetensorsError& e) {
    EXPECT_NE(std::string(e.what()).find("out of range"), std::string::npos) << e.what();
  }
}

struct Bad {
  const char* what;
  std::string bytes;
  const char* message;  // a part of the error
};

std::string one(const std::string& entry, std::size_t data_bytes = 8) {
  return file_of("{\"t\":" + entry + "}", std::string(data_bytes, '\0'));
}

TEST(Safetensors, ReaderRejectsEveryMalformedFile) {
  const std::string ok = R"({"dtype":"F32","shape":[2],"data_offsets":[0,8]})";
  ASSERT_NO_THROW(airs::tensors::read_safetensors(one(ok)));
  const std::vector<Bad> cases = {
      {"shorter than the length", std::string(7, '\0'), "shorter than the header length"},
      {"zero header length", le64(0), "header length 0 out of range"},
      {"huge header length", le64(airs::tensors::kMaxHeaderBytes + 1) + "{}", "out of range"},
      {"length past the end", le64(40) + "{}", "runs past the end"},
      {"not JSON", file_of("{\"t\":", ""), "not JSON"},
      {"not UTF-8", file_of("{\"\xff\":1}", ""), "not JSON"},
      {"not an object", file_of("[1,2]", ""), "not a JSON object"},
      {"duplicate tensor", file_of(R"({"t":)" + ok + R"(,"t":)" + ok + "}", std::string(8, '\0')), "duplicate name 't'"},
      {"duplicate metadata key", file_of(R"({"__metadata__":{"a":"1","a":"2"}})", ""), "duplicate name 'a'"},
      {"duplicate key in an entry", one(R"({"dtype":"F32","dtype":"F32","shape":[2],"data_offsets":[0,8]})"), "duplicate"},
      {"unsupported dtype", one(R"({"dtype":"BF16","shape":[4],"data_offsets":[0,8]})"), "dtype 'BF16' is not supported"},
      {"dtype not a string", one(R"({"dtype":4,"shape":[2],"data_offsets":[0,8]})"), "dtype is not a string"},
      {"shape of another size", one(R"({"dtype":"F32","shape":[3],"data_offsets":[0,8]})"), "does not fill"},
      {"shape overflows", one(R"({"dtype":"F32","shape":[4294967296,4294967296],"data_offsets":[0,8]})"), "does not fill"},
      {"negative shape", one(R"({"dtype":"F32","shape":[-2],"data_offsets":[0,8]})"), "not a non-negative integer"},
      {"shape not an array", one(R"({"dtype":"F32","shape":2,"data_offsets":[0,8]})"), "shape is not an array"},
      {"fractional offset", one(R"({"dtype":"F32","shape":[2],"data_offsets":[0,8.0]})"), "not a non-negative integer"},
      {"offsets not a pair", one(R"({"dtype":"F32","shape":[2],"data_offsets":[0]})"), "not [begin, end]"},
      {"offsets backwards", one(R"({"dtype":"F32","shape":[0],"data_offsets":[8,0]})"), "end before they begin"},
      {"offsets past the buffer", one(R"({"dtype":"F32","shape":[2],"data_offsets":[0,8]})", 4), "ends at byte 8 of a 4-byte"},
      {"bytes after the tensors", one(ok, 12), "fill 8 bytes of a 12-byte"},
      {"a gap", one(R"({"dtype":"F32","shape":[1],"data_offsets":[4,8]})"), "a gap before tensor 't'"},
      {"overlap", file_of(R"({"a":{"dtype":"F32","shape":[2],"data_offsets":[0,8]},)"
                          R"("b":{"dtype":"F32","shape":[1],"data_offsets":[4,8]}})",
                          std::string(8, '\0')),
       "tensors 'a' and 'b' overlap"},
      {"entry not an object", one("[0,8]"), "tensor 't' is not an object"},
      {"unknown entry key", one(R"({"dtype":"F32","shape":[2],"data_offsets":[0,8],"x":1})"), "unknown key 'x'"},
      {"no data_offsets", one(R"({"dtype":"F32","shape":[2]})"), "no data_offsets"},
      {"metadata not an object", file_of(R"({"__metadata__":["a"]})", ""), "__metadata__ is not an object"},
      {"metadata not a string", file_of(R"({"__metadata__":{"n":3}})", ""), "metadata 'n' is not a string"},
  };
  for (const Bad& c : cases) {
    try {
      airs::tensors::read_safetensors(c.bytes);
      ADD_FAILURE() << c.what << ": accepted";
    } catch (const SafetensorsError& e) {
      EXPECT_NE(std::string(e.what()).find(c.message), std::string::npos) << c.what << ": " << e.what();
    }
  }
}

TEST(Safetensors, AnotherDtypeIsNotReadAsFloats) {
  Tensor d;
  d.dtype = Dtype::kF64;
  d.shape = {1};
  d.bytes = std::string(8, '\0');
  EXPECT_THROW(airs::tensors::f32_values(d), SafetensorsError);
}

}  // namespace
