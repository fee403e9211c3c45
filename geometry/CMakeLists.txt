# evovox::geometry: surfaces of voxel layouts, printable exports (STL, 3MF), ParaView files,
# pictures, printer slice stacks, and voxelised envelopes from meshes. CGAL, lib3mf, Cairo and
# libpng stay inside this module.
find_package(CGAL 5.0 REQUIRED)
find_package(PkgConfig REQUIRED)
# lib3MF.pc asks to link libzip and zlib as well, which only a static lib3mf needs; the shared
# library brings its own, so link it directly and spare users the extra -dev packages.
find_path(LIB3MF_INCLUDE_DIR Model/COM/NMR_DLLInterfaces.h PATH_SUFFIXES lib3mf REQUIRED)
find_library(LIB3MF_LIBRARY NAMES 3MF REQUIRED)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
find_package(PNG REQUIRED)

add_library(evovox_geometry
  layout_export.cpp
  mesh_io.cpp
  picture.cpp
  png_rows.cpp
  printer_slices.cpp
  surface_check.cpp
  three_mf.cpp
  voxel_surface.cpp
  voxelize.cpp
  vtu.cpp)
add_library(evovox::geometry ALIAS evovox_geometry)
target_include_directories(evovox_geometry PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_link_libraries(evovox_geometry
  PUBLIC evovox::materials evovox::fem
  PRIVATE CGAL::CGAL ${LIB3MF_LIBRARY} PkgConfig::CAIRO PNG::PNG nlohmann_json::nlohmann_json evovox_warnings)
target_include_directories(evovox_geometry SYSTEM PRIVATE "${LIB3MF_INCLUDE_DIR}")
