// The format label of a published policy: PolicyWeights.format on
// airs/policy_weights and the "format" entry of the blob's own safetensors
// metadata (learner/include/airs/learn/inference.hpp has the layout,
// docs/topics.md how to read it). The validator (common/src/validate.cpp)
// drops a weights sample of any other label; the agents' parser refuses a
// blob whose metadata names another. airs-mlp/1, the hand-rolled layout
// before it, is read by nothing any more.
#pragma once

#include <cstdint>

namespace airs::tensors {

inline constexpr const char* kPolicyFormat = "airs-policy/2";
// Largest safetensors header of a policy the agents parse (a policy's is
// about 1 kB): the JSON DOM of a header takes several times its bytes.
inline constexpr std::uint64_t kMaxPolicyHeaderBytes = std::uint64_t{1} << 20;

}  // namespace airs::tensors
