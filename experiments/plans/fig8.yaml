# Fig. 8: energy and utility versus the number of AIRS elements N_A.
#
#   build/experiments/sweep/airs_sweep run experiments/plans/fig8.yaml --profile quick --out runs/experiments_quick/fig8
#
# Schemes as in fig7.yaml, plus the three AIRS baselines of the paper:
#   Fixed-AIRS   AIRS at its initial position, phases zero; TD3-VAE on the ratios only
#   Random-AIRS  random grid point per long interval, random phases; TD3-VAE on the ratios only
#   WO-AIRS      no AIRS (N_A pinned to 0 whatever the sweep value); TD3-VAE on the ratios
# Each run's final value is its mean over the last 10 episodes.
base: ../../launch/local.yaml
# airs_sweep carries a scheme's overrides into the runs after it, so each
# scheme below spells out every key that any scheme changes.
episodes: 600
seeds: 5

sweep:
  key: scenario.sizes.airs_elements
  name: N_A
  values: [16, 32, 64, 128, 200]  # [paper] 16 to 200; the inner points are assumed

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
  - name: Fixed-AIRS
    overrides:
      learning.short_algorithm: td3
      learning.learn_phases: false
      long_agent_node.policy: fixed
      short_agent_node.policy: learned
      short_agent_node.phases: zero
      scenario.clock.short_per_long: 10
      scenario.clock.long_per_episode: 10
      scenario.airs.initial_position_m: [0, 190, 100]
  - name: Random-AIRS
    overrides:
      learning.short_algorithm: td3
      learning.learn_phases: false
      long_agent_node.policy: random
      short_agent_node.policy: learned
      short_agent_node.phases: random
      scenario.clock.short_per_long: 10
      scenario.clock.long_per_episode: 10
      scenario.airs.initial_position_m: [0, 190, 100]
  - name: WO-AIRS
    overrides:
      learning.short_algorithm: td3
      learning.learn_phases: false
      long_agent_node.policy: fixed
      short_agent_node.policy: learned
      short_agent_node.phases: random
      scenario.clock.short_per_long: 10
      scenario.clock.long_per_episode: 10
      scenario.airs.initial_position_m: [0, 190, 100]
      scenario.sizes.airs_elements: 0

profiles:
  quick:                          # 1 seed x 30 episodes at the end points
    episodes: 30
    seeds: 1
    values: [16, 200]
    overrides:
      learning.exploration_states: 500
      learning.dqn.epsilon.steps: 200
  paper:                          # 5 seeds x 50 episodes at every point (Fig. 7 trains 600)
    episodes: 50
    seeds: 5
    overrides:
      learning.exploration_states: 500
      learning.dqn.epsilon.steps: 200
