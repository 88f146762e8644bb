# Partial meshes from segmented clouds, shape completion, scene occupancy (PCL, OctoMap via hand/).
raygrasp_module(reconstruction)
target_link_libraries(raygrasp_reconstruction PUBLIC raygrasp::geometry raygrasp::perception raygrasp::hand)
find_package(PCL 1.13 REQUIRED COMPONENTS common features surface search kdtree)
target_include_directories(raygrasp_reconstruction SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(raygrasp_reconstruction PRIVATE ${PCL_DEFINITIONS})
target_link_libraries(raygrasp_reconstruction PRIVATE ${PCL_LIBRARIES})
