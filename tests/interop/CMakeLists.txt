# Interoperability with another DDS vendor: airs_cyclone_peer, an outside
# reader and writer built on Eclipse Cyclone DDS from the C types its idlc
# generates from idl/airs_mec.idl, joins a lockstep run of the Fast DDS nodes
# (interop_test.py). Skipped, with a message, when Cyclone DDS is not installed
# (Debian: cyclonedds-dev and cyclonedds-tools; scripts/install_deps.sh
# installs them).
find_package(CycloneDDS CONFIG QUIET)
find_program(AIRS_IDLC idlc)
if(NOT CycloneDDS_FOUND OR NOT AIRS_IDLC)
  message(STATUS "Cyclone DDS (cyclonedds-dev, cyclonedds-tools) not found: airs_cyclone_peer and system.interop.cyclone are skipped")
  return()
endif()
enable_language(C)
find_package(ZLIB REQUIRED)
find_package(Python3 COMPONENTS Interpreter)

idlc_generate(TARGET airs_mec_cyclone FILES ${PROJECT_SOURCE_DIR}/idl/airs_mec.idl WARNINGS no-implicit-extensibility)
add_executable(airs_cyclone_peer cyclone_peer.c)
set_target_properties(airs_cyclone_peer PROPERTIES C_STANDARD 11 C_STANDARD_REQUIRED ON)
airs_set_warnings(airs_cyclone_peer)
target_link_libraries(airs_cyclone_peer PRIVATE airs_mec_cyclone CycloneDDS::ddsc ZLIB::ZLIB m)

if(TARGET airs_launch AND TARGET learner AND TARGET short_agent_node AND TARGET long_agent_node AND Python3_Interpreter_FOUND)
  airs_test_domain(_domain system.interop.cyclone)
  add_test(NAME system.interop.cyclone
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/interop_test.py
                   --launch $<TARGET_FILE:airs_launch> --peer $<TARGET_FILE:airs_cyclone_peer>
                   --profiles ${PROJECT_SOURCE_DIR}/launch/dds_profiles.xml
                   --cyclone-config ${CMAKE_CURRENT_SOURCE_DIR}/cyclonedds_loopback.xml
                   --workdir ${CMAKE_CURRENT_BINARY_DIR}/interop --domain ${_domain})
  set_tests_properties(system.interop.cyclone PROPERTIES LABELS system TIMEOUT 240
                       ENVIRONMENT SKIP_DEFAULT_XML=1 RUN_SERIAL TRUE)
endif()
