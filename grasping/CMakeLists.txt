# Wrench-space quality, ray-cast candidates, filter hierarchy, planner. No PCL here.
raygrasp_module(grasping)
target_link_libraries(raygrasp_grasping PUBLIC raygrasp::geometry raygrasp::hand)
find_package(Qhull REQUIRED)  # evaluator hulls (reentrant libqhull_r)
target_link_libraries(raygrasp_grasping PRIVATE Qhull::qhull_r)
find_package(TBB REQUIRED)    # planner: candidates in parallel
target_link_libraries(raygrasp_grasping PRIVATE TBB::tbb)
