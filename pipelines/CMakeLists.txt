# The `raygrasp` command line and end-to-end flows. Each subcommand lives in src/cmd_<name>.cpp.
file(GLOB _cmd_src CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
list(REMOVE_ITEM _cmd_src ${CMAKE_CURRENT_SOURCE_DIR}/src/main.cpp)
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
target_include_directories(raygrasp_pipelines PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(raygrasp_pipelines PRIVATE ${OpenCV_LIBS} yaml-cpp)
find_package(TBB REQUIRED)  # `quality --threads`: several grasps of a JSON Lines file in flight
target_link_libraries(raygrasp_pipelines PRIVATE TBB::tbb)
