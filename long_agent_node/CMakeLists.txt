# long_agent_core: the AIRS placement policies (no DDS); long_agent_node: the thin node.
add_library(airs_long_agent_core src/long_policy.cpp src/learned_long_policy.cpp)
add_library(airs::long_agent_core ALIAS airs_long_agent_core)
target_include_directories(airs_long_agent_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(airs_long_agent_core PUBLIC airs::env_core airs::learning PRIVATE yaml-cpp)
airs_set_warnings(airs_long_agent_core)

add_executable(long_agent_node src/main.cpp)
target_link_libraries(long_agent_node PRIVATE airs::long_agent_core airs::dds yaml-cpp CLI11::CLI11)
airs_set_warnings(long_agent_node)
