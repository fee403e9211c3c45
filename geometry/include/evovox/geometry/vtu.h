#pragma once
// ParaView's VTK XML unstructured grid (.vtu): the finite-element mesh with the material of each
// cell and every mode shape as a point vector field.

#include <filesystem>
#include <span>
#include <string>

#include "evovox/fem/mesh.h"
#include "evovox/fem/modal_model.h"
#include "evovox/materials/material_library.h"

namespace evovox::geometry {

// Cells are VTK_QUAD, VTK_QUADRATIC_QUAD, VTK_HEXAHEDRON or VTK_QUADRATIC_HEXAHEDRON (VTK's node
// order equals ours, the CalculiX one). Fields:
//   CellData  "material" (Int32, 1-based library index), "voxel" (Int64, linear voxel index);
//   PointData "mode_01" ... (Float64 x 3, M-normalised, 2-D meshes with z = 0), "clamped" (UInt8);
//   FieldData "frequencies_hz" (Float64, one per mode), "material_names" (one string per index),
//             "voxel_size_m" (Float64).
// Coordinates in metres. Written atomically; throws InputError naming the path on failure.
void write_modes_vtu(const fem::Mesh& mesh, std::span<const MaterialIndex> voxel_materials, const MaterialLibrary& library,
                     const fem::ModalResult& modes, std::span<const char> clamped_nodes,
                     const std::filesystem::path& path);

}  // namespace evovox::geometry
