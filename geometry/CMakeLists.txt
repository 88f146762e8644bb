# Plain geometric data (meshes, point clouds), mesh file IO, ray casting, atomic file output.
raygrasp_module(geometry)
