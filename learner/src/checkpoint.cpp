#include "airs/learn/checkpoint.hpp"

#include <cstring>

#include "airs/config/error.hpp"
#include "airs/state/archive.hpp"

namespace airs::learn {

namespace fs = std::filesystem;
using state::StateError;

namespace {

constexpr char kMagic[8] = {'A', 'I', 'R', 'S', 'C', 'K', 'P', '2'};
constexpr char kOldMagic[8] = {'A', 'I', 'R', 'S', 'C', 'K', 'P', '1'};

// The file before its payload (magic, the payload's length) and after it
// (the payload's CRC-32); both directions.
template <class A>
void frame_head(A& a, std::uint64_t& payload_bytes) {
  a.expect_bytes(state::ByteSpan(kMagic, sizeof kMagic), "not a checkpoint")(payload_bytes);
}
template <class A>
void frame_tail(A& a, std::uint32_t& crc) {
  a(crc);
}
// The payload before the intake's bytes (their length); the trainer's state
// is the rest.
template <class A>
void payload_head(A& a, std::uint64_t& intake_bytes) {
  a(intake_bytes);
}

template <class F>
std::string written(F&& describe) {
  std::string out;
  state::Writer w(out);
  describe(w);
  return out;
}

// The frame around the payload's pieces (not joined: the trainer's state is
// tens of MB), each piece's CRC-32 computed once for the frame and the file.
void write_framed(state::AtomicFile& out, const std::vector<state::ByteSpan>& pieces) {
  std::uint64_t n = 0;
  std::uint32_t crc = 0;
  std::vector<std::uint32_t> crcs;
  for (const state::ByteSpan& p : pieces) {
    n += p.size;
    crcs.push_back(state::crc32(p));
    crc = state::crc32(p, crc);
  }
  out.write(written([&](state::Writer& w) { frame_head(w, n); }));
  for (std::size_t i = 0; i < pieces.size(); ++i) out.write(pieces[i], crcs[i]);
  out.write(written([&](state::Writer& w) { frame_tail(w, crc); }));
}

}  // namespace

void write_checkpoint(state::AtomicFile& out, const CheckpointPayload& payload) {
  std::uint64_t n = payload.intake.size();
  const std::string head = written([&](state::Writer& w) { payload_head(w, n); });
  write_framed(out, {state::ByteSpan(head), state::ByteSpan(payload.intake), state::ByteSpan(payload.trainer)});
}

void write_checkpoint(state::AtomicFile& out, const std::vector<std::uint8_t>& payload) {
  write_framed(out, {state::ByteSpan(payload)});
}

void write_checkpoint(const std::string& path, const std::vector<std::uint8_t>& payload) {
  state::AtomicFile out(path);
  write_checkpoint(out, payload);
  out.commit();
}

std::vector<std::uint8_t> read_checkpoint(const std::string& path) {
  const std::string file = state::read_file(path);
  if (file.size() >= sizeof kOldMagic && std::memcmp(file.data(), kOldMagic, sizeof kOldMagic) == 0) {
    throw StateError(path + ": a checkpoint of an older learner (AIRSCKP1, with raw states), not readable by this one");
  }
  state::Reader r(file, path);
  std::uint64_t n = 0;
  std::uint32_t crc = 0;
  frame_head(r, n);
  if (r.left() < 4 || n != r.left() - 4) r.fail("truncated checkpoint");
  const state::ByteSpan payload = r.raw(n);
  frame_tail(r, crc);
  if (crc != state::crc32(payload)) r.fail("checksum mismatch");
  return std::vector<std::uint8_t>(payload.data, payload.data + payload.size);
}

CheckpointPayload CheckpointPayload::from_bytes(const std::vector<std::uint8_t>& in) {
  state::Reader r(in, "checkpoint payload");
  std::uint64_t n = 0;
  payload_head(r, n);
  CheckpointPayload c;
  const state::ByteSpan intake = r.raw(n);
  c.intake.assign(intake.data, intake.data + intake.size);
  const state::ByteSpan trainer = r.raw(r.left());
  c.trainer.assign(reinterpret_cast<const char*>(trainer.data), trainer.size);
  return c;
}

Checkpointer::Checkpointer(const fs::path& run_dir, const LearnerConfig& cfg, state::RunIdentity run,
                           std::uint64_t episodes_done)
    : run_dir_(run_dir),
      dir_(run_dir.empty() ? fs::path() : run_dir / "checkpoints"),
      cfg_(cfg),
      run_(std::move(run)),
      last_due_(episodes_done),
      seen_(episodes_done) {}

bool Checkpointer::due(std::uint64_t episodes_done, Clock::time_point now) {
  if (episodes_done == seen_) return false;
  seen_ = episodes_done;
  if (cfg_.checkpoint_every_episodes <= 0 ||
      episodes_done - last_due_ < static_cast<std::uint64_t>(cfg_.checkpoint_every_episodes) ||
      std::chrono::duration<double>(now - last_at_).count() < cfg_.checkpoint_min_interval_s) {
    return false;
  }
  last_due_ = episodes_done;
  return true;
}

void Checkpointer::write(const Intake& intake, const std::function<std::string()>& trainer_state,
                         const std::function<std::optional<state::FileCheck>()>& synced_store) {
  if (!enabled()) return;
  const auto t0 = Clock::now();
  fs::create_directories(dir_);
  state::CheckpointManifest manifest;
  if (const auto store = synced_store()) manifest.files.push_back(*store);
  state::AtomicFile file(ckpt_path());
  write_checkpoint(file, CheckpointPayload{intake.save(), trainer_state()});
  manifest.files.insert(manifest.files.begin(), {"checkpoints/learner.ckpt", file.bytes(), file.crc(), false});
  manifest.episodes_done = intake.episodes_done();
  manifest.episodes_per_actor = intake.episodes_per_actor();
  manifest.steps = intake.total_steps();
  manifest.run = run_;
  state::AtomicFile meta(dir_ / "learner.yaml");
  meta.write(manifest.to_text());
  file.sync();
  meta.sync();
  file.commit();
  meta.commit();
  last_at_ = Clock::now();
  ms_total_ += std::chrono::duration<double, std::milli>(last_at_ - t0).count();
  ++written_;
}

state::RunIdentity run_identity(const std::string& config_file, int actors, const YAML::Node& resolved) {
  return {state::config_fingerprint_of_text(state::read_file(config_file), config_file), actors, state::mode_of(resolved)};
}

ResumePoint read_resume_point(const fs::path& run_dir, const state::RunIdentity& now, const YAML::Node& now_config) {
  if (run_dir.empty()) throw config::ConfigError("--resume: no checkpoint (no --run-dir)");
  ResumePoint r;
  r.manifest = *state::read_verified_manifest(run_dir);
  r.ckpt = run_dir / "checkpoints" / "learner.ckpt";
  if (r.manifest.source.extension() == ".tmp") {
    // The checkpoint a kill interrupted between its two renames: finish it.
    fs::rename(r.manifest.source, run_dir / state::CheckpointManifest::kPath);
    r.renamed_manifest = true;
  }
  const std::string other = state::identity_mismatch(r.manifest.run, now, now_config, std::nullopt);
  if (!other.empty()) throw config::ConfigError("--resume: " + other);
  r.payload = CheckpointPayload::from_bytes(read_checkpoint(r.ckpt.string()));
  return r;
}

void restore(const ResumePoint& point, Intake& intake, const std::function<void(const std::string&)>& load_trainer) {
  const std::string ckpt = point.ckpt.string();
  try {
    intake.load(point.payload.intake);
    if (load_trainer) {
      load_trainer(point.payload.trainer);
    } else if (!point.payload.trainer.empty()) {
      throw StateError("holds a trainer but no policy of this launch file is learned");
    }
  } catch (const std::exception& e) {
    throw StateError(ckpt + ": " + e.what());
  }
  const state::CheckpointManifest& m = point.manifest;
  if (intake.episodes_done() != m.episodes_done || intake.total_steps() != m.steps) {
    throw StateError(ckpt + ": holds " + std::to_string(intake.episodes_done()) + " episodes and " +
                     std::to_string(intake.total_steps()) + " steps, its manifest " + std::to_string(m.episodes_done) +
                     " and " + std::to_string(m.steps));
  }
}

}  // namespace airs::learn
