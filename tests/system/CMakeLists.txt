# System tests: env_node's step dump (schema airs-mec-step/1) recomputed
# independently from DESIGN.md §1 by check_dump.py (numpy), for several seeds,
# AIRS phase modes, AIRS positions, offloading ratios and steps, plus a test
# that the checker rejects corrupted dumps.

# A rogue participant that injects malformed samples (used by the service tests).
add_executable(rogue_publisher rogue_publisher.cpp)
target_link_libraries(rogue_publisher PRIVATE airs::dds CLI11::CLI11)
airs_set_warnings(rogue_publisher)

# The launcher's own tests (standard-library Python only).
add_subdirectory(launch)
add_subdirectory(sweep)   # airs_sweep: a miniature plan end to end
add_subdirectory(slurm)   # airs_sweep --executor slurm on a one-node Slurm (root only)
add_subdirectory(record)  # airs_record, airs_replay, airs_monitor against the real nodes
add_subdirectory(netns)     # two network namespaces over UDP (root only)
add_subdirectory(security)  # DDS-Security: authorised, unauthenticated, unauthorised

# The checker needs numpy.  The first python3 on PATH may lack it (a pyenv
# shim, a venv), so try FindPython's interpreter and then the system one, and
# keep the first that imports numpy.  Override with -DAIRS_CHECK_PYTHON=...
find_package(Python3 COMPONENTS Interpreter)
if(NOT AIRS_CHECK_PYTHON)
  set(_airs_py_candidates)
  if(Python3_Interpreter_FOUND)
    list(APPEND _airs_py_candidates "${Python3_EXECUTABLE}")
  endif()
  find_program(AIRS_SYSTEM_PYTHON3 NAMES python3 PATHS /usr/bin /usr/local/bin NO_DEFAULT_PATH)
  if(AIRS_SYSTEM_PYTHON3)
    list(APPEND _airs_py_candidates "${AIRS_SYSTEM_PYTHON3}")
  endif()
  foreach(_py IN LISTS _airs_py_candidates)
    execute_process(COMMAND "${_py}" -c "import numpy"
                    RESULT_VARIABLE _airs_np_rc OUTPUT_QUIET ERROR_QUIET)
    if(_airs_np_rc EQUAL 0)
      set(AIRS_CHECK_PYTHON "${_py}" CACHE FILEPATH "Python 3 with numpy for the system tests")
      break()
    endif()
  endforeach()
endif()
if(NOT AIRS_CHECK_PYTHON)
  message(WARNING "No Python 3 with numpy found: the step-dump system tests are not registered")
  return()
endif()
message(STATUS "System tests use ${AIRS_CHECK_PYTHON}")

set(_check ${CMAKE_CURRENT_SOURCE_DIR}/check_dump.py)
set(_cfg ${PROJECT_SOURCE_DIR}/launch/paper.yaml)

# airs_dump_test(NAME CONFIG [CHECKER_OPTIONS...] -- DUMP_ARGS...)
function(airs_dump_test name config)
  set(_opts)
  set(_args ${ARGN})
  list(FIND _args "--" _sep)
  if(_sep GREATER_EQUAL 0)
    list(SUBLIST _args 0 ${_sep} _opts)
    math(EXPR _start "${_sep} + 1")
    list(SUBLIST _args ${_start} -1 _args)
  endif()
  add_test(NAME system.dump.${name}
           COMMAND ${AIRS_CHECK_PYTHON} ${_check} ${_opts}
                   --run $<TARGET_FILE:env_node> dump --config ${config} --indent -1 ${_args})
  set_tests_properties(system.dump.${name} PROPERTIES LABELS system TIMEOUT 30)
endfunction()

# Default (optimised) AIRS phases and per-UE optimal ratios: the checker also
# verifies optimality of the ratios on a 1e-4 grid.
airs_dump_test(seed7_optimized   ${_cfg} -- --seed 7 --theta optimized)
airs_dump_test(seed11_optimized  ${_cfg} -- --seed 11 --theta optimized)
airs_dump_test(seed1_default     ${_cfg} -- --seed 1)
airs_dump_test(seed2_theta_zero  ${_cfg} -- --seed 2 --theta zero)
airs_dump_test(seed3_theta_random ${_cfg} -- --seed 3 --theta random)
# AIRS elsewhere on the grid (a corner and an interior point).
airs_dump_test(seed4_airs_corner ${_cfg} -- --seed 4 --airs -250,-160,400 --theta optimized)
airs_dump_test(seed5_airs_inner  ${_cfg} -- --seed 5 --airs 100,-50,300 --theta random)
# Fixed offloading ratios.
airs_dump_test(seed6_ratio0      ${_cfg} -- --seed 6 --ratio 0)
airs_dump_test(seed6_ratio05     ${_cfg} -- --seed 6 --ratio 0.5 --theta zero)
airs_dump_test(seed6_ratio1      ${_cfg} -- --seed 6 --ratio 1 --theta optimized)
# Later short intervals (other long interval / episode positions).
airs_dump_test(seed8_step13      ${_cfg} -- --seed 8 --step 13)
airs_dump_test(seed9_step257     ${_cfg} -- --seed 9 --step 257 --theta random --airs 0,340,250)

# The checker must reject corrupted copies of a real dump (one SINR * 1.01,
# a 1e-6 rad LoS phase, a 1e-6 relative W entry, a sub-optimal ratio with
# consistent results, ...), and pass the uncorrupted one.
airs_dump_test(selftest_corrupt  ${_cfg} --selftest-corrupt -- --seed 7 --theta optimized)

# The other attackers of DESIGN §1.1 (active jammer, none): the same scenario
# with only attacker.kind changed, written into the build tree.
file(READ ${_cfg} _paper)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${_cfg})
foreach(_kind active none)
  string(REGEX REPLACE "(\n[ ]+kind:[ ]*)dirs" "\\1${_kind}" _variant "${_paper}")
  if(_variant STREQUAL _paper)
    message(WARNING "launch/paper.yaml has no 'kind: dirs' line: system.dump.attacker_${_kind} not registered")
    continue()
  endif()
  set(_vcfg ${CMAKE_CURRENT_BINARY_DIR}/paper_attacker_${_kind}.yaml)
  file(WRITE ${_vcfg} "${_variant}")
  airs_dump_test(attacker_${_kind} ${_vcfg} -- --seed 7 --theta optimized)
  airs_dump_test(attacker_${_kind}_selftest ${_vcfg} --selftest-corrupt -- --seed 12 --theta random)
endforeach()

# A blocked variant (extra loss on the UE-side links), where the AIRS matters.
string(REPLACE "extra_loss_db: {US: 0, UD: 0," "extra_loss_db: {US: 20, UD: 20," _blocked "${_paper}")
if(NOT _blocked STREQUAL _paper)
  set(_bcfg ${CMAKE_CURRENT_BINARY_DIR}/paper_blocked.yaml)
  file(WRITE ${_bcfg} "${_blocked}")
  airs_dump_test(blocked20 ${_bcfg} -- --seed 5 --theta optimized)
endif()

# The physics figures end to end at a small number of realisations: CSVs,
# PNGs and report fragments must appear and be well-formed.
add_test(NAME system.physics_smoke
         COMMAND ${AIRS_CHECK_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/physics_smoke.py
                 $<TARGET_FILE:airs_physics> ${_cfg} ${CMAKE_CURRENT_BINARY_DIR}/physics_smoke)
set_tests_properties(system.physics_smoke PROPERTIES LABELS system TIMEOUT 300)
# The same on the calibrated scenario (scenario_from paper.yaml plus fitted
# keys): the AIRS must lift the SINR there as in the paper's Fig. 5.
add_test(NAME system.physics_smoke_calibrated
         COMMAND ${AIRS_CHECK_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/physics_smoke.py
                 $<TARGET_FILE:airs_physics> ${PROJECT_SOURCE_DIR}/launch/paper_calibrated.yaml
                 ${CMAKE_CURRENT_BINARY_DIR}/physics_smoke_calibrated calibrated)
set_tests_properties(system.physics_smoke_calibrated PROPERTIES LABELS system TIMEOUT 300)

# The DDS service end to end through the launcher.
if(TARGET airs_launch AND TARGET learner AND TARGET short_agent_node AND TARGET long_agent_node AND TARGET airs_inproc)
  foreach(_case lockstep_determinism async_actors rogue inproc_equivalence)
    airs_test_domain(_domain system.service.${_case})
    add_test(NAME system.service.${_case}
             COMMAND ${AIRS_CHECK_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/service_test.py ${_case}
                     --launch $<TARGET_FILE:airs_launch> --rogue $<TARGET_FILE:rogue_publisher>
                     --inproc $<TARGET_FILE:airs_inproc>
                     --profiles ${PROJECT_SOURCE_DIR}/launch/dds_profiles.xml
                     --workdir ${CMAKE_CURRENT_BINARY_DIR}/service_${_case} --domain ${_domain})
    set_tests_properties(system.service.${_case} PROPERTIES LABELS system TIMEOUT 400
                         ENVIRONMENT SKIP_DEFAULT_XML=1 RUN_SERIAL TRUE)
  endforeach()
endif()

# Learning through the DDS nodes: lockstep determinism and the version
# schedule, resume from a checkpoint, learning on a reduced scenario, and the
# resumes that must be refused.
if(TARGET airs_launch AND TARGET learner AND TARGET short_agent_node AND TARGET long_agent_node)
  foreach(_case determinism slow_pretrain lag publish resume learns refuse)
    airs_test_domain(_domain system.learning.${_case})
    add_test(NAME system.learning.${_case}
             COMMAND ${AIRS_CHECK_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/learning_test.py ${_case}
                     --launch $<TARGET_FILE:airs_launch>
                     --profiles ${PROJECT_SOURCE_DIR}/launch/dds_profiles.xml
                     --workdir ${CMAKE_CURRENT_BINARY_DIR}/learning_${_case} --domain ${_domain})
    set_tests_properties(system.learning.${_case} PROPERTIES LABELS "system;learning" TIMEOUT 900
                         ENVIRONMENT SKIP_DEFAULT_XML=1 RUN_SERIAL TRUE)
  endforeach()
  # The determinism case again with learning.update_impl: manual.
  airs_test_domain(_domain system.learning.determinism_manual)
  add_test(NAME system.learning.determinism_manual
           COMMAND ${AIRS_CHECK_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/learning_test.py determinism --update-impl manual
                   --launch $<TARGET_FILE:airs_launch>
                   --profiles ${PROJECT_SOURCE_DIR}/launch/dds_profiles.xml
                   --workdir ${CMAKE_CURRENT_BINARY_DIR}/learning_determinism_manual --domain ${_domain})
  set_tests_properties(system.learning.determinism_manual PROPERTIES LABELS "system;learning" TIMEOUT 900
                       ENVIRONMENT SKIP_DEFAULT_XML=1 RUN_SERIAL TRUE)
  # And over the opt-in shared-memory profile (the default is UDP loopback).
  airs_test_domain(_domain system.learning.determinism_shm)
  add_test(NAME system.learning.determinism_shm
           COMMAND ${AIRS_CHECK_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/learning_test.py determinism
                   --participant-profile airs_participant_shm
                   --launch $<TARGET_FILE:airs_launch>
                   --profiles ${PROJECT_SOURCE_DIR}/launch/dds_profiles.xml
                   --workdir ${CMAKE_CURRENT_BINARY_DIR}/learning_determinism_shm --domain ${_domain})
  set_tests_properties(system.learning.determinism_shm PROPERTIES LABELS "system;learning" TIMEOUT 900
                       ENVIRONMENT SKIP_DEFAULT_XML=1 RUN_SERIAL TRUE)
  # Wrongly labelled and malformed weights on airs/policy_weights from a rogue
  # participant: the agents refuse them, keep the learner's, the run goes on.
  airs_test_domain(_domain system.learning.bad_weights)
  add_test(NAME system.learning.bad_weights
           COMMAND ${AIRS_CHECK_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/learning_test.py bad_weights
                   --rogue $<TARGET_FILE:rogue_publisher>
                   --launch $<TARGET_FILE:airs_launch>
                   --profiles ${PROJECT_SOURCE_DIR}/launch/dds_profiles.xml
                   --workdir ${CMAKE_CURRENT_BINARY_DIR}/learning_bad_weights --domain ${_domain})
  set_tests_properties(system.learning.bad_weights PROPERTIES LABELS "system;learning" TIMEOUT 300
                       ENVIRONMENT SKIP_DEFAULT_XML=1 RUN_SERIAL TRUE)

  # Crash recovery: kill -9 each node in turn during a lockstep training run
  # (restart: on-failure); the run completes byte-identical to an
  # uninterrupted one, each transition counted once.
  foreach(_node env_node short_agent_node long_agent_node learner)
    airs_test_domain(_domain system.faults.kill_${_node})
    add_test(NAME system.faults.kill_${_node}
             COMMAND ${AIRS_CHECK_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/faults/faults_test.py ${_node}
                     --launch $<TARGET_FILE:airs_launch>
                     --profiles ${PROJECT_SOURCE_DIR}/launch/dds_profiles.xml
                     --workdir ${CMAKE_CURRENT_BINARY_DIR}/faults_${_node} --domain ${_domain})
    set_tests_properties(system.faults.kill_${_node} PROPERTIES LABELS "system;faults" TIMEOUT 900
                         ENVIRONMENT SKIP_DEFAULT_XML=1 RUN_SERIAL TRUE)
  endforeach()
  # The learner killed with learning.policy_lag 1: the full restart publishes
  # the version before the newest again, from the checkpoint.
  airs_test_domain(_domain system.faults.kill_learner_lag1)
  add_test(NAME system.faults.kill_learner_lag1
           COMMAND ${AIRS_CHECK_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/faults/faults_test.py learner --policy-lag 1
                   --launch $<TARGET_FILE:airs_launch>
                   --profiles ${PROJECT_SOURCE_DIR}/launch/dds_profiles.xml
                   --workdir ${CMAKE_CURRENT_BINARY_DIR}/faults_learner_lag1 --domain ${_domain})
  set_tests_properties(system.faults.kill_learner_lag1 PROPERTIES LABELS "system;faults" TIMEOUT 900
                       ENVIRONMENT SKIP_DEFAULT_XML=1 RUN_SERIAL TRUE)
  # The two agents killed 20 times each over two lockstep training runs, at
  # random moments: every run completes byte-identical, nothing left in /dev/shm.
  airs_test_domain(_domain system.faults.agent_kills)
  add_test(NAME system.faults.agent_kills
           COMMAND ${AIRS_CHECK_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/faults/agent_kills_test.py
                   --launch $<TARGET_FILE:airs_launch>
                   --profiles ${PROJECT_SOURCE_DIR}/launch/dds_profiles.xml
                   --workdir ${CMAKE_CURRENT_BINARY_DIR}/faults_agent_kills --domain ${_domain})
  set_tests_properties(system.faults.agent_kills PROPERTIES LABELS "system;faults" TIMEOUT 900
                       ENVIRONMENT SKIP_DEFAULT_XML=1 RUN_SERIAL TRUE)
  # A restarted node that hangs before its first heartbeat is killed by the
  # launcher after restart_heartbeat_timeout_s and started again: an agent restarted
  # alone, and an agent in the full restart after env_node died.
  foreach(_case "long_agent_node;long_agent_node;restart_hangs" "env_node;long_agent_node;full_restart_hangs")
    list(GET _case 0 _killed)
    list(GET _case 1 _hung)
    list(GET _case 2 _name)
    airs_test_domain(_domain system.faults.${_name})
    add_test(NAME system.faults.${_name}
             COMMAND ${AIRS_CHECK_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/faults/faults_test.py ${_killed} --hang-on-restart ${_hung}
                     --launch $<TARGET_FILE:airs_launch>
                     --profiles ${PROJECT_SOURCE_DIR}/launch/dds_profiles.xml
                     --workdir ${CMAKE_CURRENT_BINARY_DIR}/faults_${_name} --domain ${_domain})
    set_tests_properties(system.faults.${_name} PROPERTIES LABELS "system;faults" TIMEOUT 900
                         ENVIRONMENT SKIP_DEFAULT_XML=1 RUN_SERIAL TRUE)
  endforeach()
endif()

# Measured AP telemetry through airs_telemetry into a learner (no env_node),
# and lockstep runs over UDP with packet loss against loss-free runs.
add_subdirectory(telemetry)
add_subdirectory(loss)
