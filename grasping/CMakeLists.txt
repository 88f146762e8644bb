# Wrench-space quality, ray-cast candidates, filter hierarchy, planner. No PCL here.
raygrasp_module(grasping)
target_link_libraries(raygrasp_grasping PUBLIC raygrasp::geometry raygrasp::hand)
