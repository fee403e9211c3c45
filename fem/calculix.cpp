#include "evovox/fem/calculix.h"

#include <array>
#include <cstdio>
#include <algorithm>
#include <sstream>

#include "evovox/materials/input_error.h"

namespace evovox::fem {

std::string calculix_element_name(const Mesh& mesh) {
  const bool stress = mesh.plane_model == PlaneModel::kPlaneStress;
  switch (mesh.element_type) {
    case ElementType::kQ4: return stress ? "CPS4" : "CPE4";
    case ElementType::kQ8: return stress ? "CPS8" : "CPE8";
    case ElementType::kH8: return "C3D8";
    case ElementType::kH20: return "C3D20";
  }
  return "?";
}

namespace {

// Nodes, elements (one set per material), materials (with their thermal expansion) and the
// clamped node set of a deck; the step follows.
void write_model(std::ostringstream& out, const Mesh& mesh, const std::vector<char>& clamped_nodes,
                 const MaterialLibrary& library, std::span<const MaterialIndex> voxel_materials) {
  out << "*NODE, NSET=NALL\n";
  for (std::size_t n = 0; n < mesh.node_count(); ++n) {
    const auto& p = mesh.node_positions_m[n];
    out << n + 1 << ", " << p[0] << ", " << p[1] << ", " << p[2] << "\n";
  }
  const int npe = mesh.nodes_per_element();
  std::vector<std::vector<std::size_t>> elements_of(library.size() + 1);
  for (std::size_t e = 0; e < mesh.element_count(); ++e) {
    const MaterialIndex m = voxel_materials[mesh.element_voxel[e]];
    if (m == kEmptyVoxel || m > library.size()) throw InputError("calculix deck: an envelope voxel has no valid material");
    elements_of[m].push_back(e);
  }
  for (std::size_t m = 1; m <= library.size(); ++m) {
    if (elements_of[m].empty()) continue;
    out << "*ELEMENT, TYPE=" << calculix_element_name(mesh) << ", ELSET=M" << m << "\n";
    for (std::size_t e : elements_of[m]) {
      const int* nodes = mesh.element_nodes(e);
      // An element line holds at most 16 entries (id + 15 nodes); a trailing comma continues it.
      out << e + 1;
      for (int a = 0; a < npe; ++a) {
        out << (a == 15 ? "\n" : ", ") << nodes[a] + 1;
        if (a == 14 && npe > 15) out << ",";
      }
      out << "\n";
    }
  }
  for (std::size_t m = 1; m <= library.size(); ++m) {
    if (elements_of[m].empty()) continue;
    const Material& material = library.at(m);
    out << "*MATERIAL, NAME=MAT" << m << "\n*ELASTIC\n" << material.youngs_modulus_pa << ", " << material.poisson_ratio
        << "\n*DENSITY\n" << material.density_kg_per_m3 << "\n*EXPANSION\n" << material.thermal_expansion_per_k << "\n";
    out << "*SOLID SECTION, ELSET=M" << m << ", MATERIAL=MAT" << m << "\n";
    if (mesh.dimension == 2) out << mesh.thickness_m << "\n";
  }
  out << "*NSET, NSET=FIXED\n";
  int on_line = 0;
  bool any = false;
  for (std::size_t n = 0; n < mesh.node_count(); ++n) {
    if (!clamped_nodes[n]) continue;
    out << n + 1 << ",";
    any = true;
    if (++on_line == 10) {
      out << "\n";
      on_line = 0;
    }
  }
  if (on_line != 0) out << "\n";
  if (any) out << "*BOUNDARY\nFIXED, 1, " << (mesh.dimension == 2 ? 2 : 3) << "\n";
}

}  // namespace

std::string write_calculix_frequency_deck(const Mesh& mesh, const std::vector<char>& clamped_nodes,
                                          const MaterialLibrary& library,
                                          std::span<const MaterialIndex> voxel_materials, int modes) {
  std::ostringstream out;
  out.precision(17);
  out << "** evovox: " << mesh.element_count() << " " << calculix_element_name(mesh) << " elements, SI units\n";
  write_model(out, mesh, clamped_nodes, library, voxel_materials);
  out << "*STEP\n*FREQUENCY\n" << modes << "\n*END STEP\n";
  return out.str();
}

std::string write_calculix_static_deck(const Mesh& mesh, const std::vector<char>& clamped_nodes,
                                       const MaterialLibrary& library, std::span<const MaterialIndex> voxel_materials,
                                       const CalculixStaticLoad& load) {
  std::ostringstream out;
  out.precision(17);
  out << "** evovox: " << mesh.element_count() << " " << calculix_element_name(mesh) << " elements, SI units\n";
  write_model(out, mesh, clamped_nodes, library, voxel_materials);
  // Temperatures relative to a zero reference: the rise is the temperature in the step.
  if (!load.fixed_directions.empty()) {
    out << "*BOUNDARY\n";
    for (const auto& [node, direction] : load.fixed_directions) {
      if (node >= mesh.node_count() || direction < 0 || direction > 2) {
        throw InputError("calculix deck: support on node " + std::to_string(node) + ", direction " +
                         std::to_string(direction) + " is outside the mesh");
      }
      out << node + 1 << ", " << direction + 1 << "\n";
    }
  }
  out << "*INITIAL CONDITIONS, TYPE=TEMPERATURE\nNALL, 0.0\n";
  out << "*STEP\n*STATIC\n";
  if (load.gravity_m_per_s2 != 0.0) {
    out << "*DLOAD\n";
    for (std::size_t m = 1; m <= library.size(); ++m) {
      const bool used = std::any_of(mesh.element_voxel.begin(), mesh.element_voxel.end(),
                                    [&](std::size_t v) { return voxel_materials[v] == m; });
      if (used) out << "M" << m << ", GRAV, " << load.gravity_m_per_s2 << ", 0., 0., -1.\n";
    }
  }
  out << "*TEMPERATURE\nNALL, " << load.temperature_rise_k << "\n";
  out << "*NODE PRINT, NSET=NALL\nU\n*END STEP\n";
  return out.str();
}

namespace {

// The steps of a harmonic deck after the model: the modes (kept for the steady-state step), then
// `excitation` (a *BASE MOTION or *CLOAD card of unit amplitude) over the sweep with modal
// damping, and the RESPONSE set's displacement printed at each frequency. Throws InputError
// for a sweep that is no range, has fewer than two points or damping not for its modes.
void write_harmonic_steps(std::ostream& out, const CalculixHarmonicSweep& sweep, const std::string& excitation) {
  const int modes = sweep.modes;
  const ModalDamping& damping = sweep.damping;
  if (modes < 1 || !(sweep.low_hz >= 0.0) || !(sweep.high_hz > sweep.low_hz) || sweep.points_per_interval < 2) {
    throw InputError("calculix harmonic deck: allowed at least 1 mode, 0 <= low < high Hz, 2 or more points per interval");
  }
  std::string error;
  if (!damping.IsValid(static_cast<std::size_t>(modes), &error)) throw InputError("calculix harmonic deck: " + error);
  // The excitation's amplitude as a function of frequency: 1 throughout.
  out << "*AMPLITUDE, NAME=UNIT\n0., 1., " << 10.0 * sweep.high_hz << ", 1.\n";
  out << "*STEP\n*FREQUENCY, STORAGE=YES\n" << modes << "\n*END STEP\n";
  out << "*STEP\n*STEADY STATE DYNAMICS\n" << sweep.low_hz << ", " << sweep.high_hz << ", " << sweep.points_per_interval
      << ", 1.\n";
  // ccx reads at most 20 characters a number: 14 significant digits fit.
  const auto number = [](double value) {
    char text[32];
    std::snprintf(text, sizeof text, "%.14g", value);
    return std::string(text);
  };
  if (damping.rayleigh) {
    out << "*MODAL DAMPING, RAYLEIGH\n, , " << number(damping.alpha_per_s) << ", " << number(damping.beta_s) << "\n";
  } else if (!damping.per_mode.empty()) {
    out << "*MODAL DAMPING\n";
    for (int i = 0; i < modes; ++i) {
      out << i + 1 << ", " << i + 1 << ", " << number(damping.per_mode[static_cast<std::size_t>(i)]) << "\n";
    }
  } else {
    out << "*MODAL DAMPING\n1, " << modes << ", " << number(damping.ratio) << "\n";
  }
  out << excitation;
  out << "*NODE PRINT, NSET=RESPONSE\nU\n*END STEP\n";
}

}  // namespace

std::string write_calculix_base_motion_deck(const Mesh& mesh, const std::vector<char>& clamped_nodes,
                                            const MaterialLibrary& library,
                                            std::span<const MaterialIndex> voxel_materials,
                                            const CalculixBaseMotion& motion) {
  if (motion.node >= mesh.node_count() || motion.direction < 0 || motion.direction >= mesh.dimension) {
    throw InputError("calculix base-motion deck: node or direction outside the mesh's");
  }
  std::ostringstream out;
  out.precision(17);
  out << "** evovox: " << mesh.element_count() << " " << calculix_element_name(mesh)
      << " elements, SI units; harmonic unit displacement of the clamped nodes\n";
  write_model(out, mesh, clamped_nodes, library, voxel_materials);
  out << "*NSET, NSET=RESPONSE\n" << motion.node + 1 << "\n";
  write_harmonic_steps(out, motion.sweep,
                       "*BASE MOTION, DOF=" + std::to_string(motion.direction + 1) +
                           ", AMPLITUDE=UNIT, TYPE=DISPLACEMENT\n");
  return out.str();
}

std::string write_calculix_point_force_deck(const Mesh& mesh, const std::vector<char>& clamped_nodes,
                                            const MaterialLibrary& library,
                                            std::span<const MaterialIndex> voxel_materials,
                                            const CalculixPointForce& force) {
  if (force.force_node >= mesh.node_count() || force.response_node >= mesh.node_count() || force.direction < 0 ||
      force.direction >= mesh.dimension) {
    throw InputError("calculix point-force deck: node or direction outside the mesh's");
  }
  std::ostringstream out;
  out.precision(17);
  out << "** evovox: " << mesh.element_count() << " " << calculix_element_name(mesh)
      << " elements, SI units; harmonic force of 1 N on node " << force.force_node + 1 << "\n";
  write_model(out, mesh, clamped_nodes, library, voxel_materials);
  out << "*NSET, NSET=RESPONSE\n" << force.response_node + 1 << "\n";
  write_harmonic_steps(out, force.sweep,
                       "*CLOAD, AMPLITUDE=UNIT\n" + std::to_string(force.force_node + 1) + ", " +
                           std::to_string(force.direction + 1) + ", 1.\n");
  return out.str();
}

std::vector<std::pair<double, std::complex<double>>> parse_calculix_steady_state(const std::string& dat_text,
                                                                                 int direction) {
  if (direction < 0 || direction > 2) throw InputError("ccx output: direction outside 0..2");
  const std::string marker = "displacements (vx,vy,vz) for set RESPONSE and time";
  std::vector<std::pair<double, std::complex<double>>> result;
  std::size_t at = dat_text.find(marker);
  bool imaginary = false;  // the tables come in pairs for one frequency: real, then imaginary
  while (at != std::string::npos) {
    double frequency = 0.0;
    std::array<double, 3> u{};
    long node = 0;
    const std::size_t line_end = dat_text.find('\n', at);
    if (line_end == std::string::npos ||
        std::sscanf(dat_text.c_str() + at + marker.size(), "%lf", &frequency) != 1 ||
        std::sscanf(dat_text.c_str() + line_end, " %ld %lf %lf %lf", &node, &u[0], &u[1], &u[2]) != 4) {
      throw InputError("ccx output: a steady-state displacement table without its frequency or node row");
    }
    const double value = u[static_cast<std::size_t>(direction)];
    if (!imaginary) {
      result.emplace_back(frequency, std::complex<double>(value, 0.0));
    } else {
      if (result.back().first != frequency) throw InputError("ccx output: an imaginary part without its real part");
      result.back().second.imag(value);
    }
    imaginary = !imaginary;
    at = dat_text.find(marker, line_end);
  }
  if (result.empty() || imaginary) throw InputError("ccx output: no complete steady-state displacement table");
  return result;
}

std::vector<std::array<double, 3>> parse_calculix_displacements(const std::string& dat_text, std::size_t node_count) {
  const std::size_t header = dat_text.find("displacements (vx,vy,vz)");
  if (header == std::string::npos) throw InputError("ccx output: no displacement table found");
  std::istringstream in(dat_text.substr(header));
  std::string line;
  std::getline(in, line);  // the header line
  std::vector<std::array<double, 3>> u(node_count, {0.0, 0.0, 0.0});
  std::vector<char> seen(node_count, 0);
  std::size_t count = 0;
  bool in_table = false;
  while (std::getline(in, line)) {
    long node = 0;
    double x = 0, y = 0, z = 0;
    if (std::sscanf(line.c_str(), "%ld %lf %lf %lf", &node, &x, &y, &z) == 4) {
      in_table = true;
      if (node < 1 || static_cast<std::size_t>(node) > node_count) {
        throw InputError("ccx output: displacement of node " + std::to_string(node) + ", beyond the mesh's " +
                         std::to_string(node_count));
      }
      const std::size_t n = static_cast<std::size_t>(node - 1);
      u[n] = {x, y, z};
      if (!seen[n]) ++count;
      seen[n] = 1;
    } else if (in_table) {
      break;
    }
  }
  if (count != node_count) {
    throw InputError("ccx output: displacements of " + std::to_string(count) + " nodes, expected " +
                     std::to_string(node_count));
  }
  return u;
}

std::vector<double> parse_calculix_frequencies(const std::string& dat_text) {
  const std::size_t header = dat_text.find("E I G E N V A L U E   O U T P U T");
  if (header == std::string::npos) throw InputError("ccx output: no eigenvalue table found");
  std::istringstream in(dat_text.substr(header));
  std::string line;
  std::vector<double> frequencies;
  bool in_table = false;
  while (std::getline(in, line)) {
    int mode = 0;
    double eigenvalue = 0, omega = 0, cycles = 0, imaginary = 0;
    if (std::sscanf(line.c_str(), "%d %lf %lf %lf %lf", &mode, &eigenvalue, &omega, &cycles, &imaginary) == 5) {
      in_table = true;
      frequencies.push_back(cycles);
    } else if (in_table) {
      break;
    }
  }
  if (frequencies.empty()) throw InputError("ccx output: eigenvalue table is empty");
  return frequencies;
}

CalculixEffectiveMasses parse_calculix_effective_masses(const std::string& dat_text) {
  const std::size_t header = dat_text.find("E F F E C T I V E   M O D A L   M A S S");
  if (header == std::string::npos) throw InputError("ccx output: no effective modal mass table found");
  const std::size_t totals_header = dat_text.find("T O T A L   E F F E C T I V E   M A S S", header);
  if (totals_header == std::string::npos) throw InputError("ccx output: no total effective mass table found");
  CalculixEffectiveMasses result;
  std::istringstream in(dat_text.substr(header, totals_header - header));
  std::string line;
  while (std::getline(in, line)) {
    int mode = 0;
    std::array<double, 6> row{};
    if (std::sscanf(line.c_str(), "%d %lf %lf %lf %lf %lf %lf", &mode, &row[0], &row[1], &row[2], &row[3], &row[4],
                    &row[5]) == 7) {
      result.modes.push_back(row);
    }
  }
  std::istringstream totals(dat_text.substr(totals_header));
  bool found = false;
  while (!found && std::getline(totals, line)) {
    std::array<double, 6>& t = result.totals;
    found = std::sscanf(line.c_str(), "%lf %lf %lf %lf %lf %lf", &t[0], &t[1], &t[2], &t[3], &t[4], &t[5]) == 6;
  }
  if (result.modes.empty() || !found) throw InputError("ccx output: the effective modal mass table is empty");
  return result;
}

}  // namespace evovox::fem
