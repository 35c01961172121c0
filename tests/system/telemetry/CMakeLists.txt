# airs_telemetry against a real learner: a generated telemetry file with good
# and bad rows of every kind, in both formats (telemetry_test.py).
if(TARGET airs_telemetry AND TARGET learner)
  foreach(_fmt csv jsonl)
    airs_test_domain(_domain system.telemetry.${_fmt})
    add_test(NAME system.telemetry.${_fmt}
             COMMAND ${AIRS_CHECK_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/telemetry_test.py ${_fmt}
                     --bridge $<TARGET_FILE:airs_telemetry> --learner $<TARGET_FILE:learner>
                     --profiles ${PROJECT_SOURCE_DIR}/launch/dds_profiles.xml
                     --workdir ${CMAKE_CURRENT_BINARY_DIR}/${_fmt} --domain ${_domain})
    set_tests_properties(system.telemetry.${_fmt} PROPERTIES LABELS system TIMEOUT 300 ENVIRONMENT SKIP_DEFAULT_XML=1)
  endforeach()
endif()
