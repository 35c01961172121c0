#include "airs/learn/ledger.hpp"

#include <algorithm>
#include <numeric>
#include <sstream>

#include "airs/state/files.hpp"
#include "bytes.hpp"

namespace airs::learn {

using bytes::get;
using bytes::get_vec;
using bytes::put;
using bytes::put_vec;

bool SeqLedger::record(std::uint32_t actor, std::uint64_t seq) {
  PerActor& a = per_actor_[actor];
  ++a.received;
  if (seq >= a.seen.size()) a.seen.resize(std::max<std::size_t>(seq + 1, a.seen.size() * 2), false);
  if (a.seen[seq]) {
    ++a.duplicates;
    return false;
  }
  a.seen[seq] = true;
  if (seq > 0) {  // sequence numbers start at 1
    ++a.unique;
    a.max_seq = std::max(a.max_seq, seq);
  }
  return true;
}

SeqLedger::Counts SeqLedger::counts(std::uint32_t actor) const {
  Counts c;
  const auto it = per_actor_.find(actor);
  if (it == per_actor_.end()) return c;
  const PerActor& a = it->second;
  c.received = a.received;
  c.duplicates = a.duplicates;
  c.unique = a.unique;
  c.max_seq = a.max_seq;
  c.missing = c.max_seq - c.unique;
  return c;
}

std::vector<std::uint32_t> SeqLedger::actors() const {
  std::vector<std::uint32_t> v;
  for (const auto& kv : per_actor_) v.push_back(kv.first);
  return v;
}

void SeqLedger::save(std::vector<std::uint8_t>& out) const {
  put<std::uint64_t>(out, per_actor_.size());
  for (const auto& [actor, a] : per_actor_) {
    put<std::uint32_t>(out, actor);
    put<std::uint64_t>(out, a.received);
    put<std::uint64_t>(out, a.duplicates);
    std::vector<std::uint8_t> bits(a.seen.begin(), a.seen.end());
    put_vec(out, bits);
  }
}

void SeqLedger::load(const std::uint8_t*& p, const std::uint8_t* end) {
  per_actor_.clear();
  const auto n = get<std::uint64_t>(p, end);
  for (std::uint64_t i = 0; i < n; ++i) {
    const auto actor = get<std::uint32_t>(p, end);
    PerActor& a = per_actor_[actor];
    a.received = get<std::uint64_t>(p, end);
    a.duplicates = get<std::uint64_t>(p, end);
    std::vector<std::uint8_t> bits;
    get_vec(p, end, bits);
    a.seen.assign(bits.begin(), bits.end());
    a.unique = a.max_seq = 0;
    for (std::size_t s = 1; s < a.seen.size(); ++s) {
      if (a.seen[s]) {
        ++a.unique;
        a.max_seq = s;
      }
    }
  }
}

Intake::Intake(int short_per_long, int long_per_episode, int actors)
    : short_per_long_(static_cast<std::uint64_t>(short_per_long)),
      long_per_episode_(static_cast<std::uint64_t>(long_per_episode)),
      actors_(actors) {}

std::uint64_t Intake::short_step(const SampleKey& k) const {
  return (static_cast<std::uint64_t>(k.episode) * long_per_episode_ + static_cast<std::uint64_t>(k.long_index)) *
             short_per_long_ +
         static_cast<std::uint64_t>(k.short_index);
}

std::uint64_t Intake::long_step(const SampleKey& k) const {
  return static_cast<std::uint64_t>(k.episode) * long_per_episode_ + static_cast<std::uint64_t>(k.long_index);
}

namespace {

// CRC-32 of a sample's key (the start of its content CRC).
std::uint32_t key_crc(std::vector<std::uint8_t>& scratch, const SampleKey& k) {
  scratch.clear();
  put(scratch, k.seq);
  put(scratch, k.episode);
  put(scratch, k.long_index);
  put(scratch, k.short_index);
  return state::crc32(scratch);
}

}  // namespace

bool Intake::take(const SampleKey& k, ShortStepIn& in) {
  if (!configured(k.actor) || !steps_.record(k.actor, k.seq)) return false;  // a duplicate is never taken twice
  in.actor = k.actor;
  in.step = short_step(k);
  std::uint32_t crc = key_crc(scratch_, k);
  crc = state::crc32(state::ByteSpan(in.state.data(), in.state.size() * sizeof(float)), crc);
  crc = state::crc32(state::ByteSpan(in.action.data(), in.action.size() * sizeof(float)), crc);
  scratch_.clear();
  put(scratch_, in.reward);
  put<std::uint8_t>(scratch_, in.episode_end ? 1 : 0);
  digests_[k.actor].steps += state::crc32(scratch_, crc);
  return true;
}

bool Intake::take(const SampleKey& k, LongStepIn& in) {
  if (!configured(k.actor) || !longs_.record(k.actor, k.seq)) return false;
  in.actor = k.actor;
  in.step = long_step(k);
  const std::uint32_t crc = key_crc(scratch_, k);
  scratch_.clear();
  put(scratch_, in.action);
  put(scratch_, in.reward);
  put<std::uint8_t>(scratch_, in.episode_end ? 1 : 0);
  digests_[k.actor].longs += state::crc32(scratch_, crc);
  return true;
}

std::vector<std::uint64_t> Intake::episodes_per_actor() const {
  const std::uint64_t per_episode = short_per_long_ * long_per_episode_;
  std::vector<std::uint64_t> n;
  for (std::uint32_t a = 0; a < static_cast<std::uint32_t>(actors_); ++a) {
    n.push_back(std::min(steps_.counts(a).unique / per_episode, longs_.counts(a).unique / long_per_episode_));
  }
  return n;
}

std::uint64_t Intake::episodes_done() const {
  const auto per = episodes_per_actor();
  return std::accumulate(per.begin(), per.end(), std::uint64_t{0});
}

bool Intake::at_episode_boundary() const {
  const std::uint64_t per_episode = short_per_long_ * long_per_episode_;
  for (std::uint32_t a = 0; a < static_cast<std::uint32_t>(actors_); ++a) {
    const auto s = steps_.counts(a).unique, l = longs_.counts(a).unique;
    if (s % per_episode != 0 || l % long_per_episode_ != 0 || s / per_episode != l / long_per_episode_) return false;
  }
  return true;
}

std::uint64_t Intake::total_steps() const {
  std::uint64_t n = 0;
  for (std::uint32_t a = 0; a < static_cast<std::uint32_t>(actors_); ++a) n += steps_.counts(a).unique;
  return n;
}

std::uint64_t Intake::step_digest(std::uint32_t actor) const {
  const auto it = digests_.find(actor);
  return it == digests_.end() ? 0 : it->second.steps;
}

std::uint64_t Intake::long_digest(std::uint32_t actor) const {
  const auto it = digests_.find(actor);
  return it == digests_.end() ? 0 : it->second.longs;
}

std::vector<std::uint8_t> Intake::save() const {
  std::vector<std::uint8_t> out;
  steps_.save(out);
  longs_.save(out);
  put<std::uint64_t>(out, digests_.size());
  for (const auto& [actor, d] : digests_) {
    put(out, actor);
    put(out, d.steps);
    put(out, d.longs);
  }
  return out;
}

void Intake::load(const std::vector<std::uint8_t>& in) {
  const std::uint8_t* p = in.data();
  const std::uint8_t* end = p + in.size();
  steps_.load(p, end);
  longs_.load(p, end);
  digests_.clear();
  const auto n = get<std::uint64_t>(p, end);
  for (std::uint64_t i = 0; i < n; ++i) {
    const auto actor = get<std::uint32_t>(p, end);
    Digests& d = digests_[actor];
    d.steps = get<std::uint64_t>(p, end);
    d.longs = get<std::uint64_t>(p, end);
  }
  if (p != end) throw state::StateError("checkpoint: " + std::to_string(end - p) + " bytes after the intake");
  for (const SeqLedger* l : {&steps_, &longs_}) {
    for (std::uint32_t a : l->actors()) {
      if (!configured(a)) throw state::StateError("checkpoint has actor " + std::to_string(a) + ", not configured");
    }
  }
  for (const auto& kv : digests_) {
    if (!configured(kv.first)) throw state::StateError("checkpoint has actor " + std::to_string(kv.first) + ", not configured");
  }
}

std::string Intake::summary_yaml() const {
  std::ostringstream f;
  f << "\n";
  const auto hex64 = [](std::uint64_t v) { return state::hex32(static_cast<std::uint32_t>(v >> 32)) + state::hex32(static_cast<std::uint32_t>(v)); };
  for (std::uint32_t actor = 0; actor < static_cast<std::uint32_t>(actors_); ++actor) {
    const auto c = steps_.counts(actor);
    const auto lc = longs_.counts(actor);
    f << "  - actor: " << actor << "\n    step_outcomes: {received: " << c.received << ", unique: " << c.unique
      << ", duplicates: " << c.duplicates << ", max_seq: " << c.max_seq << ", missing: " << c.missing << "}\n"
      << "    long_outcomes: {received: " << lc.received << ", unique: " << lc.unique << ", duplicates: " << lc.duplicates
      << ", max_seq: " << lc.max_seq << ", missing: " << lc.missing << "}\n"
      << "    digest: {step_outcomes: '" << hex64(step_digest(actor)) << "', long_outcomes: '" << hex64(long_digest(actor))
      << "'}\n";
  }
  return f.str();
}

}  // namespace airs::learn
