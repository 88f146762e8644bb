# libFuzzer targets, one per reader: fuzz_<reader>.cpp -> <build>/bin/fuzz_<reader>.
# Built with clang and -DRAYGRASP_FUZZ=ON in the sanitized tree (see `make fuzz`); seed corpora in tests/fuzz_corpus/<reader>/.
set(_fuzzers
  fuzz_grasp_json fuzz_hand fuzz_manifest fuzz_mesh fuzz_pcd)
add_custom_target(fuzzers)  # `cmake --build B --target fuzzers` builds only these
foreach(_name ${_fuzzers})
  add_executable(${_name} ${_name}.cpp)
  target_include_directories(${_name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${_name} PRIVATE raygrasp::pipelines)
  target_link_options(${_name} PRIVATE -fsanitize=fuzzer)
  add_dependencies(fuzzers ${_name})
endforeach()
