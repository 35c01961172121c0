# airs_protocol (header-only): the vocabulary every side of the wire shares,
# with no library behind it: the policies on airs/policy_weights and the
# lockstep version schedule (schedule.hpp), the samples' sizes as plain
# integers (sample_sizes.hpp).
add_library(airs_protocol INTERFACE)
add_library(airs::protocol ALIAS airs_protocol)
target_include_directories(airs_protocol INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(airs_protocol INTERFACE yaml-cpp)

# airs_config: the configuration library every program shares (ConfigError,
# the strict YamlReader, launch-file resolution with scenario_from chains,
# merge_yaml, the table of limits, launcher.wait_for_readers). yaml-cpp and Eigen's headers only.
add_library(airs_config src/yaml_reader.cpp src/launch_file.cpp src/reader_wait.cpp)
add_library(airs::config ALIAS airs_config)
target_include_directories(airs_config PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(airs_config PUBLIC yaml-cpp Eigen3::Eigen)
airs_set_warnings(airs_config)

# airs_state: run state on disk (CRC-32, whole-or-nothing writes, the run
# directory lock, the checkpoint manifest and the run's identity). No DDS.
find_package(ZLIB REQUIRED)
add_library(airs_state src/state_files.cpp src/state_manifest.cpp)
add_library(airs::state ALIAS airs_state)
target_include_directories(airs_state PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(airs_state PUBLIC yaml-cpp PRIVATE ZLIB::ZLIB)
airs_set_warnings(airs_state)

# airs_tensors: the safetensors container (a JSON header and raw
# little-endian tensors) for the policies the learner publishes. No DDS.
add_library(airs_tensors src/safetensors.cpp)
add_library(airs::tensors ALIAS airs_tensors)
target_include_directories(airs_tensors PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(airs_tensors PRIVATE nlohmann_json::nlohmann_json)
airs_set_warnings(airs_tensors)

# airs_dds: DDS plumbing and sample validation shared by every node and
# tool. It knows the samples' sizes as plain integers (airs::protocol), not
# the simulator: the tools that only carry samples link neither env_core nor
# Eigen.
add_library(airs_dds src/node.cpp src/runtime.cpp src/validate.cpp src/fastdds_security_race.cpp)
add_library(airs::dds ALIAS airs_dds)
target_include_directories(airs_dds PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(airs_dds PUBLIC airs::msgs airs::protocol fastrtps spdlog::spdlog CLI11::CLI11 Threads::Threads PRIVATE airs::state ZLIB::ZLIB ${CMAKE_DL_LIBS})
airs_set_warnings(airs_dds)
