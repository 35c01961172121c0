# Every node of the service on this host (shared memory + UDP loopback, see
# dds_profiles.xml next to this file): one environment with its two agents
# per actor, and one learner for all actors.
#
#   build/tools/launch/airs_launch launch/local.yaml [--episodes N] [--actors N]
#
# airs_launch writes the resolved copy of this file (scenario inlined,
# env_node.mode and env_node.episodes set from the launcher's values) to
# <run_dir>/config.yaml, and every node reads that copy.

scenario_from: paper.yaml          # the paper's scenario: the scenario: section of launch/paper.yaml

launcher:
  domain: 0                        # DDS domain id of the run (--domain overrides)
  actors: 1                        # env/agent pairs feeding the one learner (--actors overrides)
  mode: lockstep                   # lockstep (bit-reproducible) or async (throughput) (--mode overrides)
  episodes: 300                    # episodes per actor (--episodes overrides); the paper trains 600 (--episodes 600, about twice as long)
  start_timeout_s: 60              # every node must report ready within this many seconds
  restart: on-failure              # a node that dies is started again: an agent alone, env_node or the learner
                                   # with every node from the learner's last checkpoint (airs_launch --help)
  max_restarts: 3                  # restarts over the whole run; one more death fails it
  restart_heartbeat_timeout_s: 15  # a restarted node silent this long is killed and started again (one more restart)
  nodes:                           # started in this order; per_actor: once per actor with --actor A
    - {name: env_node, per_actor: true}          # the jammed-channel simulator (env_node serve)
    - {name: short_agent_node, per_actor: true}  # the AP's fast agent: AIRS phases and offloading ratios
    - {name: long_agent_node, per_actor: true}   # the AIRS placement controller
    - {name: learner, per_actor: false}          # replay, updates and policy weights for all actors (gets --actors N)

env_node:
  mode: lockstep                   # lockstep or async; the launcher overwrites it with launcher.mode
  episodes: 300                    # episodes to run; the launcher overwrites it with launcher.episodes
  action_timeout_s: 30             # fail if an agent has not answered a state within this many seconds
  # training_timeout_s: 600        # ... a state that waits for trained weights (lockstep learning; the learner
                                   # may be pre-training the encoder: minutes on a loaded host)
  start_timeout_s: 60              # fail if the agents (and learner) are not matched within this many seconds
  require_learner: true            # wait for a learner reading the outcomes before starting
  spin_us: 0                       # poll this long for an action before sleeping on it (saves a wake-up, burns a core)
  resend_ms: 20                    # write an unanswered state again after this long (then twice as long, up to 1 s;
                                   # ten times as long for a state that waits for trained weights): the agents read
                                   # states best-effort, and an agent answers a repeated state with its cached action

short_agent_node:
  policy: learned                  # fixed | random | model_based (coherent AIRS phases, optimal ratio for the last measured rate) | learned (TD3-VAE from the learner)
  fixed_ratio: 0.5                 # fixed: every UE's offloading ratio (AIRS phases zero)
  phases: random                   # learned with learning.learn_phases false: AIRS phases random | zero | coherent

long_agent_node:
  policy: learned                  # fixed (initial_position_m) | random (a grid point per long interval) | model_based (low above the UEs) | learned (DQN from the learner)

# DDADSO's networks and schedules (learner and learned agents read this).
# [paper] marks the paper's values (Table III, §V); the rest are assumed.
learning:
  short_algorithm: td3             # td3 (DDADSO) | ddpg (DDPG-based DDADSO)
  learn_phases: true               # the actor picks AIRS phases and ratios; false: ratios only (Fixed/Random AIRS)
  phase_reference: none            # none: the actor's phases are the AIRS phases (the paper) | coherent: offsets from the
                                   # phases that align the strongest UE's cascade, from the state's CSI (agent and learner alike);
                                   # with td3.phase_start_bias and phase_offset_penalty, see results/calibrated/diagnosis.md
  exploration_states: 2000         # uniform random short actions that the VAE is pre-trained on before TD3 starts [paper: ~80 000; 2000 = 20 episodes keeps the main job within minutes]
  updates_per_transition: 1        # TD3 updates per short transition (DESIGN §2.2 lockstep: a fixed number)
  long_updates_per_transition: 1   # DQN updates per long transition
  long_warmup_transitions: 32      # DQN updates start once this many long transitions are stored (half a batch)
  # policy_lag: 0                  # lockstep: a state of step t acts with the weights of every transition up to t-1-L
  # publish_every: 1               # publish the short actor and the DQN after every N-th transition and each episode's
                                   # last; a lockstep state asks for the newest of those versions (schedule.hpp).
                                   # (Comments, so that the sweeps' derived launch files, compared as text, stay as they were.)
  explore: true                    # training: exploration noise and epsilon-greedy; false evaluates the policies
  normalize_rewards: true          # standardise the rewards the critics learn from (short: the exploration phase's mean and spread; long: the first
                                   # long_warmup_transitions'); the penalty part of the reward does not depend on the ratios and grows with K
                                   # (about -10 per interval at K = 15), and unstandardised it drove every ratio to 0 (Fig. 10: every deadline missed)
  rate_scale_bps: 2.0e7            # the actor sees R_prev / 2e7 (rates are ~1e7 bit/s at B = 2 MHz) next to the latent
  update_impl: flat                # flat: Adam and target updates once over one buffer per network set | reference:
                                   # torch::optim::Adam per tensor; the same results bit for bit, flat is faster |
                                   # manual: TD3's and DQN's passes written by hand (Eigen), 0.6x to 0.7x flat's TD3 update
                                   # time (results/training_speed.md); equal to flat within float rounding, not bit for bit
  vae:
    hidden: [16, 8]                # [paper] encoder widths, the decoder mirrors them
    latent_dim: 4                  # [paper]
    leaky_slope: 0.01              # LeakyReLU [paper]; slope: LibTorch's default
    lr: 1.0e-4                     # [paper]
    batch_size: 64                 # [paper]
    epochs: 20                     # [paper]
    beta: 1.0                      # weight of the KL term of the ELBO (eq. 33 as written)
  td3:
    actor_hidden: [64, 64]         # not in the paper; 64 halves the update time of 128 on this 2-core machine
    critic_hidden: [64, 64]
    actor_lr: 1.0e-4               # [paper]
    critic_lr: 2.0e-5              # [paper]
    batch_size: 64                 # [paper]
    replay_capacity: 10000         # [paper]
    gamma: 0.9                     # not given for TD3; the paper's DQN value
    tau: 0.005                     # TD3 paper
    policy_delay: 2                # TD3 paper
    target_noise: 0.2              # TD3 paper (on logits and angles)
    target_noise_clip: 0.5         # TD3 paper
    explore_noise_ratio: 0.3       # std of the noise on the ratio logits while training
    explore_noise_phase: 0.3       # std of the noise on the phases (rad) while training
    phase_start_bias: 0.0          # > 0: the actor's phases start near 0 rad (its cos outputs' initial bias); 0: plain init
    phase_offset_penalty: 0.0      # weight of sum over elements of 1 - cos(phase output) in the actor loss; 0: off
  dqn:
    hidden: [128, 128]             # two hidden layers [paper]; width assumed
    lr: 1.0e-4                     # [paper]
    gamma: 0.9                     # [paper]
    batch_size: 64
    replay_capacity: 10000
    double_dqn: false              # [paper] plain max over the target network (eq. 30)
    # action_space: grid           # grid [paper, the default]: one Q output per AIRS grid position (847);
                                   # branching: a shared trunk with a value and one advantage head per axis
                                   # (11 + 11 + 7), Q = V + sum of centred advantages (Tavakoli et al. 2018),
                                   # which learns the placement from far fewer transitions. (A comment, so
                                   # that the sweeps' derived launch files, compared as text, stay as they were.)
    loss: huber                    # robust to reward outliers; mse is the paper's eq. 30
    target_period: 200             # updates between target copies
    epsilon: {kind: linear, start: 1.0, end: 0.05, steps: 1500}   # over the first 1500 long intervals (150 episodes, half the main job)

learner:
  checkpoint_every_episodes: 10    # checkpoint networks, optimisers, replay rings, generators and ledgers every N episodes (0: only at the end)
  checkpoint_min_interval_s: 2     # but skip an episode's checkpoint while the last one is younger than this
  nice_when_storing: 10            # a learner with nothing to train (no learned agent) lowers its threads' priority
                                   # by this much, leaving the cores to the step's critical path (0: keep it)
  # ingest: queue                  # queue: hand each sample to the main thread (the reference; one more wake-up per
                                   # sample) | listener: take it in on the DDS listener's thread. A comment, like publish_every.
  blas_threads: 0                  # OpenBLAS threads for the updates' matrix products; 0: OpenBLAS's pool, one per core.
                                   # 1 is faster here (results/training_speed.md) but sums some products in another
                                   # order, so metrics differ in the last bits from runs with the pool
