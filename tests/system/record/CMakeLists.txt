# System tests of the recorder, the replayer and the monitor against the real
# nodes of launch/local.yaml, through the launcher (record_test.py: Python
# standard library and its sqlite3 module only). Each case has its own DDS
# domain; they run serially, like the service tests, on a small machine.
# The recording file on its own (no DDS): a unit test.
if(TARGET airs_bag)
  find_package(SQLite3 REQUIRED)
  airs_add_gtest(airs_bag_test unit SOURCES bag_test.cpp LIBS airs::bag SQLite::SQLite3)
endif()

set(_airs_record_targets airs_record airs_replay airs_monitor airs_launch env_node short_agent_node long_agent_node learner)
foreach(_t IN LISTS _airs_record_targets)
  if(NOT TARGET ${_t})
    message(STATUS "No target ${_t}: the recorder system tests are not registered")
    return()
  endif()
endforeach()

find_program(AIRS_RECORD_TEST_PYTHON NAMES python3 PATHS /usr/bin /usr/local/bin NO_DEFAULT_PATH)
if(NOT AIRS_RECORD_TEST_PYTHON)
  find_package(Python3 COMPONENTS Interpreter)
  if(NOT Python3_Interpreter_FOUND)
    message(WARNING "No python3: the recorder system tests are not registered")
    return()
  endif()
  set(AIRS_RECORD_TEST_PYTHON ${Python3_EXECUTABLE})
endif()

foreach(_case lockstep_counts sigkill replay_learner monitor)
  airs_test_domain(_domain system.record.${_case})
  add_test(NAME system.record.${_case}
           COMMAND ${AIRS_RECORD_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/record_test.py ${_case}
                   --launch $<TARGET_FILE:airs_launch> --record $<TARGET_FILE:airs_record>
                   --replay $<TARGET_FILE:airs_replay> --monitor $<TARGET_FILE:airs_monitor>
                   --learner $<TARGET_FILE:learner> --source ${PROJECT_SOURCE_DIR}
                   --workdir ${CMAKE_CURRENT_BINARY_DIR}/${_case} --domain ${_domain})
  set_tests_properties(system.record.${_case} PROPERTIES LABELS system TIMEOUT 300
                       ENVIRONMENT SKIP_DEFAULT_XML=1 RUN_SERIAL TRUE)
endforeach()
