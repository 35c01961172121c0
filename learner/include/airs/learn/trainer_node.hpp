// What the learner node needs of a Trainer besides its interface, none of it
// DDS: the `training:` block of learner_summary.yaml, the periodic progress
// line, and the checkpoint manifest's entry for the VAE state store.
#pragma once

#include <filesystem>
#include <optional>
#include <string>

#include "airs/learn/trainer.hpp"
#include "airs/state/manifest.hpp"

namespace airs::learn {

// The trainer's counts, losses, reward standardisation and where the
// learner's time went, as the YAML block of the `training:` key (starting on
// a new line). `wall_s`: the learner's time from ready to stop;
// `checkpoint_ms`: the time its checkpoints took (Checkpointer::ms_total()).
std::string training_summary_yaml(const TrainerStats& st, double wall_s, double checkpoint_ms);

// "N short / N long transitions, N / N updates, critic loss .., q .., dqn loss .."
std::string progress_line(const TrainerStats& st);

// Syncs `trainer`'s VAE state store and returns its entry for the checkpoint
// manifest (its path relative to `run_dir`, the bytes it holds and their
// CRC-32, a prefix: the store only grows); nullopt without a trainer or a
// store. Throws state::StateError when the store cannot be synced.
std::optional<state::FileCheck> synced_store_check(Trainer* trainer, const std::filesystem::path& run_dir);

}  // namespace airs::learn
