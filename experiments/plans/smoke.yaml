# A small plan to try airs_sweep on the non-learned policies: three schemes
# over the AIRS size N_A, on the paper's scenario (launch/paper.yaml through
# launch/local.yaml).
#
#   build/experiments/sweep/airs_sweep run experiments/plans/smoke.yaml --profile quick --out runs/sweep_smoke
#   build/experiments/sweep/airs_sweep aggregate runs/sweep_smoke --out results/sweep_smoke
#
# A scheme is only overrides of the launch file's node sections (any key path
# of launch/local.yaml, scenario included); add a learned scheme by naming its
# policies here once the nodes know them. Format: experiments/sweep/README.md.
base: ../../launch/local.yaml
episodes: 5
seeds: 3                          # seeds 1, 2, 3 (scenario.seed: UE placement, fading, DIRS, random policies)

sweep:
  key: scenario.sizes.airs_elements
  name: N_A
  values: [16, 64, 128]

schemes:
  - name: model_based             # coherent AIRS phases, optimal ratios; AIRS low above the UEs
    overrides:
      short_agent_node.policy: model_based
      long_agent_node.policy: model_based
  - name: fixed                   # zero phases, half of every task offloaded; AIRS at its initial position
    overrides:
      short_agent_node.policy: fixed
      short_agent_node.fixed_ratio: 0.5
      long_agent_node.policy: fixed
  - name: random                  # random phases and ratios; a random grid point per long interval
    overrides:
      short_agent_node.policy: random
      long_agent_node.policy: random

profiles:
  quick:                          # about half a minute on two cores
    episodes: 3
    seeds: 2
    values: [16, 64]
  paper:                          # Fig. 8's range of N_A, 600 episodes as in Fig. 7
    episodes: 600
    seeds: 5
    values: [16, 64, 128, 200]
