#include "airs/tensors/safetensors.hpp"

#include <algorithm>
#include <cstring>
#include <limits>
#include <set>
#include <tuple>

#include <nlohmann/json.hpp>

namespace airs::tensors {

namespace {

constexpr const char* kMetadataKey = "__metadata__";

std::uint64_t get_le64(const char* p) {
  std::uint64_t v = 0;
  for (int i = 7; i >= 0; --i) v = v << 8 | static_cast<unsigned char>(p[i]);
  return v;
}

void put_le64(std::string& s, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) s.push_back(static_cast<char>(v >> (8 * i) & 0xff));
}

std::string in_quotes(const std::string& name) { return "'" + name + "'"; }

std::string shape_text(const std::vector<std::uint64_t>& shape) {
  std::string s = "[";
  for (std::size_t i = 0; i < shape.size(); ++i) s += (i ? ", " : "") + std::to_string(shape[i]);
  return s + "]";
}

// Elements of `shape`, or false if the product does not fit in 64 bits.
bool checked_elements(const std::vector<std::uint64_t>& shape, std::uint64_t& out) {
  out = 1;
  for (std::uint64_t d : shape) {
    if (d != 0 && out > std::numeric_limits<std::uint64_t>::max() / d) return false;
    out *= d;
  }
  return true;
}

Dtype dtype_of(const std::string& name, const std::string& tensor) {
  if (name == "F32") return Dtype::kF32;
  if (name == "F64") return Dtype::kF64;
  throw SafetensorsError("tensor " + in_quotes(tensor) + ": dtype " + in_quotes(name) + " is not supported (F32, F64)");
}

// The header's JSON, with every object's keys unique (nlohmann keeps the last
// of equal keys without a word).
nlohmann::json parse_header(std::string_view text) {
  std::vector<std::set<std::string>> keys;
  const nlohmann::json::parser_callback_t unique = [&keys](int, nlohmann::json::parse_event_t event, nlohmann::json& parsed) {
    using E = nlohmann::json::parse_event_t;
    if (event == E::object_start) keys.emplace_back();
    if (event == E::object_end) keys.pop_back();
    if (event == E::key && !keys.empty() && !keys.back().insert(parsed.get<std::string>()).second) {
      throw SafetensorsError("duplicate name " + in_quotes(parsed.get<std::string>()) + " in the header");
    }
    return true;
  };
  try {
    return nlohmann::json::parse(text.begin(), text.end(), unique);
  } catch (const nlohmann::json::exception& e) {
    throw SafetensorsError(std::string("the header is not JSON: ") + e.what());
  }
}

std::uint64_t unsigned_of(const nlohmann::json& v, const std::string& what) {
  if (!v.is_number_unsigned()) throw SafetensorsError(what + " is not a non-negative integer");
  return v.get<std::uint64_t>();
}

struct Entry {
  std::string name;
  Tensor tensor;
  std::uint64_t begin = 0, end = 0;
};

Entry entry_of(const std::string& name, const nlohmann::json& info) {
  const std::string where = "tensor " + in_quotes(name);
  if (!info.is_object()) throw SafetensorsError(where + " is not an object");
  for (const auto& [key, value] : info.items()) {
    if (key != "dtype" && key != "shape" && key != "data_offsets") throw SafetensorsError(where + ": unknown key " + in_quotes(key));
  }
  for (const char* key : {"dtype", "shape", "data_offsets"}) {
    if (!info.contains(key)) throw SafetensorsError(where + ": no " + key);
  }
  Entry e;
  e.name = name;
  if (!info["dtype"].is_string()) throw SafetensorsError(where + ": dtype is not a string");
  e.tensor.dtype = dtype_of(info["dtype"].get<std::string>(), name);
  const nlohmann::json& shape = info["shape"];
  if (!shape.is_array()) throw SafetensorsError(where + ": shape is not an array");
  for (const auto& d : shape) e.tensor.shape.push_back(unsigned_of(d, where + ": a shape entry"));
  const nlohmann::json& off = info["data_offsets"];
  if (!off.is_array() || off.size() != 2) throw SafetensorsError(where + ": data_offsets is not [begin, end]");
  e.begin = unsigned_of(off[0], where + ": data_offsets begin");
  e.end = unsigned_of(off[1], where + ": data_offsets end");
  if (e.end < e.begin) throw SafetensorsError(where + ": data_offsets end before they begin");
  std::uint64_t n = 0;
  const std::uint64_t size = dtype_size(e.tensor.dtype);
  if (!checked_elements(e.tensor.shape, n) || n > std::numeric_limits<std::uint64_t>::max() / size ||
      n * size != e.end - e.begin) {
    throw SafetensorsError(where + ": shape " + shape_text(e.tensor.shape) + " of " + dtype_name(e.tensor.dtype) +
                           " does not fill data_offsets [" + std::to_string(e.begin) + ", " + std::to_string(e.end) + "]");
  }
  return e;
}

}  // namespace

const char* dtype_name(Dtype d) { return d == Dtype::kF32 ? "F32" : "F64"; }
std::size_t dtype_size(Dtype d) { return d == Dtype::kF32 ? 4 : 8; }

std::uint64_t Tensor::elements() const {
  std::uint64_t n = 0;
  if (!checked_elements(shape, n)) throw SafetensorsError("shape " + shape_text(shape) + " overflows");
  return n;
}

std::string write_safetensors(const TensorFile& file) {
  std::vector<std::pair<const std::string*, const Tensor*>> order;
  for (const auto& [name, t] : file.tensors) {
    if (name.empty()) throw SafetensorsError("a tensor needs a name");
    if (name == kMetadataKey) throw SafetensorsError("a tensor may not be called __metadata__");
    if (t.bytes.size() / dtype_size(t.dtype) != t.elements() || t.bytes.size() % dtype_size(t.dtype) != 0) {
      throw SafetensorsError("tensor " + in_quotes(name) + ": " + std::to_string(t.bytes.size()) + " bytes for shape " +
                             shape_text(t.shape) + " of " + dtype_name(t.dtype));
    }
    order.emplace_back(&name, &t);
  }
  // The reference's layout: larger elements first, then by name.
  std::stable_sort(order.begin(), order.end(), [](const auto& a, const auto& b) {
    return std::make_tuple(-static_cast<int>(dtype_size(a.second->dtype)), *a.first) <
           std::make_tuple(-static_cast<int>(dtype_size(b.second->dtype)), *b.first);
  });
  nlohmann::ordered_json header = nlohmann::ordered_json::object();
  if (!file.metadata.empty()) header[kMetadataKey] = file.metadata;
  std::uint64_t at = 0;
  for (const auto& [name, t] : order) {
    const std::uint64_t end = at + t->bytes.size();
    header[*name] = {{"dtype", dtype_name(t->dtype)}, {"shape", t->shape}, {"data_offsets", {at, end}}};
    at = end;
  }
  std::string text;
  try {
    text = header.dump();
  } catch (const nlohmann::json::exception& e) {
    throw SafetensorsError(std::string("a name or metadata value is not UTF-8 (") + e.what() + ")");
  }
  text.append((8 - text.size() % 8) % 8, ' ');
  std::string out;
  out.reserve(8 + text.size() + at);
  put_le64(out, text.size());
  out += text;
  for (const auto& [name, t] : order) out += t->bytes;
  return out;
}

TensorFile read_safetensors(std::string_view bytes, std::uint64_t max_header) {
  if (bytes.size() < 8) throw SafetensorsError(std::to_string(bytes.size()) + " bytes, shorter than the header length");
  const std::uint64_t n = get_le64(bytes.data());
  if (n < 2 || n > max_header) throw SafetensorsError("header length " + std::to_string(n) + " out of range");
  if (n > bytes.size() - 8) {
    throw SafetensorsError("header length " + std::to_string(n) + " runs past the end of " + std::to_string(bytes.size()) + " bytes");
  }
  const nlohmann::json header = parse_header(bytes.substr(8, n));
  if (!header.is_object()) throw SafetensorsError("the header is not a JSON object");
  const std::string_view data = bytes.substr(8 + n);
  TensorFile file;
  std::vector<Entry> entries;
  for (const auto& [name, value] : header.items()) {
    if (name != kMetadataKey) {
      entries.push_back(entry_of(name, value));
      continue;
    }
    if (!value.is_object()) throw SafetensorsError("__metadata__ is not an object");
    for (const auto& [key, v] : value.items()) {
      if (!v.is_string()) throw SafetensorsError("metadata " + in_quotes(key) + " is not a string");
      file.metadata[key] = v.get<std::string>();
    }
  }
  // The buffer is the tensors back to back: no overlap, no gap, nothing after.
  std::sort(entries.begin(), entries.end(),
            [](const Entry& a, const Entry& b) { return std::tie(a.begin, a.end) < std::tie(b.begin, b.end); });
  std::uint64_t at = 0;
  const Entry* prev = nullptr;
  for (Entry& e : entries) {
    if (e.begin < at) throw SafetensorsError("tensors " + in_quotes(prev->name) + " and " + in_quotes(e.name) + " overlap");
    if (e.begin > at) throw SafetensorsError("a gap before tensor " + in_quotes(e.name) + " in the data buffer");
    if (e.end > data.size()) {
      throw SafetensorsError("tensor " + in_quotes(e.name) + " ends at byte " + std::to_string(e.end) + " of a " +
                             std::to_string(data.size()) + "-byte data buffer");
    }
    e.tensor.bytes.assign(data.substr(e.begin, e.end - e.begin));
    at = e.end;
    prev = &e;
  }
  if (at != data.size()) {
    throw SafetensorsError("the tensors fill " + std::to_string(at) + " bytes of a " + std::to_string(data.size()) +
                           "-byte data buffer");
  }
  for (Entry& e : entries) file.tensors.emplace(e.name, std::move(e.tensor));
  return file;
}

Tensor f32_tensor(std::vector<std::uint64_t> shape, const float* values) {
  Tensor t;
  t.dtype = Dtype::kF32;
  t.shape = std::move(shape);
  const std::uint64_t n = t.elements();
  t.bytes.resize(4 * n);
  for (std::uint64_t i = 0; i < n; ++i) {
    std::uint32_t bits = 0;
    std::memcpy(&bits, values + i, 4);
    for (int b = 0; b < 4; ++b) t.bytes[4 * i + b] = static_cast<char>(bits >> (8 * b) & 0xff);
  }
  return t;
}

std::vector<float> f32_values(const Tensor& t) {
  if (t.dtype != Dtype::kF32) throw SafetensorsError(std::string("a ") + dtype_name(t.dtype) + " tensor where F32 was expected");
  std::vector<float> v(t.bytes.size() / 4);
  for (std::size_t i = 0; i < v.size(); ++i) {
    std::uint32_t bits = 0;
    for (int b = 3; b >= 0; --b) bits = bits << 8 | static_cast<unsigned char>(t.bytes[4 * i + b]);
    std::memcpy(&v[i], &bits, 4);
  }
  return v;
}

}  // namespace airs::tensors
