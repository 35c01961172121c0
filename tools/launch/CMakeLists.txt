# airs_launch: starts a node set from a launch YAML, releases it with
# RUN_START once every node is ready, shows progress, stops it and writes
# run.yaml. launch_core (config resolution, child processes, progress, the run
# report) has no DDS in it; the executable wires it to the heartbeat and
# run-control topics: main.cpp (the command line), launcher.cpp (set-up, DDS,
# the report), supervise.cpp (the supervisor), node_processes.cpp (the
# processes, their participant ids and shared memory).
add_library(airs_launch_core STATIC
  src/launch_config.cpp
  src/process.cpp
  src/progress.cpp
  src/resume.cpp
  src/run_report.cpp
  src/shm.cpp
)
add_library(airs::launch_core ALIAS airs_launch_core)
target_include_directories(airs_launch_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
# Every section is parsed by its node's own parser before anything starts:
# the parsers' cores (none of them DDS or LibTorch).
target_link_libraries(airs_launch_core PUBLIC airs::config airs::env_core airs::state yaml-cpp
  PRIVATE airs::short_agent_core airs::long_agent_core airs::learning airs::learner_core airs::physics_config)
airs_set_warnings(airs_launch_core)

add_executable(airs_launch src/main.cpp src/help.cpp src/launcher.cpp src/supervise.cpp src/node_processes.cpp)
target_link_libraries(airs_launch PRIVATE airs::launch_core airs::dds yaml-cpp spdlog::spdlog CLI11::CLI11)
airs_set_warnings(airs_launch)
