# libFuzzer targets, one per reader: fuzz_<reader>.cpp -> <build>/bin/fuzz_<reader>.
# Built with clang and -DRAYGRASP_FUZZ=ON in the sanitized tree (see `make fuzz`); seed corpora in tests/fuzz_corpus/<reader>/.
file(GLOB _fuzzers CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cpp)
add_custom_target(fuzzers)  # `cmake --build B --target fuzzers` builds only these
foreach(_f ${_fuzzers})
  get_filename_component(_name ${_f} NAME_WE)
  add_executable(${_name} ${_f})
  target_include_directories(${_name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${_name} PRIVATE raygrasp::pipelines)
  target_link_options(${_name} PRIVATE -fsanitize=fuzzer)
  add_dependencies(fuzzers ${_name})
endforeach()
