# The Oracle scheme's placement search (no DDS, no LibTorch).
add_library(airs_oracle_core STATIC oracle.cpp ../montecarlo.cpp)
add_library(airs::oracle_core ALIAS airs_oracle_core)
target_include_directories(airs_oracle_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(airs_oracle_core PUBLIC airs::env_core Threads::Threads)
airs_set_warnings(airs_oracle_core)

add_executable(airs_oracle oracle_main.cpp)
target_link_libraries(airs_oracle PRIVATE airs::oracle_core airs::env_core CLI11::CLI11)
airs_set_warnings(airs_oracle)
