# Plain geometric data (meshes, point clouds, 2-D and 3-D hulls), mesh file IO, ray casting, scene
# occupancy, atomic file output, PNG IO.
raygrasp_module(geometry
  atomic_file.cpp convex_hull.cpp hull2d.cpp mesh.cpp mesh_header_check.cpp mesh_io.cpp mesh_repair.cpp occupancy.cpp png.cpp
  primitives.cpp random.cpp raycast.cpp)
find_package(assimp REQUIRED)   # mesh_io.cpp: OBJ / PLY / STL / OFF
find_package(embree 3 REQUIRED) # raycast.cpp: BVH ray casting
find_package(PNG REQUIRED)      # png.cpp: pictures and depth images (see png.hpp for why not imgcodecs)
find_package(octomap REQUIRED)  # occupancy.cpp: scene occupancy (OcTree)
find_package(Qhull REQUIRED)    # convex_hull.cpp: 3-D hulls, Qhull's triangulations (reentrant libqhull_r)
target_include_directories(raygrasp_geometry SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS})
target_link_libraries(raygrasp_geometry PRIVATE assimp::assimp embree PNG::PNG Qhull::qhull_r ${OCTOMAP_LIBRARIES})
# mesh_repair.cpp: CGAL's polygon-soup repair and orientation (Polygon Mesh Processing,
# GPL-3.0-or-later; header-only, exact predicates through GMP/MPFR). CGAL's compile flag
# (-frounding-math, for its interval arithmetic) goes on that file only, so the other sources
# compile as before.
find_package(CGAL REQUIRED)
set_source_files_properties(src/mesh_repair.cpp PROPERTIES COMPILE_OPTIONS "-frounding-math")
target_link_libraries(raygrasp_geometry PRIVATE gmp mpfr)
