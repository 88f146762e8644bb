# One GoogleTest executable per tests/<module>/<unit>_test.cpp (a tree mirroring the modules),
# linked against that module only, so a unit test builds without the modules above it.
# Tests find bundled data through RAYGRASP_DATA_DIR and the command-line binary through RAYGRASP_BIN.
find_package(GTest REQUIRED)
include(GoogleTest)
foreach(_module geometry hand grasping perception reconstruction pipelines)
  file(GLOB _tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${_module}/*_test.cpp)
  foreach(_t ${_tests})
    get_filename_component(_name ${_t} NAME_WE)
    add_executable(${_name} ${_t})
    # Tests may include their module's private headers (<module>/src) by name, as its sources do.
    target_include_directories(${_name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/${_module}/src)
    target_link_libraries(${_name} PRIVATE raygrasp::${_module} GTest::gtest GTest::gtest_main Threads::Threads)
    target_compile_definitions(${_name} PRIVATE
      RAYGRASP_DATA_DIR="${PROJECT_SOURCE_DIR}/datasets"
      RAYGRASP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    if(_module STREQUAL "pipelines")  # command-line tests run the real binary
      target_compile_definitions(${_name} PRIVATE RAYGRASP_BIN="$<TARGET_FILE:raygrasp>")
      add_dependencies(${_name} raygrasp)
      target_include_directories(${_name} PRIVATE ${PROJECT_SOURCE_DIR}/fuzz)  # the fuzz targets' corpus replay
    endif()
    gtest_discover_tests(${_name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900)
  endforeach()
endforeach()
