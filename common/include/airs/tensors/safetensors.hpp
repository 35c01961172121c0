// The safetensors container (huggingface/safetensors, the layout every
// tensor tool reads): 8 bytes N, a little-endian u64; N bytes of a UTF-8 JSON
// header {"NAME": {"dtype": "F32", "shape": [d0, ...], "data_offsets": [b, e]},
// ..., "__metadata__": {"key": "value", ...}}, padded with spaces to a
// multiple of 8 bytes; then the data buffer, each tensor's bytes at [b, e)
// of it, row-major and little-endian. write_safetensors() lays the tensors out
// as the reference implementation does (larger elements first, then by name,
// back to back, metadata first in the header); read_safetensors() accepts any
// file of that layout and rejects, with SafetensorsError naming the problem,
// a bad header length, a header that is not a JSON object of that shape, a
// duplicate name, a dtype other than F32 and F64, a shape whose size is not
// its byte range, offsets that overlap, leave a gap or run past the buffer,
// and metadata values that are not strings. Plain values; no state, thread-safe.
#pragma once

#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace airs::tensors {

class SafetensorsError : public std::runtime_error {
 public:
  explicit SafetensorsError(const std::string& what) : std::runtime_error("safetensors: " + what) {}
};

enum class Dtype { kF32, kF64 };
const char* dtype_name(Dtype d);     // "F32", "F64"
std::size_t dtype_size(Dtype d);      // bytes per element

struct Tensor {
  Dtype dtype = Dtype::kF32;
  std::vector<std::uint64_t> shape;  // empty: a scalar
  std::string bytes;                 // the elements, row-major, little-endian
  std::uint64_t elements() const;    // product of shape (1 for a scalar)
};

struct TensorFile {
  std::map<std::string, Tensor> tensors;
  std::map<std::string, std::string> metadata;  // "__metadata__"
};

// Largest header read_safetensors() accepts by default (the reference's
// limit). Readers of untrusted samples pass a smaller one: the JSON DOM of a
// header takes several times its bytes.
inline constexpr std::uint64_t kMaxHeaderBytes = 100'000'000;

// Throws SafetensorsError for a tensor whose bytes do not match its shape, a
// name that is empty or "__metadata__", or names and metadata that are not
// UTF-8.
std::string write_safetensors(const TensorFile& file);
TensorFile read_safetensors(std::string_view bytes, std::uint64_t max_header = kMaxHeaderBytes);

// F32 tensors from / to host floats, little-endian on disk whatever the host.
Tensor f32_tensor(std::vector<std::uint64_t> shape, const float* values);
// The elements of an F32 tensor; throws SafetensorsError for another dtype.
std::vector<float> f32_values(const Tensor& t);

}  // namespace airs::tensors
