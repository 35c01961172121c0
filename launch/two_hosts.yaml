# The service on two hosts (docs/multi_host.md): HOST_A runs env_node (the
# AP side), HOST_B runs this launcher, the agents and the learner. Traffic is
# UDPv4 between the two addresses of dds_profiles_multihost.xml (edit them),
# discovery by initial peers, no multicast and no shared memory.
#
# On HOST_B, with the build and the run directory at the same paths on both
# hosts (a shared file system, e.g. NFS):
#
#   build/tools/launch/airs_launch launch/two_hosts.yaml --run-dir /shared/runs/r1
#
# env_node is started on HOST_A by env_node_on_host_a.sh next to this file
# (an ssh wrapper; docs/multi_host.md gives it), which the launcher runs and
# supervises like any node.

scenario_from: paper.yaml          # the paper's scenario: the scenario: section of launch/paper.yaml

launcher:
  domain: 0                        # DDS domain id of the run (--domain overrides)
  actors: 1                        # env/agent pairs feeding the one learner (--actors overrides)
  mode: lockstep                   # lockstep (bit-reproducible) or async (throughput) (--mode overrides)
  episodes: 300                    # episodes per actor (--episodes overrides); the paper trains 600 (--episodes 600, about twice as long)
  start_timeout_s: 90              # every node must report ready within this many seconds (ssh adds a little)
  profiles: dds_profiles_multihost.xml   # UDPv4 between the two hosts, initial peers (edit the two addresses)
  nodes:                           # started in this order; per_actor: once per actor with --actor A
    - {name: env_node, per_actor: true, exe: env_node_on_host_a.sh}   # on HOST_A through ssh
    - {name: short_agent_node, per_actor: true}  # the AP's fast agent: AIRS phases and offloading ratios
    - {name: long_agent_node, per_actor: true}   # the AIRS placement controller
    - {name: learner, per_actor: false}          # replay, updates and policy weights for all actors (gets --actors N)

env_node:
  mode: lockstep                   # lockstep or async; the launcher overwrites it with launcher.mode
  episodes: 300                    # episodes to run; the launcher overwrites it with launcher.episodes
  action_timeout_s: 30             # fail if an agent has not answered a state within this many seconds
  start_timeout_s: 60              # fail if the agents (and learner) are not matched within this many seconds
  require_learner: true            # wait for a learner reading the outcomes before starting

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
  exploration_states: 2000         # uniform random short actions that the VAE is pre-trained on before TD3 starts [paper: ~80 000; 2000 = 20 episodes keeps the main job within minutes]
  updates_per_transition: 1        # TD3 updates per short transition (DESIGN §2.2 lockstep: a fixed number)
  long_updates_per_transition: 1   # DQN updates per long transition
  long_warmup_transitions: 32      # DQN updates start once this many long transitions are stored (half a batch)
  explore: true                    # training: exploration noise and epsilon-greedy; false evaluates the policies
  rate_scale_bps: 2.0e7            # the actor sees R_prev / 2e7 (rates are ~1e7 bit/s at B = 2 MHz) next to the latent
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
  dqn:
    hidden: [128, 128]             # two hidden layers [paper]; width assumed
    lr: 1.0e-4                     # [paper]
    gamma: 0.9                     # [paper]
    batch_size: 64
    replay_capacity: 10000
    double_dqn: false              # [paper] plain max over the target network (eq. 30)
    loss: huber                    # robust to reward outliers; mse is the paper's eq. 30
    target_period: 200             # updates between target copies
    epsilon: {kind: linear, start: 1.0, end: 0.05, steps: 1500}   # over the first 1500 long intervals (150 episodes, half the main job)

learner:
  checkpoint_every_episodes: 10    # checkpoint networks, optimisers, replay rings, generators and ledgers every N episodes (0: only at the end)
