# Where the learned schemes lose against the Oracle in the calibrated
# scenario: each factor (placement, phases, ratios) learned or model-based
# in turn. scripts/diagnose_calibrated.sh runs it on launch/paper_calibrated.yaml
# (a calibrated copy of local.yaml) with the Oracle's position filled in, and
# writes results/calibrated/diagnosis.md.
#
#   bash scripts/diagnose_calibrated.sh [quick|paper]
#
# Schemes (each spells out every key any scheme changes, as airs_sweep needs):
#   MB-start          model-based short policy (coherent phases, ratios from the last rate), AIRS at its start
#   MB-oracle         the same at the Oracle's position: fig7's Oracle scheme
#   TD3-oracle        TD3 phases and ratios (the paper's short agent) at the Oracle's position
#   TD3ratios-oracle  coherent phases, TD3 ratios only, at the Oracle's position
#   TD3offset-oracle  TD3 phases as offsets from the coherent ones (learning.phase_reference), started at 0
#   TD3offsetpen-oracle  the same with phase_offset_penalty 1 pulling the offsets to 0 (10: TD3offsetpen10-oracle)
#   DDADSO            the paper's scheme: DQN placement, TD3 phases and ratios
#   DDADSO-ratios     DQN placement, coherent phases, TD3 ratios
#   DDADSO-offsetpen  DQN placement, TD3 offsets with the penalty
#   DDADSO-offsetpen-branching  the same with the branching DQN head (learning.dqn.action_space)
#   DDADSO-ratios-branching     DDADSO-ratios with the branching DQN head
# (the schemes without learning.dqn.action_space keep local.yaml's grid: the
# paper's flat DQN, one output per position)
base: ../../launch/local.yaml
episodes: 200
seeds: 2

schemes:
  - name: MB-start
    overrides:
      short_agent_node.policy: model_based
      short_agent_node.phases: random
      long_agent_node.policy: fixed
      scenario.airs.initial_position_m: [0, 190, 100]
      learning.learn_phases: true
      learning.phase_reference: none
      learning.td3.phase_start_bias: 0.0
      learning.td3.phase_offset_penalty: 0.0
  - name: MB-oracle
    overrides:
      short_agent_node.policy: model_based
      short_agent_node.phases: random
      long_agent_node.policy: fixed
      scenario.airs.initial_position_m: [0, 190, 100]   # ORACLE_POSITION
      learning.learn_phases: true
      learning.phase_reference: none
      learning.td3.phase_start_bias: 0.0
      learning.td3.phase_offset_penalty: 0.0
  - name: TD3-oracle
    overrides:
      short_agent_node.policy: learned
      short_agent_node.phases: random
      long_agent_node.policy: fixed
      scenario.airs.initial_position_m: [0, 190, 100]   # ORACLE_POSITION
      learning.learn_phases: true
      learning.phase_reference: none
      learning.td3.phase_start_bias: 0.0
      learning.td3.phase_offset_penalty: 0.0
  - name: TD3ratios-oracle
    overrides:
      short_agent_node.policy: learned
      short_agent_node.phases: coherent
      long_agent_node.policy: fixed
      scenario.airs.initial_position_m: [0, 190, 100]   # ORACLE_POSITION
      learning.learn_phases: false
      learning.phase_reference: none
      learning.td3.phase_start_bias: 0.0
      learning.td3.phase_offset_penalty: 0.0
  - name: TD3offset-oracle
    overrides:
      short_agent_node.policy: learned
      short_agent_node.phases: random
      long_agent_node.policy: fixed
      scenario.airs.initial_position_m: [0, 190, 100]   # ORACLE_POSITION
      learning.learn_phases: true
      learning.phase_reference: coherent
      learning.td3.phase_start_bias: 3.0
      learning.td3.phase_offset_penalty: 0.0
  - name: TD3offsetpen-oracle
    overrides:
      short_agent_node.policy: learned
      short_agent_node.phases: random
      long_agent_node.policy: fixed
      scenario.airs.initial_position_m: [0, 190, 100]   # ORACLE_POSITION
      learning.learn_phases: true
      learning.phase_reference: coherent
      learning.td3.phase_start_bias: 3.0
      learning.td3.phase_offset_penalty: 1.0
  - name: TD3offsetpen10-oracle
    overrides:
      short_agent_node.policy: learned
      short_agent_node.phases: random
      long_agent_node.policy: fixed
      scenario.airs.initial_position_m: [0, 190, 100]   # ORACLE_POSITION
      learning.learn_phases: true
      learning.phase_reference: coherent
      learning.td3.phase_start_bias: 3.0
      learning.td3.phase_offset_penalty: 10.0
  - name: DDADSO
    overrides:
      short_agent_node.policy: learned
      short_agent_node.phases: random
      long_agent_node.policy: learned
      scenario.airs.initial_position_m: [0, 190, 100]
      learning.learn_phases: true
      learning.phase_reference: none
      learning.td3.phase_start_bias: 0.0
      learning.td3.phase_offset_penalty: 0.0
  - name: DDADSO-ratios
    overrides:
      short_agent_node.policy: learned
      short_agent_node.phases: coherent
      long_agent_node.policy: learned
      scenario.airs.initial_position_m: [0, 190, 100]
      learning.learn_phases: false
      learning.phase_reference: none
      learning.td3.phase_start_bias: 0.0
      learning.td3.phase_offset_penalty: 0.0
  - name: DDADSO-offsetpen
    overrides:
      short_agent_node.policy: learned
      short_agent_node.phases: random
      long_agent_node.policy: learned
      scenario.airs.initial_position_m: [0, 190, 100]
      learning.learn_phases: true
      learning.phase_reference: coherent
      learning.td3.phase_start_bias: 3.0
      learning.td3.phase_offset_penalty: 1.0
  - name: DDADSO-offsetpen-branching
    overrides:
      short_agent_node.policy: learned
      short_agent_node.phases: random
      long_agent_node.policy: learned
      scenario.airs.initial_position_m: [0, 190, 100]
      learning.learn_phases: true
      learning.phase_reference: coherent
      learning.td3.phase_start_bias: 3.0
      learning.td3.phase_offset_penalty: 1.0
      learning.dqn.action_space: branching
  - name: DDADSO-ratios-branching
    overrides:
      short_agent_node.policy: learned
      short_agent_node.phases: coherent
      long_agent_node.policy: learned
      scenario.airs.initial_position_m: [0, 190, 100]
      learning.learn_phases: false
      learning.phase_reference: none
      learning.td3.phase_start_bias: 0.0
      learning.td3.phase_offset_penalty: 0.0
      learning.dqn.action_space: branching

profiles:
  quick:                          # 2 seeds x 200 episodes, about 40 min on two cores
    episodes: 200
    seeds: 2
  paper:                          # Fig. 7's length
    episodes: 600
    seeds: 5
