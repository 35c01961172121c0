# libFuzzer targets (clang only; -DAIRS_BUILD_FUZZ=ON). scripts/fuzz.sh builds
# them in build-fuzz/ with the whole tree instrumented and runs each from its
# seed corpus (corpus/<target>/); docs/fuzzing.md has the last counts.
#
#   fuzz_<type>          a contract type decoded from CDR, then its validator
#                        (ShortState ... Heartbeat, sample_fuzz.cpp)
#   fuzz_dense_net       the airs-policy/2 weights parser (safetensors)
#   fuzz_telemetry_row   the telemetry row parser and long-interval tracker
#   airs_fuzz_seeds      writes the seed corpus (valid samples, a network, rows)
find_package(ZLIB REQUIRED)
set(_airs_fuzz_sanitizers -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)

# The validators, compiled here so that they carry the fuzzer's coverage
# instrumentation even when the rest of the tree does not.
add_library(airs_fuzz_validate STATIC ${PROJECT_SOURCE_DIR}/common/src/validate.cpp)
target_include_directories(airs_fuzz_validate PUBLIC ${PROJECT_SOURCE_DIR}/common/include ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(airs_fuzz_validate PUBLIC airs::msgs airs::protocol spdlog::spdlog PRIVATE airs::state ZLIB::ZLIB)
target_compile_options(airs_fuzz_validate PRIVATE -fsanitize=fuzzer-no-link ${_airs_fuzz_sanitizers})

function(airs_fuzz_target name)
  add_executable(fuzz_${name} ${ARGN})
  target_compile_options(fuzz_${name} PRIVATE -fsanitize=fuzzer ${_airs_fuzz_sanitizers})
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer ${_airs_fuzz_sanitizers})
  airs_set_warnings(fuzz_${name})
  add_dependencies(airs_fuzz_all fuzz_${name})
endfunction()

add_custom_target(airs_fuzz_all)
set(_airs_fuzz_types ShortState short_state ShortAction short_action StepOutcome step_outcome LongState long_state
    LongAction long_action LongOutcome long_outcome PolicyWeights policy_weights RunControl run_control Heartbeat heartbeat)
while(_airs_fuzz_types)
  list(POP_FRONT _airs_fuzz_types _type _name)
  airs_fuzz_target(${_name} sample_fuzz.cpp)
  target_compile_definitions(fuzz_${_name} PRIVATE AIRS_FUZZ_TYPE=${_type})
  target_link_libraries(fuzz_${_name} PRIVATE airs_fuzz_validate)
endwhile()

airs_fuzz_target(dense_net dense_net_fuzz.cpp)
target_link_libraries(fuzz_dense_net PRIVATE airs::learning)

airs_fuzz_target(telemetry_row telemetry_row_fuzz.cpp)
target_link_libraries(fuzz_telemetry_row PRIVATE airs::telemetry_core)

add_executable(airs_fuzz_seeds seeds.cpp)
target_compile_options(airs_fuzz_seeds PRIVATE ${_airs_fuzz_sanitizers})
target_link_options(airs_fuzz_seeds PRIVATE ${_airs_fuzz_sanitizers})
target_link_libraries(airs_fuzz_seeds PRIVATE airs_fuzz_validate airs::learning)
airs_set_warnings(airs_fuzz_seeds)
add_dependencies(airs_fuzz_all airs_fuzz_seeds)
