# airs_sweep: runs an experiment plan (schemes x sweep values x seeds) through
# airs_launch and aggregates the finished runs (mean and 95% CI over seeds)
# into CSVs and gnuplot PNGs. sweep_core (plan expansion, what is on disk,
# statistics, the Slurm batch script) starts no process and is what the unit
# tests link; the executable adds the executors (local processes, a Slurm job
# array) and gnuplot. It reuses the launcher's config checks
# and child-process helpers (airs::launch_core), so it needs the tools.
if(NOT TARGET airs_launch_core)
  return()
endif()

add_library(airs_sweep_core STATIC
  src/plan.cpp
  src/run_state.cpp
  src/aggregate.cpp
  src/slurm.cpp
)
add_library(airs::sweep_core ALIAS airs_sweep_core)
target_include_directories(airs_sweep_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(airs_sweep_core PUBLIC airs::config yaml-cpp PRIVATE airs::launch_core)
airs_set_warnings(airs_sweep_core)

add_executable(airs_sweep src/main.cpp src/session.cpp src/local_executor.cpp src/slurm_executor.cpp)
target_link_libraries(airs_sweep PRIVATE airs::sweep_core airs::launch_core yaml-cpp spdlog::spdlog CLI11::CLI11)
target_compile_definitions(airs_sweep PRIVATE AIRS_SWEEP_PLOTS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/plots")
airs_set_warnings(airs_sweep)
