// The `learner:` section of a launch file: how the learner node checkpoints
// and how it runs. Parsed here, in learner_core, so that the
// launcher checks it before any node starts and the learner reads it the
// same way. No DDS, no LibTorch; plain value.
#pragma once

namespace YAML {
class Node;
}

namespace airs::learn {

struct LearnerConfig {
  int checkpoint_every_episodes = 1;  // 0: only at the end
  // An episode's checkpoint is skipped while the last one is younger than
  // this, seconds: a fast run (the model-based policy finishes an episode in
  // tens of milliseconds) would otherwise spend a core writing checkpoints.
  double checkpoint_min_interval_s = 2.0;
  // With no learned policy the learner only stores transitions, off every
  // step's critical path: it lowers its priority by this much (0: not), so
  // that on shared cores the env and the agents run first when they wake.
  int nice_when_storing = 10;
  // OpenBLAS threads for the updates' matrix products (set_blas_threads);
  // 0 keeps OpenBLAS's default pool of one thread per core.
  int blas_threads = 0;
  // How samples reach the learner's cores (learner.ingest).
  //  kListener: each sample is taken in on the DDS thread that delivers it,
  //   one at a time under the node's ingest mutex (several listeners may
  //   fire on different threads): no hand-off to another thread on a step's
  //   path.
  //  kQueue: the listeners queue samples for the node's worker thread (the
  //   reference: the same inputs in the same order, one more thread wake-up
  //   per sample). The default: the one measurement so far had the listener
  //   path at 0.86x of it (one round on a loaded host, results/training_speed.md).
  enum class Ingest { kListener, kQueue } ingest = Ingest::kQueue;
};

// Reads the learner: mapping (null: the defaults) strictly. Throws
// ConfigError naming learner.<key>. (learner.replay_capacity, the size of a
// raw-state buffer the learner no longer keeps, is an unknown key.)
LearnerConfig parse_learner_config(const YAML::Node& section);

}  // namespace airs::learn
