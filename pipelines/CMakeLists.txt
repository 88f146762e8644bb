# The `raygrasp` command line and end-to-end flows. Each subcommand lives in src/cmd_<name>.cpp.
set(_cmd_src
  cli_checks.cpp cmd_experiment.cpp cmd_experiment_rotation.cpp cmd_plan.cpp cmd_quality.cpp
  cmd_run.cpp cmd_scan.cpp cmd_synth.cpp dataset_run.cpp grasp_output.cpp image.cpp json_fast.cpp
  json_io.cpp manifest.cpp plan_flow.cpp plot.cpp render.cpp scan_flow.cpp)
list(TRANSFORM _cmd_src PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/src/)
add_library(raygrasp_pipelines STATIC ${_cmd_src})
add_library(raygrasp::pipelines ALIAS raygrasp_pipelines)
target_include_directories(raygrasp_pipelines PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                              PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
target_link_libraries(raygrasp_pipelines
  PUBLIC raygrasp::geometry raygrasp::hand raygrasp::grasping raygrasp::perception raygrasp::reconstruction
         nlohmann_json::nlohmann_json CLI11::CLI11 Threads::Threads)

add_executable(raygrasp src/main.cpp)
target_link_libraries(raygrasp PRIVATE raygrasp::pipelines)

# Pictures and plots (plot.cpp, render.cpp) and dataset manifests (manifest.cpp): PRIVATE.
find_package(OpenCV REQUIRED COMPONENTS core imgproc)  # drawing; PNG encoding is libpng (geometry/png.hpp)
find_package(yaml-cpp REQUIRED)
find_package(TBB REQUIRED)  # the scan flow plans the objects of a scene in parallel
target_include_directories(raygrasp_pipelines PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(raygrasp_pipelines PRIVATE ${OpenCV_LIBS} yaml-cpp)
find_package(TBB REQUIRED)  # `quality --threads` and the scan flow's objects in parallel
target_link_libraries(raygrasp_pipelines PRIVATE TBB::tbb)
