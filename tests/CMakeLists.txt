# Test registration. Labels: unit (cores, no DDS, seconds), integration (DDS
# in one process), system (several processes), slow (minutes).
include(GoogleTest)

# airs_add_gtest(NAME LABEL SOURCES... LIBS ...)
function(airs_add_gtest name label)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main)
  airs_set_warnings(${name})
  gtest_discover_tests(${name}
    PROPERTIES LABELS ${label}
    ENVIRONMENT "AIRS_SOURCE_DIR=${PROJECT_SOURCE_DIR};AIRS_BINARY_DIR=${PROJECT_BINARY_DIR}"
    DISCOVERY_TIMEOUT 30)
endfunction()

add_subdirectory(unit)
add_subdirectory(system)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/learning/CMakeLists.txt)
  add_subdirectory(learning)
endif()
