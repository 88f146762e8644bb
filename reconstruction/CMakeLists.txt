# Partial meshes from segmented clouds, shape completion, scene occupancy (PCL, OctoMap).
raygrasp_module(reconstruction)
target_link_libraries(raygrasp_reconstruction PUBLIC raygrasp::geometry raygrasp::perception raygrasp::hand)
