# airs_record and airs_replay: recordings of the contract's topics in SQLite
# (rosbag2's layout, CDR payloads; docs/recording.md).
#   airs_bag  the recording file: writer with batched commits, reader,
#             metadata.yaml (SQLite and yaml-cpp only, no DDS)
#   airs_ops  what the operations tools share: the topic table, dispatch on a
#             topic's type, payload (de)serialisation, options, participant
find_package(SQLite3 REQUIRED)

add_library(airs_bag STATIC src/bag.cpp)
add_library(airs::bag ALIAS airs_bag)
target_include_directories(airs_bag PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(airs_bag PUBLIC SQLite::SQLite3 PRIVATE yaml-cpp airs::state)
airs_set_warnings(airs_bag)

add_library(airs_ops STATIC src/topics.cpp)
add_library(airs::ops ALIAS airs_ops)
target_include_directories(airs_ops PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(airs_ops PUBLIC airs::dds airs::msgs CLI11::CLI11)
airs_set_warnings(airs_ops)

add_executable(airs_record src/record_main.cpp)
target_link_libraries(airs_record PRIVATE airs::bag airs::ops spdlog::spdlog)
airs_set_warnings(airs_record)

add_executable(airs_replay src/replay_main.cpp)
target_link_libraries(airs_replay PRIVATE airs::bag airs::ops spdlog::spdlog)
airs_set_warnings(airs_replay)
