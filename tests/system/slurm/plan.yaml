# The Slurm system test's plan: the sweep test's miniature (two non-learned
# schemes, two AIRS sizes, two seeds, three episodes of a tiny scenario: K = 2,
# M = 4, N_D = 16, I = 2, J = 3), so the eight runs take seconds.
base: ../../../launch/local.yaml
episodes: 3
seeds: [1, 2]
overrides:
  scenario.sizes: {ues: 2, ap_antennas: 4, dirs_elements: 16}
  scenario.clock: {short_per_long: 3, long_per_episode: 2}
  learner.checkpoint_every_episodes: 0
sweep:
  key: scenario.sizes.airs_elements
  name: N_A
  values: [4, 8]
schemes:
  - name: random
    overrides:
      short_agent_node.policy: random
      long_agent_node.policy: random
  - name: model_based
    overrides:
      short_agent_node.policy: model_based
      long_agent_node.policy: fixed
profiles:
  cancel:                          # the four runs of seed 1 (the same launch files), for the cancel and resume
    seeds: [1]
