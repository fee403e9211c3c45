#pragma once
// Triangle surfaces to and from mesh files, through CGAL's readers and writers.

#include <filesystem>

#include "evovox/geometry/triangle_surface.h"

namespace evovox::geometry {

// STL, binary by default (ASCII on request). Written to a temporary file and renamed, so a reader
// never sees half a file. Throws InputError naming the path when it cannot be written.
void write_stl(const TriangleSurface& surface, const std::filesystem::path& path, bool binary = true);

// Reads .stl (ASCII or binary), .off, .obj or .ply. Coincident STL vertices are merged; polygons
// with more than three corners are triangulated when the file forms a polygon mesh. The file's
// coordinates are taken to be in `unit_m` metres. Throws InputError naming the file when it cannot
// be read or holds no triangle.
TriangleSurface read_surface_file(const std::filesystem::path& path, double unit_m);

}  // namespace evovox::geometry
