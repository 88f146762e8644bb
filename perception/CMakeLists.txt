# Scan input (PCD, depth PNG), cropping, support plane and object segmentation, normals (PCL, OpenCV).
raygrasp_module(perception)
target_link_libraries(raygrasp_perception PUBLIC raygrasp::geometry)
