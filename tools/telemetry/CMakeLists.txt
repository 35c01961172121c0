# airs_telemetry: measured AP telemetry (CSV or JSON lines, docs/telemetry.md)
# published as the contract's states and outcomes, in place of env_node.
#   airs_telemetry_core  the row parser and the long-interval tracker (no DDS,
#                        no I/O; unit tests and fuzzers link it)
#   airs_telemetry       the bridge
add_library(airs_telemetry_core src/telemetry.cpp)
add_library(airs::telemetry_core ALIAS airs_telemetry_core)
target_include_directories(airs_telemetry_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(airs_telemetry_core PRIVATE nlohmann_json::nlohmann_json)
airs_set_warnings(airs_telemetry_core)

add_executable(airs_telemetry src/main.cpp)
target_link_libraries(airs_telemetry PRIVATE airs::telemetry_core airs::dds airs::state airs::env_config CLI11::CLI11 spdlog::spdlog)
airs_set_warnings(airs_telemetry)
