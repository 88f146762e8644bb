# Plain geometric data (meshes, point clouds), mesh file IO, ray casting, scene occupancy,
# atomic file output, PNG IO.
raygrasp_module(geometry)
find_package(assimp REQUIRED)   # mesh_io.cpp: OBJ / PLY / STL / OFF
find_package(embree 3 REQUIRED) # raycast.cpp: BVH ray casting
find_package(PNG REQUIRED)      # png.cpp: pictures and depth images (see png.hpp for why not imgcodecs)
find_package(CGAL REQUIRED)     # mesh_repair.cpp: polygon-soup repair and orientation (GPL-3.0-or-later)
find_package(octomap REQUIRED)  # occupancy.cpp: scene occupancy (OcTree)
target_include_directories(raygrasp_geometry SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS})
target_link_libraries(raygrasp_geometry PRIVATE assimp::assimp embree PNG::PNG CGAL::CGAL ${OCTOMAP_LIBRARIES})
