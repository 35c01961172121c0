# The service on two network namespaces joined by a veth pair (UDP, unicast
# discovery, no shared memory) against the same run on one host.
# netns_test.py needs only the Python standard library; it exits 77 (skipped)
# when not root or when `ip netns` is unavailable.
if(NOT (TARGET airs_launch AND TARGET env_node AND TARGET learner AND TARGET short_agent_node AND TARGET long_agent_node))
  return()
endif()
find_program(AIRS_NETNS_TEST_PYTHON NAMES python3 PATHS /usr/bin /usr/local/bin NO_DEFAULT_PATH)
if(NOT AIRS_NETNS_TEST_PYTHON)
  message(WARNING "No python3: system.netns.two_hosts is not registered")
  return()
endif()
# two_hosts_secure: the same with security: on in the two-host run.
foreach(_case two_hosts two_hosts_secure)
  set(_extra)
  if(_case STREQUAL "two_hosts_secure")
    set(_extra --security)
  endif()
  airs_test_domain(_domain system.netns.${_case})
  add_test(NAME system.netns.${_case}
           COMMAND ${AIRS_NETNS_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/netns_test.py
                   --launch $<TARGET_FILE:airs_launch> --build-dir ${PROJECT_BINARY_DIR}
                   --source-dir ${PROJECT_SOURCE_DIR} --workdir ${CMAKE_CURRENT_BINARY_DIR}/${_case}
                   --domain ${_domain} ${_extra})
  set_tests_properties(system.netns.${_case} PROPERTIES LABELS system TIMEOUT 600 SKIP_RETURN_CODE 77
                       ENVIRONMENT SKIP_DEFAULT_XML=1 RUN_SERIAL TRUE)
endforeach()
