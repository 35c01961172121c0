# short_agent_core: the fast agent's policies (no DDS); short_agent_node: the thin node.
add_library(airs_short_agent_core src/short_policy.cpp src/learned_short_policy.cpp)
add_library(airs::short_agent_core ALIAS airs_short_agent_core)
target_include_directories(airs_short_agent_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(airs_short_agent_core PUBLIC airs::env_core airs::learning PRIVATE yaml-cpp)
airs_set_warnings(airs_short_agent_core)

add_executable(short_agent_node src/main.cpp)
target_link_libraries(short_agent_node PRIVATE airs::short_agent_core airs::dds yaml-cpp CLI11::CLI11)
airs_set_warnings(short_agent_node)
