# Wrench-space quality, ray-cast candidates, filter hierarchy, planner. No PCL here.
raygrasp_module(grasping
  candidates.cpp grasp.cpp grasp_ranking.cpp hull_incremental.cpp hull_qhull.cpp
  linearized_quality.cpp planner.cpp planner_contact.cpp quality.cpp robust_contact.cpp
  task_wrench.cpp)
target_link_libraries(raygrasp_grasping PUBLIC raygrasp::geometry raygrasp::hand)
find_package(Qhull REQUIRED)  # evaluator hulls (reentrant libqhull_r)
target_link_libraries(raygrasp_grasping PRIVATE Qhull::qhull_r)
find_package(TBB REQUIRED)    # planner: candidates in parallel
target_link_libraries(raygrasp_grasping PRIVATE TBB::tbb)
