add_executable(env_step_bench env_step_bench.cpp)
target_link_libraries(env_step_bench PRIVATE airs::env_core benchmark::benchmark)
airs_set_warnings(env_step_bench)
