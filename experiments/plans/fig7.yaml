# Fig. 7: convergence of the learned schemes on the paper's scenario
# (launch/paper.yaml through launch/local.yaml), and the Oracle line.
#
#   bash scripts/run_experiments.sh quick      # runs airs_oracle first and fills in the Oracle's position
#   build/experiments/sweep/airs_sweep run experiments/plans/fig7.yaml --profile quick --out runs/experiments_quick/fig7
#
# Schemes (DESIGN §2.3), all on the same four nodes:
#   DDADSO       DQN placement + TD3-VAE phases and ratios (local.yaml as is)
#   DDPG-DDADSO  the same with DDPG in place of TD3
#   DICO-WO-AD   TD3-VAE phases and ratios, the AIRS never moves
#   DADCO        approximation of the single-timescale scheme: no joint agent
#                exists in the service, so both agents act every interval
#                (J = 1, I = 100: an episode is still 100 steps); two networks
#                at one timescale, not one network. The DQN's epsilon schedule
#                counts its decisions, so it decays 10x faster in episodes.
#   DDADSO-CSI   DDADSO with the TD3 phases as offsets from the coherent phases of the
#                state's CSI (learning.phase_reference), started at 0 and pulled
#                towards it (td3.phase_offset_penalty): not the paper's; in the
#                calibrated scenario the paper's free phases are not learned
#                (results/calibrated/diagnosis.md); and the placement DQN with
#                the branching head (learning.dqn.action_space), which learns
#                where the flat 847-way head cannot
#   Oracle       the AIRS fixed at airs_oracle's best grid position (exhaustive
#                search with the model-based optimiser), model-based short
#                policy (coherent phases, optimal ratio given the last rate).
#                scripts/run_experiments.sh replaces the position below.
base: ../../launch/local.yaml
# airs_sweep carries a scheme's overrides into the runs after it, so each
# scheme below spells out every key that any scheme changes.
episodes: 600
seeds: 5

schemes:                          # every scheme sets every key any scheme changes (see below)
  - name: DDADSO
    overrides:
      learning.short_algorithm: td3
      learning.learn_phases: true
      long_agent_node.policy: learned
      short_agent_node.policy: learned
      short_agent_node.phases: random
      scenario.clock.short_per_long: 10
      scenario.clock.long_per_episode: 10
      scenario.airs.initial_position_m: [0, 190, 100]
      learning.phase_reference: none
      learning.td3.phase_start_bias: 0.0
      learning.td3.phase_offset_penalty: 0.0
  - name: DDPG-DDADSO
    overrides:
      learning.short_algorithm: ddpg
      learning.learn_phases: true
      long_agent_node.policy: learned
      short_agent_node.policy: learned
      short_agent_node.phases: random
      scenario.clock.short_per_long: 10
      scenario.clock.long_per_episode: 10
      scenario.airs.initial_position_m: [0, 190, 100]
      learning.phase_reference: none
      learning.td3.phase_start_bias: 0.0
      learning.td3.phase_offset_penalty: 0.0
  - name: DICO-WO-AD
    overrides:
      learning.short_algorithm: td3
      learning.learn_phases: true
      long_agent_node.policy: fixed
      short_agent_node.policy: learned
      short_agent_node.phases: random
      scenario.clock.short_per_long: 10
      scenario.clock.long_per_episode: 10
      scenario.airs.initial_position_m: [0, 190, 100]
      learning.phase_reference: none
      learning.td3.phase_start_bias: 0.0
      learning.td3.phase_offset_penalty: 0.0
  - name: DADCO
    overrides:
      learning.short_algorithm: td3
      learning.learn_phases: true
      long_agent_node.policy: learned
      short_agent_node.policy: learned
      short_agent_node.phases: random
      scenario.clock.short_per_long: 1
      scenario.clock.long_per_episode: 100
      scenario.airs.initial_position_m: [0, 190, 100]
      learning.phase_reference: none
      learning.td3.phase_start_bias: 0.0
      learning.td3.phase_offset_penalty: 0.0
  - name: DDADSO-CSI
    overrides:
      learning.short_algorithm: td3
      learning.learn_phases: true
      long_agent_node.policy: learned
      short_agent_node.policy: learned
      short_agent_node.phases: random
      scenario.clock.short_per_long: 10
      scenario.clock.long_per_episode: 10
      scenario.airs.initial_position_m: [0, 190, 100]
      learning.phase_reference: coherent
      learning.td3.phase_start_bias: 3.0
      learning.td3.phase_offset_penalty: 1.0
      learning.dqn.action_space: branching
  - name: Oracle
    overrides:
      learning.short_algorithm: td3
      learning.learn_phases: true
      long_agent_node.policy: fixed
      short_agent_node.policy: model_based
      short_agent_node.phases: random
      scenario.clock.short_per_long: 10
      scenario.clock.long_per_episode: 10
      scenario.airs.initial_position_m: [0, 190, 100]   # ORACLE_POSITION (airs_oracle's best_position_m)
      learning.phase_reference: none
      learning.td3.phase_start_bias: 0.0
      learning.td3.phase_offset_penalty: 0.0
      learning.dqn.action_space: grid

profiles:
  quick:                          # 2 seeds x 50 episodes; exploration and epsilon scaled to the shorter run
    episodes: 50
    seeds: 2
    overrides:
      learning.exploration_states: 500          # 5 episodes of uniform actions before TD3 (paper profile: 2000)
      learning.dqn.epsilon.steps: 300           # epsilon 1 -> 0.05 over 30 episodes of DDADSO (paper profile: 1500)
  paper:                          # Fig. 7: 600 training episodes, 5 seeds
    episodes: 600
    seeds: 5
