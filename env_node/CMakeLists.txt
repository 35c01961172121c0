# env_config: the scenario: section (ScenarioConfig, parse_scenario,
# load_scenario_file, sample_sizes) without the simulator, for the programs
# that only need a run's sizes from its launch file (airs_telemetry).
add_library(airs_env_config src/config.cpp)
add_library(airs::env_config ALIAS airs_env_config)
target_include_directories(airs_env_config PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(airs_env_config PUBLIC airs::config airs::protocol Eigen3::Eigen PRIVATE yaml-cpp)
airs_set_warnings(airs_env_config)

# env_core: the jammed-channel simulator (Eigen only, no DDS, no LibTorch).
add_library(airs_env_core
  src/dump.cpp
  src/geometry.cpp
  src/link.cpp
  src/metrics.cpp
  src/offload.cpp
  src/optimizer.cpp
  src/random.cpp
  src/node_config.cpp
  src/scenario.cpp
)
add_library(airs::env_core ALIAS airs_env_core)
target_include_directories(airs_env_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(airs_env_core
  PUBLIC airs::env_config airs::config Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE yaml-cpp airs::state)
airs_set_warnings(airs_env_core)
# errno-free sqrt lets the Gaussian kernel vectorise; nothing here reads errno.
target_compile_options(airs_env_core PRIVATE -fno-math-errno -fopenmp-simd)

add_executable(env_node src/main.cpp src/serve.cpp)
target_link_libraries(env_node PRIVATE airs::env_core airs::dds airs::learning yaml-cpp spdlog::spdlog CLI11::CLI11)
airs_set_warnings(env_node)
