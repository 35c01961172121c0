# Unit tests of the simulator core (airs::env_core): no DDS, a few seconds in
# all. One binary per topic; every test compares against an analytic value or
# an independent computation with a stated tolerance, and every random input
# comes from a fixed seed.

# Fallback for running a binary by hand without ctest's environment.
set(AIRS_UNIT_DEFS AIRS_SOURCE_DIR_DEFAULT="${PROJECT_SOURCE_DIR}")

airs_add_gtest(unit_geometry unit SOURCES test_geometry.cpp LIBS airs::env_core)
airs_add_gtest(unit_random unit SOURCES test_random.cpp LIBS airs::env_core)
airs_add_gtest(unit_link unit SOURCES test_link.cpp LIBS airs::env_core)
airs_add_gtest(unit_offload unit SOURCES test_offload.cpp LIBS airs::env_core)
airs_add_gtest(unit_scenario unit SOURCES test_scenario.cpp LIBS airs::env_core)
airs_add_gtest(unit_config unit SOURCES test_config.cpp LIBS airs::env_core yaml-cpp)
airs_add_gtest(unit_optimizer unit SOURCES test_optimizer.cpp LIBS airs::env_core)
airs_add_gtest(unit_ledger unit SOURCES test_ledger.cpp LIBS airs::learner_core)
airs_add_gtest(unit_weights_repair unit SOURCES test_weights_repair.cpp LIBS airs::learner_core)
# learn::Learner, the learner node's cores together, without a trainer (links
# airs_trainer; runs no LibTorch).
airs_add_gtest(unit_learner unit SOURCES test_learner.cpp LIBS airs::trainer spdlog::spdlog yaml-cpp)
# The lockstep version schedule with a policy lag, the agents' version cache,
# the learner's episode gate and learning.policy_lag's checks (no LibTorch).
airs_add_gtest(unit_schedule unit SOURCES test_schedule.cpp LIBS airs::learning yaml-cpp)
airs_add_gtest(unit_launch_file unit SOURCES test_launch_file.cpp LIBS airs::config)
# Run state on disk: CRC-32, writers on a full disk (a tmpfs, root only), the
# checkpoint manifest, the run's fingerprint, the resume checks, the lock.
if(TARGET airs_launch_core)
  find_package(ZLIB REQUIRED)  # the test's CRC reference (crc32_combine64)
  airs_add_gtest(unit_run_state unit SOURCES test_run_state.cpp
                 LIBS airs::state airs::launch_core airs::learner_core airs::env_core airs::dds yaml-cpp)
  airs_add_gtest(slow_crc32_4gib slow SOURCES test_crc32_4gib.cpp LIBS airs::state ZLIB::ZLIB)
endif()
# The binary archive of the state files (airs/state/archive.hpp).
airs_add_gtest(unit_archive unit SOURCES test_archive.cpp LIBS airs::state)
# The same, number by number, as on a big-endian host.
airs_add_gtest(unit_archive_bytewise unit SOURCES test_archive.cpp LIBS airs::state)
target_compile_definitions(unit_archive_bytewise PRIVATE AIRS_ARCHIVE_BYTEWISE)
# The sample validators (common/src/validate.cpp): every check, no DDS entity.
airs_add_gtest(unit_validate unit SOURCES test_validate.cpp LIBS airs::dds)
# The plain sample sizes that airs_dds checks against equal the simulator's.
airs_add_gtest(unit_sample_sizes unit SOURCES test_sample_sizes.cpp LIBS airs::env_core airs::dds)
# The safetensors container (common/src/safetensors.cpp): layout and every rejection.
airs_add_gtest(unit_safetensors unit SOURCES test_safetensors.cpp LIBS airs::tensors)
# Published policies (airs-policy/2, inference.cpp): round trips, refusals, the agents' label check.
airs_add_gtest(unit_policy_format unit SOURCES test_policy_format.cpp
               LIBS airs::learning airs::short_agent_core airs::long_agent_core yaml-cpp)
# The watchdog's record of writes in progress (runtime.hpp WriteWatch) and BlockingQueue.
airs_add_gtest(unit_write_watch unit SOURCES test_write_watch.cpp LIBS airs::dds)
airs_add_gtest(unit_stop_hang unit SOURCES test_stop_hang.cpp LIBS airs::dds)
# The telemetry bridge's bounded line reading (airs_telemetry_core).
if(TARGET airs_telemetry_core)
  airs_add_gtest(unit_telemetry unit SOURCES test_telemetry.cpp LIBS airs::telemetry_core)
endif()

foreach(t unit_geometry unit_random unit_link unit_offload unit_scenario unit_config unit_optimizer unit_launch_file unit_sample_sizes)
  target_compile_definitions(${t} PRIVATE ${AIRS_UNIT_DEFS})
endforeach()

# The launcher's shared-memory hygiene (tools/launch/src/shm.cpp): files only.
if(TARGET airs_launch_core)
  airs_add_gtest(unit_launch_shm unit SOURCES test_launch_shm.cpp LIBS airs::launch_core)
endif()

# The experiment sweep's core (plan expansion, skip and resume, statistics over
# seeds): no process is started.
if(TARGET airs_sweep_core)
  airs_add_gtest(unit_sweep unit SOURCES test_sweep.cpp LIBS airs::sweep_core airs::launch_core yaml-cpp)
  target_compile_definitions(unit_sweep PRIVATE ${AIRS_UNIT_DEFS})
  # The Slurm job array's batch script, run by bash with a stand-in launcher.
  airs_add_gtest(unit_sweep_slurm unit SOURCES test_sweep_slurm.cpp LIBS airs::sweep_core airs::launch_core yaml-cpp)
endif()

# The launcher's checks of every section before anything starts: no process is started.
if(TARGET airs_launch_core)
  airs_add_gtest(unit_launch_config unit SOURCES test_launch_config.cpp LIBS airs::launch_core yaml-cpp)
  target_compile_definitions(unit_launch_config PRIVATE ${AIRS_UNIT_DEFS})
endif()

# The Oracle's placement search (experiments/oracle): no process is started.
if(TARGET airs_oracle_core)
  airs_add_gtest(unit_oracle unit SOURCES test_oracle.cpp LIBS airs::oracle_core airs::env_core yaml-cpp)
  target_compile_definitions(unit_oracle PRIVATE ${AIRS_UNIT_DEFS})
endif()

# The calibration of the scenario to the paper's reported points
# (experiments/calibrate.hpp): no process is started.
if(TARGET airs_calibration)
  airs_add_gtest(unit_calibrate unit SOURCES test_calibrate.cpp LIBS airs::calibration airs::env_core yaml-cpp)
endif()
# The physics: section's parser (airs_physics and airs_launch): every key's check.
if(TARGET airs_physics_config)
  airs_add_gtest(unit_physics_config unit SOURCES test_physics_config.cpp LIBS airs::physics_config airs::config airs::env_core yaml-cpp)
  target_compile_definitions(unit_physics_config PRIVATE ${AIRS_UNIT_DEFS})
endif()
