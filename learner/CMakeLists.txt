# learner_core: replay buffers, the sequence ledger and checkpoints (no DDS);
# learner: the node.
find_package(ZLIB REQUIRED)
add_library(airs_learner_core src/replay.cpp)
add_library(airs::learner_core ALIAS airs_learner_core)
target_include_directories(airs_learner_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(airs_learner_core PRIVATE ZLIB::ZLIB)
airs_set_warnings(airs_learner_core)

add_executable(learner src/main.cpp)
target_link_libraries(learner PRIVATE airs::learner_core airs::env_core airs::dds yaml-cpp CLI11::CLI11)
airs_set_warnings(learner)

# airs_rl: TD3/DDPG, DQN, VAE and TD3-VAE on LibTorch (no DDS, no env). Its
# header rl.hpp is LibTorch-free; src/rl.cpp is the only LibTorch TU.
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
add_library(airs_rl src/rl.cpp)
add_library(airs::rl ALIAS airs_rl)
target_include_directories(airs_rl PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(airs_rl PUBLIC ${TORCH_LIBRARIES} PRIVATE ZLIB::ZLIB)
airs_set_warnings(airs_rl)
