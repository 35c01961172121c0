cmake_minimum_required(VERSION 3.22)
project(airs_mec VERSION 0.1.0 LANGUAGES CXX)

# AIRS-aided secure computation offloading against DISCO jamming:
# a jammed-channel simulator, agents and a learner as DDS nodes.

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(AIRS_AVX2 "Vectorise for x86-64-v3 (AVX2 + FMA)" ON)
option(AIRS_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(AIRS_BUILD_TESTS "Build the test suite" ON)
option(AIRS_BUILD_BENCH "Build the Google Benchmark targets" ON)
option(AIRS_BUILD_FUZZ "Build the libFuzzer targets in fuzz/ (clang only; scripts/fuzz.sh)" OFF)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(AirsWarnings)

if(AIRS_AVX2 AND CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  # AVX2 rather than -march=native: GCC 12 floods Eigen's AVX-512 kernels
  # with false uninitialised-variable warnings, and v3 runs on any recent x86.
  add_compile_options(-march=x86-64-v3)
endif()
if(AIRS_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(spdlog REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)
find_package(fastcdr REQUIRED)
find_package(fastrtps REQUIRED)

add_subdirectory(idl)
add_subdirectory(env_node)
add_subdirectory(common)
option(AIRS_BUILD_TOOLS "Build the launcher and the operations tools" ON)
set(_airs_dirs short_agent_node long_agent_node learner)
if(AIRS_BUILD_TOOLS)
  list(APPEND _airs_dirs tools/launch tools/record tools/monitor tools/telemetry)
endif()
foreach(_node IN LISTS _airs_dirs)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${_node}/CMakeLists.txt)
    add_subdirectory(${_node})
  endif()
endforeach()
add_subdirectory(experiments)

if(AIRS_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()

if(AIRS_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()

if(AIRS_BUILD_FUZZ AND CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  add_subdirectory(fuzz)
endif()
