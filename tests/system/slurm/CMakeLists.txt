# airs_sweep's Slurm executor against a real one-node Slurm that the test
# starts (munged, slurmctld, slurmd from Debian's packages, state in a
# temporary directory) and stops: the plan through the local and the Slurm
# executor with byte-identical metrics, a resume that skips everything, and a
# cancel (Ctrl-C -> scancel) half way followed by a resume. slurm_test.py
# needs only the Python standard library; it exits 77 (skipped) when not root
# or when the Slurm packages are missing. Four DDS domains: two for the Slurm
# tasks (at most two at a time), two for the local executor.
if(NOT TARGET airs_sweep OR NOT TARGET airs_launch OR NOT TARGET env_node OR NOT TARGET short_agent_node
   OR NOT TARGET long_agent_node OR NOT TARGET learner)
  return()
endif()
find_program(AIRS_SLURM_TEST_PYTHON NAMES python3 PATHS /usr/bin /usr/local/bin NO_DEFAULT_PATH)
if(NOT AIRS_SLURM_TEST_PYTHON)
  message(WARNING "No python3: system.sweep.slurm is not registered")
  return()
endif()
airs_test_domain(_domain system.sweep.slurm COUNT 4)
add_test(NAME system.sweep.slurm
         COMMAND ${AIRS_SLURM_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/slurm_test.py
                 --sweep $<TARGET_FILE:airs_sweep> --plan ${CMAKE_CURRENT_SOURCE_DIR}/plan.yaml
                 --workdir ${CMAKE_CURRENT_BINARY_DIR}/work --domain ${_domain})
set_tests_properties(system.sweep.slurm PROPERTIES LABELS system TIMEOUT 420 SKIP_RETURN_CODE 77
                     ENVIRONMENT SKIP_DEFAULT_XML=1 RUN_SERIAL TRUE)
