# Google Benchmark targets: bench_<name>.cpp -> build/bin/bench_<name>. Speed goals live here.
find_package(benchmark REQUIRED)
set(_benches
  bench_big_inputs bench_completion bench_hand bench_planner bench_quality bench_scan bench_segmentation)
foreach(_name ${_benches})
  add_executable(${_name} ${_name}.cpp)
  target_link_libraries(${_name} PRIVATE raygrasp::pipelines benchmark::benchmark)
  target_include_directories(${_name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)  # test-support headers
  target_compile_definitions(${_name} PRIVATE RAYGRASP_DATA_DIR="${PROJECT_SOURCE_DIR}/datasets"
                                               RAYGRASP_BIN="$<TARGET_FILE:raygrasp>")
  add_dependencies(${_name} raygrasp)  # bench_big_inputs runs the binary
endforeach()
