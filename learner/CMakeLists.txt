# learner_core: the intake (sequence ledgers, episode counts, content
# digests), checkpoints (framing, when, the pair with its manifest, resume),
# the repair of lost weights and the learner: section (no DDS, no LibTorch); learner: the node, which
# wires DDS to it and to airs_trainer.
add_library(airs_learner_core src/ledger.cpp src/checkpoint.cpp src/learner_config.cpp src/weights_repair.cpp)
add_library(airs::learner_core ALIAS airs_learner_core)
target_include_directories(airs_learner_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(airs_learner_core PUBLIC airs::state airs::config airs::protocol yaml-cpp)
airs_set_warnings(airs_learner_core)

add_executable(learner src/main.cpp)
target_link_libraries(learner PRIVATE airs::learner_core airs::trainer airs::env_core airs::dds yaml-cpp CLI11::CLI11)
airs_set_warnings(learner)

# airs_rl: TD3/DDPG, DQN, VAE and TD3-VAE on LibTorch (no DDS, no env). Its
# header rl.hpp is LibTorch-free; src/rl_common.cpp (shared helpers, MLP),
# src/rl_td3.cpp and src/rl_dqn.cpp (DQN, VAE, TD3-VAE) are its LibTorch TUs
# (src/td3_manual.cpp, src/dqn_manual.cpp and src/vae_manual.cpp, the
# hand-written TD3, DQN and VAE updates, are Eigen only).
# LibTorch's imported targets are made global so that every directory that
# links airs::rl (tests, nodes) resolves them without its own find_package.
get_directory_property(_airs_imported_before IMPORTED_TARGETS)
find_package(Torch REQUIRED)
get_directory_property(_airs_imported_after IMPORTED_TARGETS)
foreach(_t IN LISTS _airs_imported_after)
  if(NOT _t IN_LIST _airs_imported_before)
    set_target_properties(${_t} PROPERTIES IMPORTED_GLOBAL TRUE)
  endif()
endforeach()
add_library(airs_rl src/rl_common.cpp src/rl_td3.cpp src/rl_dqn.cpp src/td3_manual.cpp src/dqn_manual.cpp src/vae_manual.cpp
            src/heap.cpp)
# Lets GCC turn the activations' per-entry selects into vector blends
# (floating-point operations are assumed not to trap; no value changes).
set_source_files_properties(src/td3_manual.cpp src/dqn_manual.cpp src/vae_manual.cpp PROPERTIES COMPILE_OPTIONS -fno-trapping-math)
add_library(airs::rl ALIAS airs_rl)
target_include_directories(airs_rl PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(airs_rl PUBLIC ${TORCH_LIBRARIES} airs::learning PRIVATE airs::state)
airs_set_warnings(airs_rl)

# airs_learning (no LibTorch): the learning: section, the networks' features
# and LibTorch-free inference from published weights, for the learned agents.
add_library(airs_learning src/learning.cpp src/inference.cpp)
add_library(airs::learning ALIAS airs_learning)
target_include_directories(airs_learning PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(airs_learning PUBLIC airs::env_core airs::protocol airs::tensors PRIVATE yaml-cpp)
airs_set_warnings(airs_learning)

# airs_trainer: the learner's training core (transitions, VAE pre-training,
# updates, weights to publish, its checkpoint) on airs_rl, and learn::Learner,
# the learner node's cores together (learner.hpp).
add_library(airs_trainer src/trainer.cpp src/trainer_checkpoint.cpp src/trainer_node.cpp src/learner.cpp)
add_library(airs::trainer ALIAS airs_trainer)
target_link_libraries(airs_trainer PUBLIC airs::rl airs::learning airs::learner_core PRIVATE airs::state spdlog::spdlog)
airs_set_warnings(airs_trainer)
