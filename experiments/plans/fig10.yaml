# Fig. 10: utility versus the number of UEs K (uniform in the 40 x 40 m
# square). Zero-forcing needs M >= K, so every run has M = 16 AP antennas
# (the paper's M = 12 cannot serve K = 15).
#
#   build/experiments/sweep/airs_sweep run experiments/plans/fig10.yaml --profile quick --out runs/experiments_quick/fig10
#
# Schemes as in fig7.yaml, and in place of the Oracle a Model-based reference
# (the model-based short policy with the AIRS at its start position): a grid
# search per K would cost more than the learned runs, and the AIRS position
# barely matters here (Fig. 6). Each run's final value is its mean over the
# last 10 episodes.
base: ../../launch/local.yaml
# airs_sweep carries a scheme's overrides into the runs after it, so each
# scheme below spells out every key that any scheme changes.
episodes: 600
seeds: 5

overrides:
  scenario.sizes.ap_antennas: 16

sweep:
  key: scenario.sizes.ues
  name: K
  values: [3, 6, 9, 12, 15]        # [paper] 3 to 15; the inner points are assumed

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
  - name: Model-based             # no learner: what a policy that knows the channels reaches at each K
    overrides:
      learning.short_algorithm: td3
      learning.learn_phases: true
      long_agent_node.policy: fixed
      short_agent_node.policy: model_based
      short_agent_node.phases: random
      scenario.clock.short_per_long: 10
      scenario.clock.long_per_episode: 10
      scenario.airs.initial_position_m: [0, 190, 100]

profiles:
  quick:                          # 1 seed x 30 episodes at the end points
    episodes: 30
    seeds: 1
    values: [3, 15]
    overrides:
      learning.exploration_states: 500
      learning.dqn.epsilon.steps: 200
  paper:                          # 5 seeds x 50 episodes at every point (Fig. 7 trains 600)
    episodes: 50
    seeds: 5
    overrides:
      learning.exploration_states: 500
      learning.dqn.epsilon.steps: 200
