#include "evovox/materials/vxa.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include <pugixml.hpp>

#include "evovox/materials/atomic_file.h"
#include "evovox/materials/input_error.h"

namespace evovox {
namespace {

constexpr std::size_t kMaxVxaMaterials = 40;

std::string number(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.17g", value);
  return buffer;
}

void add(pugi::xml_node parent, const char* name, const std::string& text) {
  parent.append_child(name).text().set(text.c_str());
}
void add(pugi::xml_node parent, const char* name, double value) { add(parent, name, number(value)); }

// Reads a number from `parent/name`; missing elements take `fallback` (VoxCad's own default).
double read_number(pugi::xml_node parent, const char* name, double fallback, const std::string& where) {
  const pugi::xml_node node = parent.child(name);
  if (!node) return fallback;
  const std::string text = node.text().as_string();
  try {
    std::size_t used = 0;
    const double value = std::stod(text, &used);
    if (text.find_first_not_of(" \t\r\n", used) != std::string::npos || !std::isfinite(value)) {
      throw std::invalid_argument("trailing");
    }
    return value;
  } catch (const std::logic_error&) {
    throw InputError(where + "/" + name + ": '" + text + "' is not a number");
  }
}

std::uint8_t colour_byte(double unit) {
  return static_cast<std::uint8_t>(std::lround(std::clamp(unit, 0.0, 1.0) * 255.0));
}

}  // namespace

bool VxaEnvironment::IsValid(std::string* error) const {
  const auto fail = [error](const std::string& message) {
    if (error) *error = message;
    return false;
  };
  if (!(gravity_m_per_s2 >= 0.0) || !std::isfinite(gravity_m_per_s2)) return fail("gravity_m_per_s2 must be >= 0");
  if (!(actuation_frequency_hz > 0.0) || !std::isfinite(actuation_frequency_hz)) {
    return fail("actuation_frequency_hz must be > 0");
  }
  if (time_step_fraction && !(*time_step_fraction > 0.0 && *time_step_fraction <= 1.0)) {
    return fail("time_step_fraction must lie in (0, 1]");
  }
  for (double z : {bond_damping_ratio, collision_damping_ratio, global_damping_ratio}) {
    if (!(z >= 0.0) || !std::isfinite(z)) return fail("damping ratios must be >= 0");
  }
  if (!(stop_time_s >= 0.0) || !std::isfinite(stop_time_s)) return fail("stop_time_s must be >= 0");
  if (evovox_settle_time_s && !(*evovox_settle_time_s >= 0.0 && *evovox_settle_time_s <= 1e6)) {
    return fail("Evovox/SettleTime must lie in 0..1e6 s");
  }
  if (!std::isfinite(temperature_amplitude_k) || !std::isfinite(temperature_base_k)) {
    return fail("temperatures must be finite");
  }
  for (std::size_t b = 0; b < fixed_boxes.size(); ++b) {
    for (int k = 0; k < 3; ++k) {
      const double lo = fixed_boxes[b].min_fraction[static_cast<std::size_t>(k)];
      const double hi = fixed_boxes[b].max_fraction[static_cast<std::size_t>(k)];
      if (!std::isfinite(lo) || !std::isfinite(hi) || lo > hi || std::abs(lo) > 1e6 || std::abs(hi) > 1e6) {
        return fail("boundary-condition box " + std::to_string(b + 1) +
                    ": corners must be finite fractions of the workspace with min <= max");
      }
    }
  }
  return true;
}

std::vector<bool> voxels_in_fixed_boxes(const VoxelLayout& layout, const VxaEnvironment& environment) {
  const GridSize g = layout.size();
  std::vector<bool> fixed(g.count(), false);
  const std::array<double, 3> n{double(g.nx), double(g.ny), double(g.nz)};
  for (const VxaEnvironment::FixedBox& box : environment.fixed_boxes)
    for (int z = 0; z < g.nz; ++z)
      for (int y = 0; y < g.ny; ++y)
        for (int x = 0; x < g.nx; ++x) {
          const std::array<int, 3> c{x, y, z};
          bool touches = true;
          for (std::size_t k = 0; k < 3; ++k) {
            // The voxel spans [c, c + 1] voxels: its centre +- half a voxel, in workspace fractions.
            const double lo = c[k] / n[k], hi = (c[k] + 1.0) / n[k];
            touches = touches && hi > box.min_fraction[k] && lo < box.max_fraction[k];
          }
          if (touches) fixed[layout.linear_index(x, y, z)] = true;
        }
  return fixed;
}

std::string write_vxa_text(const VoxelLayout& layout, const MaterialLibrary& library, const VxaEnvironment& env) {
  std::string error;
  if (!env.IsValid(&error)) throw InputError("vxa environment: " + error);
  if (library.size() > kMaxVxaMaterials) {
    throw InputError("library '" + library.name() + "' has " + std::to_string(library.size()) +
                     " materials; a .vxa ASCII structure holds at most " + std::to_string(kMaxVxaMaterials));
  }
  if (layout.max_material_index() > library.size()) {
    throw InputError("layout uses material index " + std::to_string(layout.max_material_index()) + " but library '" +
                     library.name() + "' has " + std::to_string(library.size()));
  }
  pugi::xml_document doc;
  pugi::xml_node decl = doc.append_child(pugi::node_declaration);
  decl.append_attribute("version") = "1.0";
  decl.append_attribute("encoding") = "ISO-8859-1";
  pugi::xml_node vxa = doc.append_child("VXA");
  vxa.append_attribute("Version") = "1.1";

  pugi::xml_node sim = vxa.append_child("Simulator");
  pugi::xml_node integration = sim.append_child("Integration");
  if (env.time_step_fraction) add(integration, "DtFrac", *env.time_step_fraction);
  pugi::xml_node damping = sim.append_child("Damping");
  add(damping, "BondDampingZ", env.bond_damping_ratio);
  add(damping, "ColDampingZ", env.collision_damping_ratio);
  add(damping, "SlowDampingZ", env.global_damping_ratio);
  if (env.stop_time_s > 0.0) {
    pugi::xml_node stop = sim.append_child("StopCondition");
    add(stop, "StopConditionType", "2");  // simulation time
    add(stop, "StopConditionValue", env.stop_time_s);
  }
  if (env.self_collision) add(sim.append_child("Collisions"), "SelfColEnabled", "1");
  if (env.evovox_settle_time_s || env.evovox_physics) {
    pugi::xml_node evovox = sim.append_child("Evovox");
    if (env.evovox_settle_time_s) add(evovox, "SettleTime", *env.evovox_settle_time_s);
    if (env.evovox_physics) add(evovox, "Physics", env.evovox_physics->c_str());
    if (env.evovox_physics_revision) add(evovox, "PhysicsRevision", std::to_string(*env.evovox_physics_revision).c_str());
  }

  pugi::xml_node environment = vxa.append_child("Environment");
  pugi::xml_node gravity = environment.append_child("Gravity");
  add(gravity, "GravEnabled", env.gravity_enabled ? "1" : "0");
  add(gravity, "GravAcc", -env.gravity_m_per_s2);
  add(gravity, "FloorEnabled", env.floor_enabled ? "1" : "0");
  if (!env.fixed_boxes.empty()) {
    pugi::xml_node bcs = environment.append_child("Boundary_Conditions");
    add(bcs, "NumBCs", std::to_string(env.fixed_boxes.size()));
    for (const VxaEnvironment::FixedBox& box : env.fixed_boxes) {
      pugi::xml_node region = bcs.append_child("FRegion");
      add(region, "PrimType", "0");  // a box
      add(region, "X", box.min_fraction[0]);
      add(region, "Y", box.min_fraction[1]);
      add(region, "Z", box.min_fraction[2]);
      add(region, "dX", box.max_fraction[0] - box.min_fraction[0]);
      add(region, "dY", box.max_fraction[1] - box.min_fraction[1]);
      add(region, "dZ", box.max_fraction[2] - box.min_fraction[2]);
      add(region, "Radius", 0.0);
      add(region, "R", 0.4);
      add(region, "G", 0.6);
      add(region, "B", 0.4);
      add(region, "alpha", 1.0);
      add(region, "DofFixed", "63");  // all six degrees of freedom
      for (const char* zero : {"ForceX", "ForceY", "ForceZ", "TorqueX", "TorqueY", "TorqueZ", "DisplaceX", "DisplaceY",
                               "DisplaceZ", "AngDisplaceX", "AngDisplaceY", "AngDisplaceZ"}) {
        add(region, zero, 0.0);
      }
    }
  }
  pugi::xml_node thermal = environment.append_child("Thermal");
  add(thermal, "TempEnabled", env.temperature_enabled ? "1" : "0");
  add(thermal, "TempAmp", env.temperature_amplitude_k);
  add(thermal, "TempBase", env.temperature_base_k);
  add(thermal, "VaryTempEnabled", env.actuation_enabled ? "1" : "0");
  add(thermal, "TempPeriod", 1.0 / env.actuation_frequency_hz);

  pugi::xml_node vxc = vxa.append_child("VXC");
  vxc.append_attribute("Version") = "0.94";
  add(vxc.append_child("Lattice"), "Lattice_Dim", layout.voxel_size_m());
  pugi::xml_node voxel = vxc.append_child("Voxel");
  add(voxel, "Vox_Name", "BOX");
  for (const char* squeeze : {"X_Squeeze", "Y_Squeeze", "Z_Squeeze"}) add(voxel, squeeze, "1");
  pugi::xml_node palette = vxc.append_child("Palette");
  for (std::size_t i = 1; i <= library.size(); ++i) {
    const Material& m = library.at(i);
    pugi::xml_node material = palette.append_child("Material");
    material.append_attribute("ID") = static_cast<unsigned>(i);
    add(material, "MatType", "0");
    add(material, "Name", m.name);
    pugi::xml_node display = material.append_child("Display");
    add(display, "Red", m.color.r / 255.0);
    add(display, "Green", m.color.g / 255.0);
    add(display, "Blue", m.color.b / 255.0);
    add(display, "Alpha", "1");
    pugi::xml_node mech = material.append_child("Mechanical");
    add(mech, "MatModel", "0");  // linear elastic, no failure
    add(mech, "Elastic_Mod", m.youngs_modulus_pa);
    add(mech, "Plastic_Mod", "0");
    add(mech, "Yield_Stress", "0");
    add(mech, "FailModel", "0");
    add(mech, "Fail_Stress", "0");
    add(mech, "Fail_Strain", "0");
    add(mech, "Density", m.density_kg_per_m3);
    add(mech, "Poissons_Ratio", m.poisson_ratio);
    add(mech, "CTE", m.thermal_expansion_per_k);
    add(mech, "MaterialTempPhase", m.actuation_phase_rad);
    add(mech, "uStatic", m.static_friction);
    add(mech, "uDynamic", m.kinetic_friction);
  }
  pugi::xml_node structure = vxc.append_child("Structure");
  structure.append_attribute("Compression") = "ASCII_READABLE";
  const GridSize g = layout.size();
  add(structure, "X_Voxels", std::to_string(g.nx));
  add(structure, "Y_Voxels", std::to_string(g.ny));
  add(structure, "Z_Voxels", std::to_string(g.nz));
  pugi::xml_node data = structure.append_child("Data");
  for (int z = 0; z < g.nz; ++z) {
    std::string layer;
    layer.reserve(static_cast<std::size_t>(g.nx) * static_cast<std::size_t>(g.ny));
    for (int y = 0; y < g.ny; ++y)
      for (int x = 0; x < g.nx; ++x) layer += static_cast<char>('0' + layout.at(x, y, z));
    data.append_child("Layer").append_child(pugi::node_cdata).set_value(layer.c_str());
  }
  std::ostringstream out;
  doc.save(out, "  ", pugi::format_default, pugi::encoding_latin1);
  return out.str();
}

void save_vxa_file(const std::filesystem::path& path, const VoxelLayout& layout, const MaterialLibrary& library,
                   const VxaEnvironment& environment) {
  write_file_atomically(path, write_vxa_text(layout, library, environment));
}

VxaDocument read_vxa_text(const std::string& text, const std::string& origin) {
  pugi::xml_document doc;
  const pugi::xml_parse_result parsed = doc.load_buffer(text.data(), text.size());
  if (!parsed) {
    throw InputError(origin + ": malformed XML at byte " + std::to_string(parsed.offset) + " (" + parsed.description() + ")");
  }
  pugi::xml_node root = doc.child("VXA");
  pugi::xml_node vxc = root ? root.child("VXC") : doc.child("VXC");
  if (!vxc) throw InputError(origin + ": no VXC element (expected VXA/VXC or a bare VXC document)");

  VxaDocument result;
  VxaEnvironment& env = result.environment;
  if (root) {
    const std::string sim = origin + ": VXA/Simulator";
    pugi::xml_node s = root.child("Simulator");
    if (s.child("Integration").child("DtFrac")) {
      env.time_step_fraction = read_number(s.child("Integration"), "DtFrac", 0.0, sim + "/Integration");
    }
    pugi::xml_node damping = s.child("Damping");
    env.bond_damping_ratio = read_number(damping, "BondDampingZ", env.bond_damping_ratio, sim + "/Damping");
    env.collision_damping_ratio = read_number(damping, "ColDampingZ", env.collision_damping_ratio, sim + "/Damping");
    env.global_damping_ratio = read_number(damping, "SlowDampingZ", env.global_damping_ratio, sim + "/Damping");
    if (pugi::xml_node stop = s.child("StopCondition"); stop && read_number(stop, "StopConditionType", 0, sim) == 2) {
      env.stop_time_s = read_number(stop, "StopConditionValue", 0.0, sim + "/StopCondition");
    }
    env.self_collision = read_number(s.child("Collisions"), "SelfColEnabled", 0, sim + "/Collisions") != 0;
    if (pugi::xml_node evovox = s.child("Evovox")) {
      if (evovox.child("SettleTime")) {
        env.evovox_settle_time_s = read_number(evovox, "SettleTime", 0.0, sim + "/Evovox");
      }
      if (pugi::xml_node physics = evovox.child("Physics")) env.evovox_physics = std::string(physics.text().get());
      if (evovox.child("PhysicsRevision")) {
        env.evovox_physics_revision = static_cast<int>(read_number(evovox, "PhysicsRevision", 0, sim + "/Evovox"));
      }
    }
    const std::string where = origin + ": VXA/Environment";
    pugi::xml_node e = root.child("Environment");
    pugi::xml_node gravity = e.child("Gravity");
    env.gravity_enabled = read_number(gravity, "GravEnabled", 1, where + "/Gravity") != 0;
    env.gravity_m_per_s2 = std::abs(read_number(gravity, "GravAcc", -env.gravity_m_per_s2, where + "/Gravity"));
    env.floor_enabled = read_number(gravity, "FloorEnabled", 1, where + "/Gravity") != 0;
    int region_index = 0;
    for (pugi::xml_node region : e.child("Boundary_Conditions").children("FRegion")) {
      const std::string at = where + "/Boundary_Conditions/FRegion[" + std::to_string(++region_index) + "]";
      if (read_number(region, "PrimType", -1, at) != 0 || read_number(region, "DofFixed", 0, at) != 63) continue;
      VxaEnvironment::FixedBox box;
      const char* corner[3] = {"X", "Y", "Z"};
      const char* extent[3] = {"dX", "dY", "dZ"};
      for (std::size_t k = 0; k < 3; ++k) {
        box.min_fraction[k] = read_number(region, corner[k], 0.0, at);
        box.max_fraction[k] = box.min_fraction[k] + read_number(region, extent[k], 0.0, at);
      }
      env.fixed_boxes.push_back(box);
    }
    pugi::xml_node thermal = e.child("Thermal");
    env.temperature_enabled = read_number(thermal, "TempEnabled", 0, where + "/Thermal") != 0;
    env.actuation_enabled = read_number(thermal, "VaryTempEnabled", 0, where + "/Thermal") != 0;
    env.temperature_amplitude_k = read_number(thermal, "TempAmp", env.temperature_amplitude_k, where + "/Thermal");
    env.temperature_base_k = read_number(thermal, "TempBase", env.temperature_base_k, where + "/Thermal");
    const double period = read_number(thermal, "TempPeriod", 1.0 / env.actuation_frequency_hz, where + "/Thermal");
    if (!(period > 0.0)) throw InputError(where + "/Thermal/TempPeriod: must be > 0 s (got " + number(period) + ")");
    env.actuation_frequency_hz = 1.0 / period;
    std::string error;
    if (!env.IsValid(&error)) throw InputError(origin + ": " + error);
  }

  const std::string vxc_where = origin + ": VXC";
  const double lattice = read_number(vxc.child("Lattice"), "Lattice_Dim", 0.001, vxc_where + "/Lattice");
  if (!(lattice > 0.0)) throw InputError(vxc_where + "/Lattice/Lattice_Dim: must be > 0 m (got " + number(lattice) + ")");

  std::vector<Material> materials;
  int index = 0;
  for (pugi::xml_node node : vxc.child("Palette").children("Material")) {
    ++index;
    const std::string where = vxc_where + "/Palette/Material[" + std::to_string(index) + "]";
    Material m;
    m.name = node.child("Name").text().as_string();
    if (m.name.empty()) m.name = "material" + std::to_string(index);
    pugi::xml_node display = node.child("Display");
    m.color = {colour_byte(read_number(display, "Red", 0.5, where + "/Display")),
               colour_byte(read_number(display, "Green", 0.5, where + "/Display")),
               colour_byte(read_number(display, "Blue", 0.5, where + "/Display"))};
    pugi::xml_node mech = node.child("Mechanical");
    if (!mech) throw InputError(where + ": no Mechanical element");
    m.youngs_modulus_pa = read_number(mech, "Elastic_Mod", 0.0, where + "/Mechanical");
    m.density_kg_per_m3 = read_number(mech, "Density", 0.0, where + "/Mechanical");
    m.poisson_ratio = read_number(mech, "Poissons_Ratio", 0.0, where + "/Mechanical");
    m.thermal_expansion_per_k = read_number(mech, "CTE", 0.0, where + "/Mechanical");
    m.actuation_phase_rad = read_number(mech, "MaterialTempPhase", 0.0, where + "/Mechanical");
    m.static_friction = read_number(mech, "uStatic", m.static_friction, where + "/Mechanical");
    m.kinetic_friction = read_number(mech, "uDynamic", m.kinetic_friction, where + "/Mechanical");
    m.source = "read from " + origin;
    materials.push_back(m);
  }
  if (materials.empty()) throw InputError(vxc_where + "/Palette: no Material element");
  // Material validation names the field and its allowed range.
  result.library = MaterialLibrary("vxa-palette", "palette of " + origin, materials, origin);

  pugi::xml_node structure = vxc.child("Structure");
  if (!structure) throw InputError(vxc_where + ": no Structure element");
  const std::string compression = structure.attribute("Compression").as_string();
  if (compression != "ASCII_READABLE") {
    throw InputError(vxc_where + "/Structure: Compression = '" + compression +
                     "' is not supported (allowed: ASCII_READABLE; re-save the file from VoxCad with that option)");
  }
  const std::string where = vxc_where + "/Structure";
  GridSize g;
  g.nx = static_cast<int>(read_number(structure, "X_Voxels", 0, where));
  g.ny = static_cast<int>(read_number(structure, "Y_Voxels", 0, where));
  g.nz = static_cast<int>(read_number(structure, "Z_Voxels", 0, where));
  if (g.nx < 1 || g.ny < 1 || g.nz < 1 || g.count() > 100'000'000) {
    throw InputError(where + ": X_Voxels, Y_Voxels, Z_Voxels must each be >= 1 (got " + std::to_string(g.nx) + "x" +
                     std::to_string(g.ny) + "x" + std::to_string(g.nz) + ")");
  }
  VoxelLayout layout(g, lattice);
  int z = 0;
  for (pugi::xml_node layer : structure.child("Data").children("Layer")) {
    if (z >= g.nz) throw InputError(where + "/Data: more Layer elements than Z_Voxels = " + std::to_string(g.nz));
    std::string cells = layer.text().as_string();
    cells.erase(std::remove_if(cells.begin(), cells.end(), [](char c) { return c == ' ' || c == '\n' || c == '\r' || c == '\t'; }),
                cells.end());
    if (cells.size() != static_cast<std::size_t>(g.nx) * static_cast<std::size_t>(g.ny)) {
      throw InputError(where + "/Data/Layer[" + std::to_string(z + 1) + "]: " + std::to_string(cells.size()) +
                       " voxels, expected X_Voxels x Y_Voxels = " + std::to_string(g.nx * g.ny));
    }
    for (int y = 0; y < g.ny; ++y)
      for (int x = 0; x < g.nx; ++x) {
        const int m = cells[static_cast<std::size_t>(y * g.nx + x)] - '0';
        if (m < 0 || static_cast<std::size_t>(m) > materials.size()) {
          throw InputError(where + "/Data/Layer[" + std::to_string(z + 1) + "]: voxel (" + std::to_string(x) + ", " +
                           std::to_string(y) + ") has material " + std::to_string(m) + ", allowed 0.." +
                           std::to_string(materials.size()));
        }
        layout.set(x, y, z, static_cast<MaterialIndex>(m));
      }
    ++z;
  }
  if (z != g.nz) {
    throw InputError(where + "/Data: " + std::to_string(z) + " Layer elements, expected Z_Voxels = " + std::to_string(g.nz));
  }
  result.layout = std::move(layout);
  return result;
}

VxaDocument load_vxa_file(const std::filesystem::path& path) { return read_vxa_text(read_text_file(path), path.string()); }

}  // namespace evovox
