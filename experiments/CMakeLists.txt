# Experiments that need no learning: the physics figures (Figs. 4-6).
# The physics: section's parser, which airs_launch checks before start too.
add_library(airs_physics_config STATIC physics_config.cpp)
add_library(airs::physics_config ALIAS airs_physics_config)
target_include_directories(airs_physics_config PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(airs_physics_config PUBLIC airs::env_core airs::config yaml-cpp)
airs_set_warnings(airs_physics_config)

# The calibration of the scenario to the paper's reported points (airs_physics calibrate).
add_library(airs_calibration STATIC calibrate.cpp)
add_library(airs::calibration ALIAS airs_calibration)
target_include_directories(airs_calibration PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(airs_calibration PUBLIC airs::physics_config airs::env_core yaml-cpp Threads::Threads)
airs_set_warnings(airs_calibration)

add_executable(airs_physics physics_main.cpp montecarlo.cpp)
target_link_libraries(airs_physics PRIVATE airs::calibration airs::env_core yaml-cpp CLI11::CLI11 Threads::Threads)
target_compile_definitions(airs_physics PRIVATE AIRS_PLOTS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/plots")
airs_set_warnings(airs_physics)

# The lockstep loop in one process: reference for the DDS service (equality and speed).
if(TARGET airs_short_agent_core AND TARGET airs_long_agent_core)
  add_executable(airs_inproc inproc_main.cpp)
  target_link_libraries(airs_inproc PRIVATE airs::short_agent_core airs::long_agent_core airs::env_core yaml-cpp CLI11::CLI11)
  airs_set_warnings(airs_inproc)
endif()

add_subdirectory(sweep)
add_subdirectory(oracle)
