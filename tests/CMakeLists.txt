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

# DDS domains of the tests: one allocator for every test that talks DDS, so
# that `ctest -j N` cannot cross-talk. airs_test_domain(VAR NAME [COUNT n])
# sets VAR to the first of n consecutive domains that no other test has; the
# allocation is made at configure time in registration order and listed in
# <build>/tests/dds_domains.txt. Domains start at 100 (0, Fast DDS's default,
# and the low ids stay free for hand-started runs) and end at 232, the
# largest id whose RTPS ports fit in 16 bits.
set(AIRS_TEST_DOMAIN_FIRST 100)
set(AIRS_TEST_DOMAIN_LAST 232)
set_property(GLOBAL PROPERTY AIRS_TEST_DOMAIN_NEXT ${AIRS_TEST_DOMAIN_FIRST})
set_property(GLOBAL PROPERTY AIRS_TEST_DOMAIN_TABLE "")
function(airs_test_domain var name)
  cmake_parse_arguments(ARG "" "COUNT" "" ${ARGN})
  if(NOT ARG_COUNT)
    set(ARG_COUNT 1)
  endif()
  get_property(_first GLOBAL PROPERTY AIRS_TEST_DOMAIN_NEXT)
  get_property(_table GLOBAL PROPERTY AIRS_TEST_DOMAIN_TABLE)
  if("${_table}" MATCHES "(^|\n)${name} ")
    message(FATAL_ERROR "airs_test_domain: ${name} already has a DDS domain")
  endif()
  math(EXPR _last "${_first} + ${ARG_COUNT} - 1")
  if(_last GREATER AIRS_TEST_DOMAIN_LAST)
    message(FATAL_ERROR "airs_test_domain: no DDS domain left for ${name} (${AIRS_TEST_DOMAIN_FIRST}..${AIRS_TEST_DOMAIN_LAST} taken)")
  endif()
  math(EXPR _next "${_last} + 1")
  set_property(GLOBAL PROPERTY AIRS_TEST_DOMAIN_NEXT ${_next})
  if(ARG_COUNT EQUAL 1)
    set_property(GLOBAL APPEND_STRING PROPERTY AIRS_TEST_DOMAIN_TABLE "${name} ${_first}\n")
  else()
    set_property(GLOBAL APPEND_STRING PROPERTY AIRS_TEST_DOMAIN_TABLE "${name} ${_first}-${_last}\n")
  endif()
  set(${var} ${_first} PARENT_SCOPE)
endfunction()

add_subdirectory(unit)
add_subdirectory(system)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/learning/CMakeLists.txt)
  add_subdirectory(learning)
endif()
add_subdirectory(interop)  # another DDS vendor (Cyclone DDS) on the topics; skipped without it

get_property(_airs_domain_table GLOBAL PROPERTY AIRS_TEST_DOMAIN_TABLE)
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/dds_domains.txt "# test DDS domain(s), from airs_test_domain (tests/CMakeLists.txt)\n${_airs_domain_table}")
