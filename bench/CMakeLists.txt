add_executable(env_step_bench env_step_bench.cpp)
target_link_libraries(env_step_bench PRIVATE airs::env_core benchmark::benchmark)
target_compile_definitions(env_step_bench PRIVATE AIRS_LAUNCH_DIR="${PROJECT_SOURCE_DIR}/launch")
airs_set_warnings(env_step_bench)

add_executable(dds_ping dds_ping.cpp)
target_link_libraries(dds_ping PRIVATE airs::dds CLI11::CLI11)
airs_set_warnings(dds_ping)

# TD3 and DQN update times, reference vs flat, interleaved (scripts/bench_training.sh runs it).
add_executable(update_bench update_bench.cpp)
target_link_libraries(update_bench PRIVATE airs::rl airs::learning airs::env_core yaml-cpp)
airs_set_warnings(update_bench)
# One TD3 update and one exploring action at the paper's sizes (LibTorch).
if(TARGET airs_rl)
  add_executable(td3_update_bench td3_update_bench.cpp)
  target_link_libraries(td3_update_bench PRIVATE airs::rl benchmark::benchmark)
  airs_set_warnings(td3_update_bench)
endif()
