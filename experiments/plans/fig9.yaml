# Fig. 9: SINR (mean_sinr) and utility versus the number of DIRS elements N_D.
#
#   build/experiments/sweep/airs_sweep run experiments/plans/fig9.yaml --profile quick --out runs/experiments_quick/fig9
#
# Schemes as in fig7.yaml (without the Oracle). Each run's final value is its
# mean over the last 10 episodes.
base: ../../launch/local.yaml
# airs_sweep carries a scheme's overrides into the runs after it, so each
# scheme below spells out every key that any scheme changes.
episodes: 600
seeds: 5

sweep:
  key: scenario.sizes.dirs_elements
  name: N_D
  values: [512, 1024, 1536, 2048]  # [paper] 512 to 2048; 1536 is assumed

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

profiles:
  quick:                          # 1 seed x 30 episodes at the end points
    episodes: 30
    seeds: 1
    values: [512, 2048]
    overrides:
      learning.exploration_states: 500
      learning.dqn.epsilon.steps: 200
  paper:                          # 5 seeds x 50 episodes at every point (Fig. 7 trains 600)
    episodes: 50
    seeds: 5
    overrides:
      learning.exploration_states: 500
      learning.dqn.epsilon.steps: 200
