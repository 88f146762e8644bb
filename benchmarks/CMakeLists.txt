# Google Benchmark targets: bench_<name>.cpp -> build/bin/bench_<name>. Speed goals live here.
find_package(benchmark REQUIRED)
file(GLOB _benches CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(_b ${_benches})
  get_filename_component(_name ${_b} NAME_WE)
  add_executable(${_name} ${_b})
  target_link_libraries(${_name} PRIVATE raygrasp::pipelines benchmark::benchmark)
  target_include_directories(${_name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)  # test-support headers
  target_compile_definitions(${_name} PRIVATE RAYGRASP_DATA_DIR="${PROJECT_SOURCE_DIR}/datasets"
                                               RAYGRASP_BIN="$<TARGET_FILE:raygrasp>")
  add_dependencies(${_name} raygrasp)  # bench_big_inputs runs the binary
endforeach()
