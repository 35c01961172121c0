# A lockstep run over UDP only (no shared memory) with 10% of the UDP
# datagrams dropped equals a loss-free UDP run byte for byte (loss_test.py).
# The loss comes from udp_loss_shim, preloaded into every node.
add_library(airs_udp_loss_shim SHARED udp_loss_shim.cpp)
target_link_libraries(airs_udp_loss_shim PRIVATE fastrtps ${CMAKE_DL_LIBS})
airs_set_warnings(airs_udp_loss_shim)

if(TARGET airs_launch AND TARGET learner AND TARGET short_agent_node AND TARGET long_agent_node AND TARGET env_node)
  airs_test_domain(_domain system.loss.udp_10_percent)
  add_test(NAME system.loss.udp_10_percent
           COMMAND ${AIRS_CHECK_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/loss_test.py
                   --launch $<TARGET_FILE:airs_launch> --shim $<TARGET_FILE:airs_udp_loss_shim>
                   --profiles ${PROJECT_SOURCE_DIR}/launch/dds_profiles.xml
                   --workdir ${CMAKE_CURRENT_BINARY_DIR}/udp_10_percent --domain ${_domain} --percent 10)
  set_tests_properties(system.loss.udp_10_percent PROPERTIES LABELS system TIMEOUT 600 ENVIRONMENT SKIP_DEFAULT_XML=1)
endif()
