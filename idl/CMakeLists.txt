# The DDS contract: airs_mec.idl compiled by fastddsgen at build time into
# one library (types, CDR serialisation and TopicDataTypes) that nodes link.
find_program(FASTDDSGEN fastddsgen REQUIRED)
set(_gen ${CMAKE_CURRENT_BINARY_DIR}/gen/airs/msg)
file(MAKE_DIRECTORY ${_gen})
set(_outputs ${_gen}/airs_mec.h ${_gen}/airs_mec.cxx ${_gen}/airs_mecPubSubTypes.h ${_gen}/airs_mecPubSubTypes.cxx)
add_custom_command(
  OUTPUT ${_outputs}
  COMMAND ${FASTDDSGEN} -replace -d ${_gen} ${CMAKE_CURRENT_SOURCE_DIR}/airs_mec.idl
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/airs_mec.idl
  COMMENT "fastddsgen airs_mec.idl"
  VERBATIM)
add_library(airs_msgs ${_outputs})
add_library(airs::msgs ALIAS airs_msgs)
target_include_directories(airs_msgs PUBLIC ${CMAKE_CURRENT_BINARY_DIR}/gen ${_gen})
target_link_libraries(airs_msgs PUBLIC fastcdr fastrtps)
# Generated code: no project warnings.
target_compile_options(airs_msgs PRIVATE -w)
