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
