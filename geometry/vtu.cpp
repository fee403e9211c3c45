#include "evovox/geometry/vtu.h"

#include <cassert>
#include <cstdio>
#include <sstream>

#include "evovox/materials/atomic_file.h"
#include "evovox/materials/input_error.h"

namespace evovox::geometry {
namespace {

int vtk_cell_type(fem::ElementType type) {
  switch (type) {
    case fem::ElementType::kQ4: return 9;    // VTK_QUAD
    case fem::ElementType::kQ8: return 23;   // VTK_QUADRATIC_QUAD
    case fem::ElementType::kH8: return 12;   // VTK_HEXAHEDRON
    case fem::ElementType::kH20: return 25;  // VTK_QUADRATIC_HEXAHEDRON
  }
  return 0;
}

void put(std::ostringstream& out, double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.17g", value);
  out << buffer;
}

}  // namespace

void write_modes_vtu(const fem::Mesh& mesh, std::span<const MaterialIndex> voxel_materials, const MaterialLibrary& library,
                     const fem::ModalResult& modes, std::span<const char> clamped_nodes,
                     const std::filesystem::path& path) {
  if (voxel_materials.size() != mesh.voxel_grid.count()) {
    throw InputError(path.string() + ": the layout has " + std::to_string(voxel_materials.size()) +
                     " voxels but the mesh was built on " + std::to_string(mesh.voxel_grid.count()));
  }
  const std::size_t nodes = mesh.node_count();
  const std::size_t dim = static_cast<std::size_t>(mesh.dimension);
  assert(modes.mode_shapes.rows() == 0 || static_cast<std::size_t>(modes.mode_shapes.rows()) == nodes * dim);
  assert(clamped_nodes.empty() || clamped_nodes.size() == nodes);
  const std::size_t npe = static_cast<std::size_t>(mesh.nodes_per_element());

  std::ostringstream out;
  out << "<?xml version=\"1.0\"?>\n"
         "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n"
         "<UnstructuredGrid>\n<FieldData>\n";
  out << "<DataArray type=\"Float64\" Name=\"frequencies_hz\" NumberOfTuples=\"" << modes.frequencies_hz.size()
      << "\" format=\"ascii\">\n";
  for (double f : modes.frequencies_hz) {
    put(out, f);
    out << ' ';
  }
  out << "\n</DataArray>\n<DataArray type=\"Float64\" Name=\"voxel_size_m\" NumberOfTuples=\"1\" format=\"ascii\">";
  put(out, mesh.voxel_size_m);
  out << "</DataArray>\n";
  out << "<DataArray type=\"String\" Name=\"material_names\" NumberOfTuples=\"" << library.size()
      << "\" format=\"ascii\">\n";
  // VTK's ASCII strings: each one's bytes as numbers, terminated by 0.
  for (const Material& m : library.materials()) {
    for (unsigned char c : m.name) out << static_cast<int>(c) << ' ';
    out << "0\n";
  }
  out << "</DataArray>\n</FieldData>\n";

  out << "<Piece NumberOfPoints=\"" << nodes << "\" NumberOfCells=\"" << mesh.element_count() << "\">\n";
  out << "<Points>\n<DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n";
  for (const auto& p : mesh.node_positions_m) {
    put(out, p[0]);
    out << ' ';
    put(out, p[1]);
    out << ' ';
    put(out, p[2]);
    out << '\n';
  }
  out << "</DataArray>\n</Points>\n<Cells>\n<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n";
  for (std::size_t e = 0; e < mesh.element_count(); ++e) {
    const int* n = mesh.element_nodes(e);
    for (std::size_t a = 0; a < npe; ++a) out << n[a] << ' ';
    out << '\n';
  }
  out << "</DataArray>\n<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n";
  for (std::size_t e = 0; e < mesh.element_count(); ++e) out << (e + 1) * npe << ' ';
  out << "\n</DataArray>\n<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n";
  const int type = vtk_cell_type(mesh.element_type);
  for (std::size_t e = 0; e < mesh.element_count(); ++e) out << type << ' ';
  out << "\n</DataArray>\n</Cells>\n";

  out << "<CellData Scalars=\"material\">\n<DataArray type=\"Int32\" Name=\"material\" format=\"ascii\">\n";
  for (std::size_t e = 0; e < mesh.element_count(); ++e) out << static_cast<int>(voxel_materials[mesh.element_voxel[e]]) << ' ';
  out << "\n</DataArray>\n<DataArray type=\"Int64\" Name=\"voxel\" format=\"ascii\">\n";
  for (std::size_t e = 0; e < mesh.element_count(); ++e) out << mesh.element_voxel[e] << ' ';
  out << "\n</DataArray>\n</CellData>\n";

  out << "<PointData" << (modes.frequencies_hz.empty() ? "" : " Vectors=\"mode_01\"") << ">\n";
  for (std::size_t m = 0; m < modes.frequencies_hz.size(); ++m) {
    char name[32];
    std::snprintf(name, sizeof name, "mode_%02zu", m + 1);
    out << "<DataArray type=\"Float64\" Name=\"" << name << "\" NumberOfComponents=\"3\" format=\"ascii\">\n";
    for (std::size_t n = 0; n < nodes; ++n) {
      for (std::size_t k = 0; k < 3; ++k) {
        put(out, k < dim ? modes.mode_shapes(static_cast<Eigen::Index>(n * dim + k), static_cast<Eigen::Index>(m)) : 0.0);
        out << (k < 2 ? ' ' : '\n');
      }
    }
    out << "</DataArray>\n";
  }
  if (!clamped_nodes.empty()) {
    out << "<DataArray type=\"UInt8\" Name=\"clamped\" format=\"ascii\">\n";
    for (char c : clamped_nodes) out << (c ? 1 : 0) << ' ';
    out << "\n</DataArray>\n";
  }
  out << "</PointData>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n";
  write_file_atomically(path, out.str());
}

}  // namespace evovox::geometry
