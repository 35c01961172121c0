// The trainer's checkpoint (Trainer::save / Trainer::load): networks,
// replays, pending intake, generator, statistics and the weights history,
// as one TRN3 byte string. Its layout is written once, in the io()
// descriptions below, for both directions (airs/state/archive.hpp:
// little-endian, u64 counts before strings, vectors and maps).
#include <sstream>

#include "airs/learn/inference.hpp"
#include "airs/learn/trainer.hpp"
#include "airs/state/archive.hpp"

namespace airs::learn {

namespace {

constexpr std::uint32_t kTrainerMagic = 0x54524e33;  // "TRN3" (TRN2 had no weights history, TRN1 no reward standardisation)

// The published weights before the newest of one policy (policy_lag > 0;
// the newest is exported again from the networks on load).
template <class A>
void history_io(A& a, std::deque<Publication>& recent, const char* policy, int policy_lag) {
  std::uint64_t n = recent.empty() ? 0 : recent.size() - 1;
  a(n);
  if constexpr (A::kLoading) {
    if (n > static_cast<std::uint64_t>(policy_lag)) a.fail("weights history of another policy lag");
    recent.assign(n, Publication{policy, 0, {}});
  }
  for (std::uint64_t i = 0; i < n; ++i) {
    a(recent[i].version)(recent[i].blob);
    if constexpr (A::kLoading) {
      // TRN3 of builds before airs-policy/2 held airs-mlp/1 blobs here: they
      // would be published again under the new label and parse nowhere.
      try {
        parse_dense_net(recent[i].blob);
      } catch (const ModelFormatError& e) {
        a.fail(std::string("weights history: ") + e.what() + " (a checkpoint of an older build)");
      }
    }
  }
}

}  // namespace

// Outcomes without their actor and step (the keys they are stored under).
template <class A>
void io(A& a, ShortStepIn& o) {
  a(o.state)(o.action)(o.reward)(o.episode_end);
}

template <class A>
void io(A& a, LongStepIn& o) {
  a(o.action)(o.reward)(o.episode_end);
}

template <class Outcome>
template <class A>
void Trainer::Pending<Outcome>::io(A& a) {
  a(next)(started)(outcomes)(states);
}

template <class A>
void Trainer::Ring::io(A& a) {
  a.template as<std::uint64_t>(head).template as<std::uint64_t>(size);
  for (std::vector<float>* v : {&obs, &act, &reward, &next_obs, &done}) a.fixed(*v, "replay of another size");
  if constexpr (A::kLoading) {
    if (size > capacity || (capacity > 0 && head >= capacity)) a.fail("replay position beyond its capacity");
  }
}

template <class A>
void Trainer::Explored::io(A& a) {
  a(s_row)(next_row)(action)(reward)(done);
}

template <class A>
void Trainer::io(A& a) {
  a.part("header").expect(kTrainerMagic, "bad magic, not TRN3");
  a.expect(train_short_, "trains other policies").expect(train_long_, "trains other policies");
  a.part("networks");
  a.template proxy<std::string>([&] { return vae_.save(); }, [&](const std::string& b) { vae_.load(b); });
  a.template proxy<std::string>([&] { return td3_.save(); }, [&](const std::string& b) { td3_.load(b); });
  a.template proxy<std::string>([&] { return dqn_.save(); }, [&](const std::string& b) { dqn_.load(b); });
  if constexpr (!A::kLoading) {
    // The rest reserved at once: a string grown by doubling held its old and
    // new buffers together (25 MB more at the peak for a 17 MB checkpoint).
    a.reserve(save_bytes_bound() + (64 << 10));  // + generator, statistics
  }
  a.part("replay")(short_ring_)(long_ring_);
  a.part("exploration")(explored_);
  a.part("state store").template proxy<std::uint64_t>(
      [&] { return static_cast<std::uint64_t>(store_ ? store_->rows() : 0); },
      [&](std::uint64_t rows) {
        if (!store_) return;
        // The store of the interrupted run is still on disk: reopened by size.
        if (rows > store_->rows()) throw ModelFormatError("trainer checkpoint: the VAE state store has fewer rows than recorded");
        store_->truncate(rows);
      });
  a.part("pending")(short_)(long_);
  if constexpr (A::kLoading) {
    // The actor and step of each outcome are the maps' keys, not written twice.
    const auto stamp_keys = [](auto& pending) {
      for (auto& [actor, p] : pending) {
        for (auto& [step, o] : p.outcomes) {
          o.actor = actor;
          o.step = step;
        }
      }
    };
    stamp_keys(short_);
    stamp_keys(long_);
  }
  a.part("generator").template proxy<std::string>(
      [&] {
        std::ostringstream g;
        g << gen_;
        return g.str();
      },
      [&](const std::string& text) {
        std::istringstream g(text);
        g >> gen_;
      });
  // Field by field; wall-clock totals and update times are this process's.
  a.part("statistics");
  TrainerStats& st = stats_;
  if constexpr (A::kLoading) st = TrainerStats{};
  a(st.short_transitions)(st.long_transitions)(st.short_updates)(st.long_updates)(st.encoder_trained);
  a(st.vae_first_loss)(st.vae_last_loss)(st.last_critic_loss)(st.last_actor_loss)(st.last_q)(st.last_dqn_loss);
  a(st.reward_shift)(st.reward_scale)(st.long_reward_shift)(st.long_reward_scale)(long_rewards_fitted_);
  a.part("weights history");
  history_io(a, recent_actor_, kShortActorPolicy, cfg_.policy_lag);
  history_io(a, recent_long_, kLongPolicy, cfg_.policy_lag);
}

std::string Trainer::save() const {
  std::string out;
  state::Writer w(out);
  // The description takes a Trainer&; a Writer only reads through it.
  const_cast<Trainer*>(this)->io(w);
  return out;
}

void Trainer::load(const std::string& blob) {
  try {
    state::Reader r(blob, "trainer checkpoint");
    io(r);
    r.finish();
  } catch (const state::FormatError& e) {
    throw ModelFormatError(e.what());
  }
  if (train_short_ && stats_.encoder_trained) remember(recent_actor_, {kShortActorPolicy, stats_.short_transitions, td3_.export_actor()});
  if (train_long_) remember(recent_long_, {kLongPolicy, stats_.long_transitions, dqn_.export_q()});
  out_.clear();
}

}  // namespace airs::learn
