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
  episodes: 2                      # episodes per actor (--episodes overrides)
  start_timeout_s: 60              # every node must report ready within this many seconds
  nodes:                           # started in this order; per_actor: once per actor with --actor A
    - {name: env_node, per_actor: true}          # the jammed-channel simulator (env_node serve)
    - {name: short_agent_node, per_actor: true}  # the AP's fast agent: AIRS phases and offloading ratios
    - {name: long_agent_node, per_actor: true}   # the AIRS placement controller
    - {name: learner, per_actor: false}          # replay, updates and policy weights for all actors (gets --actors N)

env_node:
  mode: lockstep                   # lockstep or async; the launcher overwrites it with launcher.mode
  episodes: 2                      # episodes to run; the launcher overwrites it with launcher.episodes
  action_timeout_s: 30             # fail if an agent has not answered a state within this many seconds
  start_timeout_s: 60              # fail if the agents (and learner) are not matched within this many seconds
  require_learner: true            # wait for a learner reading the outcomes before starting

short_agent_node:
  policy: model_based              # fixed | random | model_based (coherent AIRS phases, optimal ratio for the last measured rate)
  fixed_ratio: 0.5                 # fixed: every UE's offloading ratio (AIRS phases zero)

long_agent_node:
  policy: fixed                    # fixed (initial_position_m) | random (a grid point per long interval) | model_based (low above the UEs)

learner:
  replay_capacity: 10000           # steps kept per actor (the paper's replay size)
  checkpoint_every_episodes: 1     # checkpoint replay and ledger after every N completed episodes (0: only at the end)
