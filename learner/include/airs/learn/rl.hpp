// Deep-RL algorithms of the two agents (paper §IV): TD3 (and DDPG, the same
// machinery with one critic, no delay and no target smoothing) for the short
// timescale, DQN over the AIRS grid for the long timescale, the VAE that
// compresses the short state, and TD3-VAE, their composition.
//
// This header is LibTorch-free: every network lives behind a pointer to an
// implementation in learner/src/rl_common.cpp, rl_td3.cpp and rl_dqn.cpp
// (with the trainer's, the only TUs that include LibTorch), so the nodes that
// use these classes compile at normal speed. Observations,
// actions and batches are plain row-major float arrays.
//
// Short actions are in range by construction: ratio = sigmoid(logit) in
// [0, 1], phase = atan2(sin, cos) of an output pair wrapped to [0, 2 pi);
// exploration and target-smoothing noise are added to the logits and angles
// before the squashing, never clipped afterwards. The critics see the action
// as [2 ratios - 1, cos(theta), sin(theta)]: centred, and with no wrap
// discontinuity.
//
// Every object owns its networks, optimisers, counters and private random
// generator; save() captures all of them in a checksummed byte string and
// load() of that string reproduces identical actions and updates. Results
// are bit-identical run to run on CPU for the same config (whose seed fixes
// the initial weights) and the same inputs, with a fixed LibTorch thread
// count. Not thread-safe: use each object from one thread at a time.
// Constructing or loading one briefly reseeds LibTorch's global generator
// (then restores it), so do neither while another thread draws from it.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace airs::learn {

// A bad configuration value; the message names the key and the value.
class RlConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A byte string that is not a valid saved state of this object (corrupt,
// truncated, another kind of object, or other network sizes).
class ModelFormatError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// One training statistic (CppRl's UpdateDatum), for the node to log.
struct Metric {
  std::string name;
  double value = 0.0;
};
using Metrics = std::vector<Metric>;
// Value of `name` in `m`; throws std::out_of_range if absent.
double metric(const Metrics& m, const std::string& name);

// LibTorch's intra-op threads, and inter-op threads (settable once per
// process, before any parallel work; later attempts are ignored).
void set_torch_threads(int intra_op, int inter_op = 1);
// OpenBLAS's threads for LibTorch's matrix products (its pthread build keeps
// a pool of its own, one thread per core by default, which set_torch_threads
// does not reach). n < 1 leaves it alone. One thread is faster for these
// networks' 64-row products, but it sums some products in another order than
// the pool does, so results differ in the last bits from a run with the
// pool. Returns false if the BLAS is not OpenBLAS (nothing changed).
bool set_blas_threads(int n);
// Keeps the heap that updates free for the next update (heap.cpp): glibc
// otherwise gives the free top of the heap back to the system after each
// update and faults it in again, page by page, on the next. Changes no
// result; the peak memory is what it was. Returns false if glibc refused.
bool keep_heap_for_updates();
// Seeds LibTorch's global generator (nothing here draws from it after
// construction; provided for callers that use LibTorch themselves).
void torch_manual_seed(std::uint64_t seed);

enum class Activation { kReLU, kLeakyReLU };

// How update() computes gradients and runs the optimiser and the target
// updates. All three load each other's saved states; kFlat and kReference
// give bitwise-identical parameters, kManual the same within float rounding
// (tests/learning/test_update_impl.cpp states the tolerances).
// kFlat: every network set's tensors are views of one buffer, and Adam,
// gradient zeroing and clipping, and soft or hard target updates are single
// ATen calls over that buffer (about 8 calls per optimiser step).
// kReference: torch::optim::Adam over separate tensors (ten calls per tensor
// per step), per-tensor target updates.
// kManual: kFlat's buffers, and TD3 / DDPG's forward and backward passes
// written by hand on Eigen products, clipping, Adam and the soft target
// update one loop each over a buffer: no autograd and no dispatcher call
// but the smoothing noise's draw; DQN's likewise (dqn_manual.hpp), and the
// VAE's (vae_manual.hpp), whose one dispatcher call is the
// reparameterisation's draw.
enum class UpdateImpl { kFlat, kReference, kManual };

// Draws one standard normal / one uniform in [0, 1). The caller owns the
// stream, so exploration at step t can come from e.g. env::make_stream(seed,
// Stream::kAction, t) and be regenerated without replaying earlier steps.
using NormalSource = std::function<double()>;
using UniformSource = std::function<double()>;

// ---------------------------------------------------------------- TD3 / DDPG

struct Td3Config {
  int obs_dim = 4;       // observation size (the VAE latent in TD3-VAE)
  int num_ratios = 3;    // K offloading ratios chi_k, each in [0, 1]
  int num_phases = 128;  // N_A AIRS phases theta_n, each in [0, 2 pi) rad
  // Widths n_mu, n_Q (paper: not given; assumed).
  std::vector<int> actor_hidden{128, 128};
  std::vector<int> critic_hidden{128, 128};
  Activation activation = Activation::kLeakyReLU;  // assumed
  double leaky_slope = 0.01;                       // assumed (LibTorch default)
  double actor_lr = 1e-4;                          // paper
  double critic_lr = 2e-5;                         // paper
  int batch_size = 64;          // paper; for the learner's sampler (update takes any size)
  int replay_capacity = 10000;  // paper; for the learner's replay
  double gamma = 0.9;           // gamma_2 of eq. 31; assumed (the paper gives DQN's 0.9 only)
  double tau = 0.005;           // psi of eq. 32; assumed (TD3 paper value)
  bool twin_critics = true;     // min over two target critics (eq. 31); false = DDPG
  int policy_delay = 2;         // critic updates per actor/target update; assumed (TD3 value)
  // Target-policy smoothing (eq. 31's epsilon): N(0, target_noise^2) clipped
  // to +-target_noise_clip, added to target logits and angles (rad). Assumed
  // (TD3 values); 0 = off.
  double target_noise = 0.2;
  double target_noise_clip = 0.5;
  // Exploration noise std, added before squashing: to ratio logits, and to
  // phases (rad). Assumed.
  double explore_noise_ratio = 0.3;
  double explore_noise_phase = 0.3;
  // Weight of mean (|(sin, cos) pair|^2 - 1)^2 in the actor loss: keeps the
  // pre-atan2 pairs away from 0 where the angle is ill-conditioned. Assumed.
  double phase_norm_penalty = 1e-3;
  // Initial bias of the actor's cos outputs (sin's stay at their random
  // init): > 0 starts every phase output near 0 rad, with
  // learning.phase_reference coherent near the reference. 0 = the plain
  // initialisation (the default, and the paper's).
  double phase_start_bias = 0.0;
  // Weight of sum_n (1 - cos(phase output n)), averaged over the batch, in
  // the actor loss: pulls every phase output towards 0 rad (with
  // learning.phase_reference coherent, towards the reference) with a force
  // that does not shrink as N_A grows, so that the actor departs from it
  // only where the critic keeps pointing away. 0 = off (the default, and
  // the paper's).
  double phase_offset_penalty = 0.0;
  double max_grad_norm = 0.0;  // gradient-norm clip per optimiser step; 0 = off
  std::uint64_t seed = 1;      // initial weights and target-smoothing noise
  UpdateImpl update_impl = UpdateImpl::kFlat;
};
// TD3 config turned into DDPG: one critic, actor and targets updated every
// step, no target smoothing. Everything else (sizes, rates, tau) is kept.
Td3Config ddpg(Td3Config base = {});

// Actions as applied by the environment.
struct ContinuousAction {
  std::vector<double> ratios;  // K, in [0, 1]
  std::vector<double> phases;  // N_A, rad, in [0, 2 pi)
};

// B transitions, row-major. An action row is [ratios (K), phases (N_A, rad)],
// i.e. ContinuousAction flattened (width action_dim()).
struct ContinuousBatch {
  std::size_t size = 0;
  std::vector<float> obs;       // B x obs_dim
  std::vector<float> action;    // B x (K + N_A)
  std::vector<float> reward;    // B
  std::vector<float> next_obs;  // B x obs_dim
  std::vector<float> done;      // B; 1 = terminal (no bootstrap), 0 otherwise
};

class Td3 {
 public:
  explicit Td3(const Td3Config& cfg);  // throws RlConfigError
  ~Td3();
  Td3(Td3&&) noexcept;
  Td3& operator=(Td3&&) noexcept;

  const Td3Config& config() const;
  int action_dim() const;  // K + N_A

  // Deterministic policy action. Throws std::invalid_argument for a wrong
  // size or a non-finite observation, std::runtime_error if the network
  // outputs are non-finite (diverged weights).
  ContinuousAction act(const std::vector<float>& obs) const;
  // With explore, adds explore_noise_* times draws of `normal` (K + N_A of
  // them) to the logits and angles.
  ContinuousAction act(const std::vector<float>& obs, bool explore, const NormalSource& normal) const;

  // One critic step (eq. 31) and, every policy_delay-th call, one actor step
  // and soft target updates (eq. 32). Returns critic_loss, q_mean,
  // target_mean and, on actor steps, actor_loss. Throws
  // std::invalid_argument for inconsistent sizes or non-finite values.
  Metrics update(const ContinuousBatch& batch);
  std::uint64_t updates() const;  // update() calls so far
  // Every parameter of the actor, critics and targets, in a fixed order (to
  // compare two objects, e.g. two UpdateImpl; save() is not byte-stable).
  std::vector<float> weights() const;
  // The gradients the next update() on `batch` starts from, unclipped, at the
  // current parameters: of the actor loss through the current critic 1 for
  // the actor, of the critic loss for the critics, in weights() order of the
  // online networks [actor | critic 1 | critic 2]. Changes no parameter,
  // moment, counter or the generator (the smoothing noise is the draw
  // update() would make). For comparing UpdateImpl.
  std::vector<float> gradients(const ContinuousBatch& batch);

  // Everything: networks, targets, optimisers, counters, generator.
  std::string save() const;
  void load(const std::string& blob);  // throws ModelFormatError; *this unchanged then
  // The actor only (what an agent needs to act; the learner publishes this).
  // load_policy replaces the actor and keeps everything else.
  std::string save_policy() const;
  void load_policy(const std::string& blob);
  // The actor as airs-policy/2 (inference.hpp), for agents without LibTorch.
  std::string export_actor() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// ----------------------------------------------------------------------- DQN

// epsilon(step): linear from start to end over `steps`, then end; or
// exponential end + (start - end) exp(-step / steps).
struct EpsilonSchedule {
  enum class Kind { kLinear, kExponential };
  Kind kind = Kind::kLinear;
  double start = 1.0;
  double end = 0.05;     // assumed
  double steps = 10000;  // assumed
  double at(std::uint64_t step) const;
};

enum class DqnLoss { kHuber, kMse };

// How the Q-network's outputs map to the actions (grid positions, index
// (iz * ny + iy) * nx + ix).
// kGrid: one output per action, Q(s, a) = output a (the paper's DQN).
// kBranching: an action-branching dueling head (Tavakoli et al. 2018, with
//   the branches sharing the whole trunk): outputs [V, A_x (nx), A_y (ny),
//   A_z (nz)] and Q(s, (ix, iy, iz)) = V + sum_d (A_d(a_d) - mean A_d), a
//   joint Q over the grid that is additive over the axes (1 + nx + ny + nz
//   outputs instead of nx ny nz). Every transition trains the value and one
//   advantage of each axis, so the Q of a position learns from every
//   transition that shares its x, y or z. Its greedy action is the per-axis
//   argmax (= the argmax over the grid); eq. 30's target is the max of this
//   Q over the grid, V' + sum_d max (A'_d - mean A'_d) (the "sum" form).
enum class DqnActionSpace { kGrid, kBranching };

struct DqnConfig {
  int obs_dim = 4;
  int num_actions = 847;  // AIRS grid positions (11 x 11 x 7)
  DqnActionSpace action_space = DqnActionSpace::kGrid;
  // With kBranching: the grid's points per axis (x, y, z), whose product
  // must be num_actions. Unused with kGrid.
  std::array<int, 3> axes{11, 11, 7};
  std::vector<int> hidden{128, 128};  // two hidden layers of n_DQN (paper); width assumed
  Activation activation = Activation::kReLU;  // assumed
  double leaky_slope = 0.01;
  double lr = 1e-4;    // paper
  double gamma = 0.9;  // gamma_1 of eq. 30, paper
  int batch_size = 64;          // assumed; for the learner's sampler
  int replay_capacity = 10000;  // assumed; for the learner's replay
  bool double_dqn = false;      // paper: plain max over the target network (eq. 30)
  // The paper squares the TD error (eq. 30); Huber (quadratic within
  // huber_delta) is the default for robustness to reward outliers. Assumed.
  DqnLoss loss = DqnLoss::kHuber;
  double huber_delta = 1.0;
  int target_period = 200;     // updates between hard target copies; assumed
  double max_grad_norm = 10.0;  // 0 = off; assumed
  EpsilonSchedule epsilon;
  std::uint64_t seed = 1;
  UpdateImpl update_impl = UpdateImpl::kFlat;

  // Outputs of the Q-network: num_actions, or 1 + the sum of axes.
  int outputs() const;
};

struct DiscreteBatch {
  std::size_t size = 0;
  std::vector<float> obs;             // B x obs_dim
  std::vector<std::int64_t> action;   // B, in [0, num_actions)
  std::vector<float> reward;          // B
  std::vector<float> next_obs;        // B x obs_dim
  std::vector<float> done;            // B; 1 = terminal
};

class Dqn {
 public:
  explicit Dqn(const DqnConfig& cfg);
  ~Dqn();
  Dqn(Dqn&&) noexcept;
  Dqn& operator=(Dqn&&) noexcept;

  const DqnConfig& config() const;
  // epsilon-greedy at `step` (schedule index): draws one uniform; if below
  // epsilon, a second one picks a uniform action. Same errors as Td3::act.
  int act(const std::vector<float>& obs, std::uint64_t step, const UniformSource& uniform) const;
  int greedy(const std::vector<float>& obs) const;
  // Q of every action (num_actions), also with kBranching (expanded over the
  // grid from the heads; greedy() takes the per-axis argmax instead).
  std::vector<float> q_values(const std::vector<float>& obs) const;

  // One step on eq. 30 (Huber or squared TD error); the target network is
  // copied every target_period updates. Returns loss, q_mean, target_mean.
  Metrics update(const DiscreteBatch& batch);
  std::uint64_t updates() const;
  std::vector<float> weights() const;  // Q and target network parameters, as Td3::weights
  // The gradients the next update() on `batch` starts from, unclipped, of
  // the online network in weights() order. Changes no parameter, moment or
  // counter. For comparing UpdateImpl.
  std::vector<float> gradients(const DiscreteBatch& batch);

  std::string save() const;
  void load(const std::string& blob);
  std::string save_policy() const;  // online network only
  void load_policy(const std::string& blob);
  std::string export_q() const;     // online network as airs-policy/2 (kind q, or branching q)

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// ----------------------------------------------------------------------- VAE

struct VaeConfig {
  int input_dim = 0;                // S_in
  std::vector<int> hidden{16, 8};   // Table III; the decoder mirrors it
  int latent_dim = 4;               // Table III
  double leaky_slope = 0.01;        // LeakyReLU (Table III); slope assumed
  double lr = 1e-4;                 // paper
  int batch_size = 64;              // paper
  int epochs = 20;                  // paper
  // ELBO (eq. 33) = sum_d (x_d - xhat_d)^2 / 2 (Gaussian decoder, unit
  // variance, constants dropped) + beta * KL(q(z|s) || N(0, I)).
  double beta = 1.0;
  // Standardise inputs with per-dimension mean/std fitted on the
  // pre-training data, then frozen (raw channel magnitudes are ~1e-5).
  bool normalize_input = true;
  std::uint64_t seed = 1;  // initial weights, shuffling, reparameterisation
  UpdateImpl update_impl = UpdateImpl::kFlat;
};

struct VaeStats {
  double loss = 0.0;       // ELBO per sample (normalised space)
  double recon_mse = 0.0;  // mean squared reconstruction error per element (normalised space)
  double kl = 0.0;         // KL per sample
};

class Vae {
 public:
  explicit Vae(const VaeConfig& cfg);
  ~Vae();
  Vae(Vae&&) noexcept;
  Vae& operator=(Vae&&) noexcept;

  const VaeConfig& config() const;

  // `data` holds `rows` states of input_dim floats. Fits the normaliser on
  // `data` first if it is enabled and not fitted yet, then runs `epochs`
  // (config value if < 0) of shuffled minibatch Adam. Returns the mean
  // training stats of each epoch.
  std::vector<VaeStats> pretrain(const std::vector<float>& data, std::size_t rows, int epochs = -1);
  // One Adam step on one batch (continual training); fits nothing.
  VaeStats train_step(const std::vector<float>& data, std::size_t rows);
  // The gradients (encoder then decoder, as weights()) the next
  // train_step() on this batch starts from, with the same reparameterisation
  // draws; changes no parameter, moment or generator. For comparing UpdateImpl.
  std::vector<float> gradients(const std::vector<float>& data, std::size_t rows);
  // Deterministic evaluation: the decoder applied to the posterior mean.
  VaeStats evaluate(const std::vector<float>& data, std::size_t rows) const;

  std::vector<float> encode_mean(const std::vector<float>& obs) const;  // latent_dim
  std::vector<float> encode_mean_batch(const std::vector<float>& data, std::size_t rows) const;
  std::vector<float> reconstruct(const std::vector<float>& obs) const;  // raw units
  bool normaliser_fitted() const;
  std::vector<float> weights() const;  // encoder and decoder parameters, as Td3::weights

  std::string save() const;
  void load(const std::string& blob);
  std::string save_policy() const;  // normaliser + encoder
  void load_policy(const std::string& blob);
  std::string export_encoder() const;  // normaliser + encoder as airs-policy/2

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// ------------------------------------------------------------------- TD3-VAE

struct Td3VaeConfig {
  VaeConfig vae;
  Td3Config td3;  // td3.obs_dim is set to vae.latent_dim
  // Frozen after pre-training (default): the actor's and critics' input
  // distribution stays stationary while the two agents learn, so the TD3
  // targets and the long agent's view of the short policy do not drift with
  // the representation. Unfrozen: each update() also takes one VAE ELBO step
  // on the batch's observations (the RL losses never reach the encoder).
  bool freeze_encoder = true;
};

class Td3Vae {
 public:
  explicit Td3Vae(const Td3VaeConfig& cfg);
  ~Td3Vae();
  Td3Vae(Td3Vae&&) noexcept;
  Td3Vae& operator=(Td3Vae&&) noexcept;

  const Td3VaeConfig& config() const;
  Vae& vae();
  const Vae& vae() const;
  Td3& td3();
  const Td3& td3() const;

  std::vector<VaeStats> pretrain(const std::vector<float>& data, std::size_t rows, int epochs = -1);
  // obs are raw states (input_dim); the actor sees the latent mean (eq. 34
  // with z at its mean, so acting is deterministic apart from the noise).
  ContinuousAction act(const std::vector<float>& obs) const;
  ContinuousAction act(const std::vector<float>& obs, bool explore, const NormalSource& normal) const;
  // batch.obs / next_obs are raw states; returns the TD3 metrics, plus
  // vae_loss / vae_recon_mse when the encoder is not frozen.
  Metrics update(const ContinuousBatch& batch);

  std::string save() const;
  void load(const std::string& blob);
  std::string save_policy() const;  // normaliser + encoder + actor
  void load_policy(const std::string& blob);

 private:
  Td3VaeConfig cfg_;
  Vae vae_;
  Td3 td3_;
};

}  // namespace airs::learn
