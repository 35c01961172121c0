# System tests of the launcher (airs_launch): command line, strict launch
# files, failing and hanging nodes, Ctrl-C, a complete run on fake nodes
# (fake_node follows the node contract and misbehaves on request) and an
# end-to-end run of the real nodes (skipped until they are built).
# launch_test.py needs only the Python standard library.
if(NOT TARGET airs_launch)
  return()
endif()

add_executable(airs_fake_node fake_node.cpp)
target_link_libraries(airs_fake_node PRIVATE airs::dds airs::state yaml-cpp CLI11::CLI11)
airs_set_warnings(airs_fake_node)

find_program(AIRS_LAUNCH_TEST_PYTHON NAMES python3 PATHS /usr/bin /usr/local/bin NO_DEFAULT_PATH)
if(NOT AIRS_LAUNCH_TEST_PYTHON)
  find_package(Python3 COMPONENTS Interpreter)
  if(NOT Python3_Interpreter_FOUND)
    message(WARNING "No python3: the launcher system tests are not registered")
    return()
  endif()
  set(AIRS_LAUNCH_TEST_PYTHON ${Python3_EXECUTABLE})
endif()

# Each test gets its own DDS domain from the tests' allocator (airs_test_domain).
# airs_launch_test(CASE TIMEOUT_S)
macro(airs_launch_test case timeout)
  set(_name system.launch.${case})
  airs_test_domain(_domain ${_name})
  add_test(NAME ${_name}
           COMMAND ${AIRS_LAUNCH_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/launch_test.py ${case}
                   --launcher $<TARGET_FILE:airs_launch> --fake $<TARGET_FILE:airs_fake_node>
                   --source ${PROJECT_SOURCE_DIR} --build ${PROJECT_BINARY_DIR} --domain ${_domain})
  set_tests_properties(${_name} PROPERTIES LABELS system TIMEOUT ${timeout} SKIP_RETURN_CODE 77
                       ENVIRONMENT SKIP_DEFAULT_XML=1)
endmacro()

airs_launch_test(help 30)             # --help explains the launch file, the sequence and exit codes
airs_launch_test(bad_key 30)          # unknown launcher / node-entry keys and sections: exit 2, key named
airs_launch_test(dry_run_local 60)    # launch/local.yaml resolves (scenario_from, overrides) and env_node reads it
airs_launch_test(node_fails 90)       # /bin/false, a node exiting 4 after RUN_START: exit 1, named, log tail;
                                      # exits 2 and 3 (ENOSPC) are not restarted under restart: on-failure
airs_launch_test(failed_hangs 60)     # a node reporting 'failed' that never exits is killed kill_timeout_s later
airs_launch_test(fake_run 60)         # 2 actors on fake nodes: exit 0, run.yaml, RUN_STOP ends the peers
airs_launch_test(start_timeout 60)    # a node never ready: exit 1 naming it, bounded by start_timeout_s
airs_launch_test(stop_escalation 60)  # a node ignoring RUN_STOP and SIGTERM gets SIGKILL
airs_launch_test(sigint 60)           # SIGINT while running: exit 130 within seconds, no process left
airs_launch_test(sigint_real 60)      # the same with the real nodes of local.yaml (skipped until built)
airs_launch_test(e2e_local 120)       # the real nodes of local.yaml, one episode (skipped until built)
airs_launch_test(wait_for_readers 90)  # launcher.wait_for_readers: strict, in config.yaml, an unmet count fails the start
