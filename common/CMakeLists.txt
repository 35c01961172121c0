# airs_dds: DDS plumbing and sample validation shared by every node.
find_package(ZLIB REQUIRED)
add_library(airs_dds src/node.cpp src/runtime.cpp src/validate.cpp src/fastdds_security_race.cpp)
add_library(airs::dds ALIAS airs_dds)
target_include_directories(airs_dds PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(airs_dds PUBLIC airs::msgs airs::env_core fastrtps spdlog::spdlog CLI11::CLI11 Threads::Threads PRIVATE ZLIB::ZLIB ${CMAKE_DL_LIBS})
airs_set_warnings(airs_dds)
