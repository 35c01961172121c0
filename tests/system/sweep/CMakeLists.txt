# The learning report's statistical rules (experiments/report/rules.py) and
# the policy-lag study's table: no build targets needed.
find_program(AIRS_REPORT_TEST_PYTHON NAMES python3 PATHS /usr/bin /usr/local/bin NO_DEFAULT_PATH)
if(AIRS_REPORT_TEST_PYTHON)
  add_test(NAME report.rules COMMAND ${AIRS_REPORT_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/report_rules_test.py)
  set_tests_properties(report.rules PROPERTIES LABELS unit TIMEOUT 60)
  add_test(NAME report.lag_study COMMAND ${AIRS_REPORT_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/lag_study_test.py)
  set_tests_properties(report.lag_study PROPERTIES LABELS unit TIMEOUT 60)
endif()

# System test of airs_sweep: the miniature plan mini_plan.yaml end to end on
# the real nodes (run, aggregate, skip everything on a rerun, rerun one run
# whose run.yaml is gone, Ctrl-C). sweep_test.py needs only the Python
# standard library; four DDS domains (two runs at a time, twice).
if(NOT TARGET airs_sweep OR NOT TARGET airs_launch OR NOT TARGET env_node OR NOT TARGET short_agent_node
   OR NOT TARGET long_agent_node OR NOT TARGET learner)
  return()
endif()

find_program(AIRS_SWEEP_TEST_PYTHON NAMES python3 PATHS /usr/bin /usr/local/bin NO_DEFAULT_PATH)
if(NOT AIRS_SWEEP_TEST_PYTHON)
  message(WARNING "No python3: the sweep system test is not registered")
  return()
endif()

airs_test_domain(_domain system.sweep.mini COUNT 4)
add_test(NAME system.sweep.mini
         COMMAND ${AIRS_SWEEP_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/sweep_test.py
                 --sweep $<TARGET_FILE:airs_sweep> --plan ${CMAKE_CURRENT_SOURCE_DIR}/mini_plan.yaml
                 --workdir ${CMAKE_CURRENT_BINARY_DIR}/mini --domain ${_domain})
set_tests_properties(system.sweep.mini PROPERTIES LABELS system TIMEOUT 240
                     ENVIRONMENT SKIP_DEFAULT_XML=1 RUN_SERIAL TRUE)

# Every shipped plan (experiments/plans) expands for both profiles and every
# derived launch file passes the launcher's strict parser (a dry run: nothing
# runs, nothing is written).
foreach(_plan fig7 fig8 fig9 fig10)
  foreach(_profile quick paper)
    add_test(NAME system.sweep.plan_${_plan}_${_profile}
             COMMAND $<TARGET_FILE:airs_sweep> run ${PROJECT_SOURCE_DIR}/experiments/plans/${_plan}.yaml
                     --profile ${_profile} --out ${CMAKE_CURRENT_BINARY_DIR}/plans/${_plan}_${_profile} --dry-run)
    set_tests_properties(system.sweep.plan_${_plan}_${_profile} PROPERTIES LABELS system TIMEOUT 60)
  endforeach()
endforeach()
