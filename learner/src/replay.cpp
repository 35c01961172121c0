#include "airs/learn/replay.hpp"

#include <cstdio>
#include <cstring>
#include <fstream>
#include <stdexcept>


namespace airs::learn {

namespace {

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
  if (static_cast<std::size_t>(end - p) < sizeof(T)) throw std::runtime_error("checkpoint truncated");
  T v;
  std::memcpy(&v, p, sizeof(T));
  p += sizeof(T);
  return v;
}

template <typename T>
void get_vec(const std::uint8_t*& p, const std::uint8_t* end, std::vector<T>& v) {
  const auto n = get<std::uint64_t>(p, end);
  if (n > static_cast<std::uint64_t>(end - p) / sizeof(T)) throw std::runtime_error("checkpoint truncated");
  v.resize(n);
  std::memcpy(v.data(), p, n * sizeof(T));
  p += n * sizeof(T);
}

constexpr char kMagic[8] = {'A', 'I', 'R', 'S', 'C', 'K', 'P', '1'};

}  // namespace

ActorReplay::ActorReplay(std::size_t obs_dim, std::size_t act_dim, std::size_t capacity)
    : obs_dim_(obs_dim), act_dim_(act_dim), capacity_(capacity) {
  if (capacity == 0) throw std::invalid_argument("replay capacity must be > 0");
}

void ActorReplay::push(const StepRecord& r) {
  if (r.obs.size() != obs_dim_ || r.action.size() != act_dim_) throw std::invalid_argument("replay: record size mismatch");
  if (head_ >= reward_.size()) {
    // Grow with the data (memory follows what is stored, not the capacity).
    const std::size_t n = std::min(capacity_, std::max<std::size_t>(64, 2 * reward_.size()));
    obs_.resize(n * obs_dim_);
    act_.resize(n * act_dim_);
    reward_.resize(n);
    done_.resize(n);
    seq_.resize(n);
  }
  std::memcpy(&obs_[head_ * obs_dim_], r.obs.data(), obs_dim_ * sizeof(float));
  std::memcpy(&act_[head_ * act_dim_], r.action.data(), act_dim_ * sizeof(float));
  reward_[head_] = r.reward;
  done_[head_] = r.episode_end ? 1 : 0;
  seq_[head_] = r.seq;
  head_ = (head_ + 1) % capacity_;
  if (size_ < capacity_) ++size_;
}

bool ActorReplay::complete(std::size_t i) const {
  if (done(i)) return true;
  return i + 1 < size_ && seq(i + 1) == seq(i) + 1;
}

std::size_t ActorReplay::transitions() const {
  std::size_t n = 0;
  for (std::size_t i = 0; i < size_; ++i) n += complete(i) ? 1 : 0;
  return n;
}

void ActorReplay::save(std::vector<std::uint8_t>& out) const {
  put<std::uint64_t>(out, obs_dim_);
  put<std::uint64_t>(out, act_dim_);
  put<std::uint64_t>(out, capacity_);
  put<std::uint64_t>(out, head_);
  put<std::uint64_t>(out, size_);
  put_vec(out, obs_);
  put_vec(out, act_);
  put_vec(out, reward_);
  put_vec(out, done_);
  put_vec(out, seq_);
}

void ActorReplay::load(const std::uint8_t*& p, const std::uint8_t* end) {
  const auto od = get<std::uint64_t>(p, end), ad = get<std::uint64_t>(p, end), cap = get<std::uint64_t>(p, end);
  if (od != obs_dim_ || ad != act_dim_ || cap != capacity_) throw std::runtime_error("checkpoint replay shape differs from the configured one");
  head_ = get<std::uint64_t>(p, end);
  size_ = get<std::uint64_t>(p, end);
  get_vec(p, end, obs_);
  get_vec(p, end, act_);
  get_vec(p, end, reward_);
  get_vec(p, end, done_);
  get_vec(p, end, seq_);
  if (head_ >= capacity_ || size_ > capacity_) throw std::runtime_error("checkpoint replay indices out of range");
}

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

void write_checkpoint(state::AtomicFile& out, const std::vector<std::uint8_t>& payload) {
  const std::uint64_t n = payload.size();
  const std::uint32_t crc = state::crc32(payload);
  out.write(state::ByteSpan(kMagic, sizeof kMagic));
  out.write(state::ByteSpan(&n, sizeof n));
  out.write(payload, crc);
  out.write(state::ByteSpan(&crc, sizeof crc));
}

void write_checkpoint(const std::string& path, const std::vector<std::uint8_t>& payload) {
  state::AtomicFile out(path);
  write_checkpoint(out, payload);
  out.commit();
}

std::vector<std::uint8_t> read_checkpoint(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot open checkpoint " + path);
  std::vector<std::uint8_t> file((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (file.size() < sizeof kMagic + 12 || std::memcmp(file.data(), kMagic, sizeof kMagic) != 0) {
    throw std::runtime_error(path + ": not a checkpoint");
  }
  const std::uint8_t* p = file.data() + sizeof kMagic;
  const std::uint8_t* end = file.data() + file.size();
  const auto n = get<std::uint64_t>(p, end);
  if (n + 4 != static_cast<std::uint64_t>(end - p)) throw std::runtime_error(path + ": truncated checkpoint");
  std::vector<std::uint8_t> payload(p, p + n);
  p += n;
  const auto crc = get<std::uint32_t>(p, end);
  if (crc != state::crc32(payload)) {
    throw std::runtime_error(path + ": checksum mismatch");
  }
  return payload;
}

}  // namespace airs::learn
