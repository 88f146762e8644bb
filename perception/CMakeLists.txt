# Scan input (PCD; depth PNGs through geometry/png.hpp), cropping, support plane and object
# segmentation, normals (PCL).
raygrasp_module(perception
  camera.cpp organize.cpp scan_io.cpp segmentation.cpp supervoxel_lccp.cpp synthetic_scan.cpp synthetic_scene.cpp voxel_budget.cpp)
target_link_libraries(raygrasp_perception PUBLIC raygrasp::geometry)
find_package(PCL 1.13 REQUIRED COMPONENTS common io features segmentation search kdtree filters sample_consensus)
find_package(yaml-cpp REQUIRED)
find_package(fcl 0.7 REQUIRED)  # mesh distance and collision of the synthetic scenes' placement
find_package(OpenCV REQUIRED COMPONENTS core imgproc calib3d)  # calibration files; undistorting depth images
target_include_directories(raygrasp_perception SYSTEM PRIVATE ${PCL_INCLUDE_DIRS} ${OpenCV_INCLUDE_DIRS})
target_compile_definitions(raygrasp_perception PRIVATE ${PCL_DEFINITIONS})
# Only the PCL libraries whose non-template code we call: the algorithms' templates are compiled
# from PCL's headers in segmentation.cpp (PCL_NO_PRECOMPILE). ${PCL_LIBRARIES} would also pull
# VTK, OpenNI and every precompiled PCL module into the binary's start-up; libpcl_segmentation
# alone adds ~1.8 s of start-up relocations, libpcl_io (VTK) ~0.05 s: PCD files are read in
# scan_io.cpp.
target_link_libraries(raygrasp_perception PRIVATE ${PCL_COMMON_LIBRARIES} ${PCL_SEARCH_LIBRARIES} ${PCL_KDTREE_LIBRARIES}
                      ${PCL_SAMPLE_CONSENSUS_LIBRARIES} lz4 yaml-cpp opencv_core opencv_imgproc opencv_calib3d fcl)
