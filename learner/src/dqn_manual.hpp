// The DQN update written out by hand (UpdateImpl::kManual, rl.hpp): the
// target of eq. 30 from the target network (the max over the grid, or the
// double-DQN choice of the online network), for a grid of Q-values or for
// the branching head [V, A_x, A_y, A_z] with centred advantages; the Huber or
// squared TD error; its gradient through the network. Clipping and Adam run
// as AdamStep::loop_step, the target copy as for kFlat.
//
// It computes what rl_dqn.cpp's autograd update computes, in the same order,
// on the same flat buffers (ParamSet), so save, load and the exported network
// do not depend on the implementation; the products are Eigen's, so results
// agree with autograd's within a tolerance (tests/learning/test_update_impl.cpp).
//
// LibTorch-free (Eigen only). The caller owns the parameter and gradient
// buffers; a DqnPasses owns its scratch. Not thread-safe.
#pragma once

#include <array>

#include "td3_manual.hpp"

namespace airs::learn::manual {

struct DqnShape {
  int obs_dim = 0;
  Net q;                        // obs_dim -> num_actions, or 1 + axes (branching)
  bool branching = false;
  std::array<int, 3> axes{};    // branching: actions per axis
  double gamma = 0.9;
  bool double_dqn = false;
  bool huber = true;            // else the squared error
  double huber_delta = 1.0;
};

struct DqnStats {
  double loss = 0.0, q_mean = 0.0, target_mean = 0.0;
};

class DqnPasses {
 public:
  explicit DqnPasses(DqnShape shape);

  // The loss gradient of one batch at the parameters `online` with the
  // target network `target` (buffers of one layout), written into `grad`
  // (replacing what was there). Actions are checked by the caller.
  DqnStats gradients(const float* online, const float* target, const DiscreteBatch& b, float* grad);

 private:
  // Per row of `out` (rows x outputs): the centred advantages of the
  // branching head into adv_ (rows x sum of axes); nothing for a grid.
  void centre(const float* out, int rows);
  // Per row: the value of eq. 30's next state, the max over actions of the
  // target network (or its value at the online network's argmax).
  void next_values(const float* target_out, const float* online_out, int rows);
  // The branching head's advantage outputs per row (the sum of the axes).
  int adv_width() const { return s_.axes[0] + s_.axes[1] + s_.axes[2]; }

  DqnShape s_;
  MlpPass online_pass_, target_pass_;
  Buffer in_, adv_, adv_online_, next_, y_, dout_;
  std::vector<int> choice_;  // rows x (1 or 3): the argmax per row (and axis)
};

}  // namespace airs::learn::manual
