# Partial meshes from segmented clouds, shape completion, scene occupancy (PCL; OctoMap via geometry/).
raygrasp_module(reconstruction
  alpha_wrap.cpp completion.cpp convex_model.cpp partial_mesh.cpp range_triangulation.cpp scene_occupancy.cpp
  surface_fit.cpp)
target_link_libraries(raygrasp_reconstruction PUBLIC raygrasp::geometry raygrasp::perception)
find_package(PCL 1.13 REQUIRED COMPONENTS common features surface search kdtree)
target_include_directories(raygrasp_reconstruction SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(raygrasp_reconstruction PRIVATE ${PCL_DEFINITIONS})
# Templates compiled from PCL's headers in partial_mesh.cpp (PCL_NO_PRECOMPILE): no libpcl_surface
# (which pulls VTK) nor libpcl_features at start-up.
target_link_libraries(raygrasp_reconstruction PRIVATE ${PCL_COMMON_LIBRARIES} ${PCL_SEARCH_LIBRARIES} ${PCL_KDTREE_LIBRARIES}
                      lz4)  # FLANN, compiled from its headers, decompresses with LZ4
find_package(TBB REQUIRED)  # scene_occupancy.cpp: the scan's rays in parallel
target_link_libraries(raygrasp_reconstruction PRIVATE TBB::tbb)
# alpha_wrap.cpp only: CGAL 3D Alpha Wrapping + Polygon Mesh Processing (header-only; GMP/MPFR for
# the exact predicates). GPL-3.0-or-later: see README "Licence".
find_package(CGAL 5.5 REQUIRED)
target_link_libraries(raygrasp_reconstruction PRIVATE CGAL::CGAL)
