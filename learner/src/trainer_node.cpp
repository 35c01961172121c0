#include "airs/learn/trainer_node.hpp"

#include <algorithm>
#include <vector>

#include <fmt/format.h>

namespace airs::learn {

namespace {

double median(std::vector<float> v) {
  if (v.empty()) return 0.0;
  const auto k = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

std::string percent(double part, double whole) { return whole > 0 ? fmt::format("{:.1f}", 100.0 * part / whole) : "0"; }

}  // namespace

std::string training_summary_yaml(const TrainerStats& st, double wall_s, double checkpoint_ms) {
  const auto num = [](double v) { return fmt::format("{}", v); };
  const std::uint64_t updates = st.short_updates + st.long_updates;
  return fmt::format(
      "\n  short_transitions: {}\n  long_transitions: {}\n  short_updates: {}\n  long_updates: {}\n"
      "  encoder_trained: {}\n  vae_pretrain_s: {}\n  vae_loss_first_epoch: {}\n  vae_loss_last_epoch: {}\n"
      "  update_ms_mean: {}\n  td3_update_ms_median: {}\n  dqn_update_ms_median: {}\n  update_share_percent: {}\n"
      "  publish_ms_total: {}\n  checkpoint_ms_total: {}\n"
      "  wall_s: {}\n  last_critic_loss: {}\n  last_actor_loss: {}\n  last_dqn_loss: {}\n"
      "  reward_shift: {}\n  reward_scale: {}\n  long_reward_shift: {}\n  long_reward_scale: {}",
      st.short_transitions, st.long_transitions, st.short_updates, st.long_updates, st.encoder_trained ? "true" : "false",
      num(st.pretrain_s), num(st.vae_first_loss), num(st.vae_last_loss),
      num(updates > 0 ? st.update_ms_total / static_cast<double>(updates) : 0.0), num(median(st.short_update_ms)),
      num(median(st.long_update_ms)), percent(st.update_ms_total / 1000.0, wall_s), num(st.publish_ms_total),
      num(checkpoint_ms), num(wall_s), num(st.last_critic_loss), num(st.last_actor_loss), num(st.last_dqn_loss),
      num(st.reward_shift), num(st.reward_scale), num(st.long_reward_shift), num(st.long_reward_scale));
}

std::string progress_line(const TrainerStats& st) {
  return fmt::format("{} short / {} long transitions, {} / {} updates, critic loss {:.4g}, q {:.4g}, dqn loss {:.4g}",
                     st.short_transitions, st.long_transitions, st.short_updates, st.long_updates, st.last_critic_loss,
                     st.last_q, st.last_dqn_loss);
}

std::optional<state::FileCheck> synced_store_check(Trainer* trainer, const std::filesystem::path& run_dir) {
  StateStore* store = trainer != nullptr ? trainer->store() : nullptr;
  if (store == nullptr) return std::nullopt;
  store->sync();
  return state::FileCheck{std::filesystem::path(store->path()).lexically_relative(run_dir).string(), store->bytes(),
                          store->crc(), /*prefix=*/true};
}

}  // namespace airs::learn
