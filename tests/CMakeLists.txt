# One GoogleTest executable per tests/<module>/<unit>_test.cpp (a tree mirroring the modules),
# linked against that module only, so a unit test builds without the modules above it.
# Tests find bundled data through RAYGRASP_DATA_DIR and the command-line binary through RAYGRASP_BIN.
find_package(GTest REQUIRED)
include(GoogleTest)
set(_tests_geometry
  atomic_file_test hull2d_test mesh_repair_test mesh_test occupancy_test png_test raycast_test)
set(_tests_hand
  collision_test finger_closing_test hand_model_test hand_pose_test kinematics_test)
set(_tests_grasping
  candidates_test grasp_ranking_test hull_incremental_test planner_test quality_test
  robust_contact_test task_wrench_test)
set(_tests_perception
  camera_test organize_test scan_io_test segmentation_test synthetic_scan_test)
set(_tests_reconstruction
  alpha_wrap_test completion_test partial_mesh_test scene_occupancy_test surface_fit_test)
set(_tests_pipelines
  dataset_run_test determinism_test experiment_rotation_test fuzz_corpus_test grasp_output_test
  hostile_inputs_test json_io_test manifest_test osd_scene_test plan_cli_test plot_test quality_cli_test
  render_test resources_test run_chaos_test run_cli_test scan_cli_test scan_flow_test synth_test write_faults_test)
foreach(_module geometry hand grasping perception reconstruction pipelines)
  foreach(_name ${_tests_${_module}})
    add_executable(${_name} ${CMAKE_CURRENT_SOURCE_DIR}/${_module}/${_name}.cpp)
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

# Sources are listed explicitly (no file(GLOB)): this test names any .cpp the lists miss.
add_test(NAME Build.EverySourceIsListed COMMAND ${PROJECT_SOURCE_DIR}/scripts/check_sources_listed.sh ${PROJECT_SOURCE_DIR})
# Every C++ file is in its .clang-format form: this test names any file that is not.
add_test(NAME Build.EverySourceIsFormatted COMMAND ${PROJECT_SOURCE_DIR}/scripts/check_format.sh ${PROJECT_SOURCE_DIR})
