# One GoogleTest executable per <unit>_test.cpp. Tests find bundled data through RAYGRASP_DATA_DIR
# and the command-line binary through RAYGRASP_BIN.
find_package(GTest REQUIRED)
include(GoogleTest)
file(GLOB _tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
foreach(_t ${_tests})
  get_filename_component(_name ${_t} NAME_WE)
  add_executable(${_name} ${_t})
  target_link_libraries(${_name} PRIVATE raygrasp::pipelines GTest::gtest GTest::gtest_main)
  target_compile_definitions(${_name} PRIVATE
    RAYGRASP_DATA_DIR="${PROJECT_SOURCE_DIR}/datasets"
    RAYGRASP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    RAYGRASP_BIN="$<TARGET_FILE:raygrasp>")
  add_dependencies(${_name} raygrasp)
  gtest_discover_tests(${_name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endforeach()
