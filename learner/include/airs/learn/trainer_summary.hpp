// The trainer's part of learner_summary.yaml: its counts, losses, reward
// standardisation and where the learner's time went, as the YAML block of the
// `training:` key (starting on a new line). Pure formatting.
#pragma once

#include <string>

#include "airs/learn/trainer.hpp"

namespace airs::learn {

// `wall_s`: the learner's time from ready to stop; `checkpoint_ms`: the time
// its checkpoints took (Checkpointer::ms_total()).
std::string training_summary_yaml(const TrainerStats& st, double wall_s, double checkpoint_ms);

}  // namespace airs::learn
