# DDS-Security through the launcher (security: on): an authorised run equals an
# unsecured one; unauthenticated and unauthorised participants neither read nor
# write. Certificates are made at test time by scripts/security/make_certs.sh
# (needs openssl). security_test.py needs only the Python standard library.
if(NOT (TARGET airs_launch AND TARGET env_node AND TARGET learner AND TARGET short_agent_node AND TARGET long_agent_node))
  return()
endif()

add_executable(security_probe security_probe.cpp)
target_link_libraries(security_probe PRIVATE airs::dds CLI11::CLI11)
airs_set_warnings(security_probe)

find_program(AIRS_SECURITY_TEST_PYTHON NAMES python3 PATHS /usr/bin /usr/local/bin NO_DEFAULT_PATH)
find_program(AIRS_OPENSSL openssl)
if(NOT AIRS_SECURITY_TEST_PYTHON OR NOT AIRS_OPENSSL)
  message(WARNING "No python3 or openssl: the DDS-Security system tests are not registered")
  return()
endif()
foreach(_case authorised unauthenticated unauthorised)
  airs_test_domain(_domain system.security.${_case})
  add_test(NAME system.security.${_case}
           COMMAND ${AIRS_SECURITY_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/security_test.py ${_case}
                   --launch $<TARGET_FILE:airs_launch> --probe $<TARGET_FILE:security_probe>
                   --make-certs ${PROJECT_SOURCE_DIR}/scripts/security/make_certs.sh
                   --profiles ${PROJECT_SOURCE_DIR}/launch/dds_profiles.xml
                   --workdir ${CMAKE_CURRENT_BINARY_DIR}/${_case} --domain ${_domain})
  set_tests_properties(system.security.${_case} PROPERTIES LABELS system TIMEOUT 600
                       ENVIRONMENT SKIP_DEFAULT_XML=1 RUN_SERIAL TRUE)
endforeach()
