// evovox modes: the lowest natural frequencies of a voxel layout.

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <complex>
#include <numbers>
#include <sstream>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "evovox/runs/clamp_spec.h"
#include "commands.h"
#include "frf_request.h"
#include "number_checks.h"
#include "option_use.h"
#include "point_option.h"
#include "evovox/geometry/picture.h"
#include "evovox/geometry/vtu.h"
#include "evovox/fem/calculix.h"
#include "evovox/fem/modal_model.h"
#include "evovox/fem/modal_participation.h"
#include "evovox/materials/atomic_file.h"
#include "evovox/materials/input_error.h"
#include "evovox/materials/grading.h"
#include "evovox/materials/material_library.h"
#include "evovox/materials/voxel_layout.h"
#include "evovox/resonance/mode_correlation.h"

namespace evovox::cli {
namespace {

struct ModesSettings {
  std::string layout_file;
  std::string shape = "40x10";
  std::string fill;
  std::string materials = "paper-two";
  int modes = 10;
  double voxel_size_m = 1e-3;
  std::vector<std::string> clamp{"x-min"};
  std::string order = "quadratic";
  int refinement = 1;
  bool plane_strain = false;
  bool skip_rigid = false;
  bool verify = false;
  double tolerance = 1e-8;
  bool json = false;
  bool effective_mass = false;
  // Frequency responses (--frf, one file per --response-at point): the transmissibility of a
  // point under base excitation, or its receptance to a point force (--force-at), by modal
  // superposition.
  std::vector<std::string> frf_files;
  FrfSettings frf;
  // Pre-test analysis (--mac-at): the modes compared with each other at these points.
  std::vector<std::string> mac_at;
  std::string calculix_deck;
  std::string vtu_file;
  std::string pictures_dir;
};

// The effective-mass table: each mode's share of the free mass (translations) or of the
// moment of inertia about the origin's axes (rotations), and the shares the modes carry together.
void print_effective_masses(const fem::ModalParticipation& p, double ms) {
  const Eigen::MatrixXd fractions = p.fractions();
  std::printf("effective modal mass, %% of the free part's (rotations about axes through the origin of the grid):\n");
  std::printf("%4s", "mode");
  for (const fem::RigidMotion motion : p.motions) std::printf("  %8s", std::string(fem::to_string(motion)).c_str());
  std::printf("\n");
  for (Eigen::Index i = 0; i < fractions.rows(); ++i) {
    std::printf("%4ld", static_cast<long>(i + 1));
    for (Eigen::Index j = 0; j < fractions.cols(); ++j) std::printf("  %8.3f", 100.0 * fractions(i, j));
    std::printf("\n");
  }
  std::printf("%4s", "sum");
  for (Eigen::Index j = 0; j < fractions.cols(); ++j) std::printf("  %8.3f", 100.0 * fractions.col(j).sum());
  std::printf("\n%4s", "of");
  for (Eigen::Index j = 0; j < fractions.cols(); ++j) {
    std::printf("  %8.2e", p.totals[j]);
  }
  std::printf("  (kg; kg m^2 for rotations); %.2f ms\n", ms);
}

// How alike the modes look at the --mac-at points: the auto-MAC table (in %), and the two modes
// a test there would tell apart least.
void print_auto_mac(const resonance::AutoMac& a, std::size_t points) {
  std::printf("auto-MAC at the %zu --mac-at points, %% (near 100 off the diagonal: a test there cannot tell the two "
              "modes apart):\n%4s", points, "mode");
  for (Eigen::Index j = 0; j < a.mac.cols(); ++j) std::printf(" %4ld", static_cast<long>(j + 1));
  std::printf("\n");
  for (Eigen::Index i = 0; i < a.mac.rows(); ++i) {
    std::printf("%4ld", static_cast<long>(i + 1));
    for (Eigen::Index j = 0; j < a.mac.cols(); ++j) std::printf(" %4.0f", 100.0 * a.mac(i, j));
    std::printf("\n");
  }
  if (a.mac.rows() > 1) {
    std::printf("most alike: modes %d and %d (MAC %.3f)\n", a.most_alike_modes[0], a.most_alike_modes[1], a.largest);
  }
}

int run_modes(const ModesSettings& s, const CLI::App& command) {
  refuse_if_given(command, {"--shape", "--fill"}, !s.layout_file.empty(),
                  "describes a filled built-in shape, and --layout " + s.layout_file + " gives the layout; use one or the other");
  VoxelLayout layout;
  if (!s.layout_file.empty()) layout = VoxelLayout::load_file(s.layout_file);
  // A layout file's own library, unless --materials says otherwise.
  const MaterialLibrary library = library_for(layout, s.materials, command.count("--materials") > 0);
  if (!s.layout_file.empty()) {
    if (command.count("--voxel-size") > 0) layout = VoxelLayout(layout.size(), s.voxel_size_m, layout.materials());
    if (layout.max_material_index() > library.size()) {
      throw InputError(s.layout_file + ": material index " + std::to_string(layout.max_material_index()) +
                       " is outside the library '" + library.name() + "' (allowed 1.." + std::to_string(library.size()) + ")");
    }
  }
  // A graded layout (a gradient run's continuous_layout.json, or any with a "grading" field) is
  // solved graded, by the rule of the gradient methods' continuous optimum: E and density each
  // (1 - f) of the voxel's material plus f of the second. Read as discrete it would be another part.
  std::optional<Grading> grading;
  if (!s.layout_file.empty()) grading = load_part_grading(s.layout_file, layout, library.size());
  // Voxels holding any of the second material (a fraction of 1 is all of it).
  const std::size_t graded_voxels = grading ? grading->graded_count(layout) : 0;
  refuse_if_given(command, {"--write-ccx"}, grading.has_value(),
                  "writes one material per voxel, and " + s.layout_file +
                      " grades its voxels (CalculiX would solve another part); modes without --write-ccx solves it graded");
  if (s.layout_file.empty()) {
    const GridSize size = parse_grid_size(s.shape, "--shape");
    std::size_t fill = library.indices_by_stiffness().back();
    if (!s.fill.empty()) {
      const auto found = library.find(s.fill);
      if (!found) {
        std::string names;
        for (const auto& m : library.materials()) names += (names.empty() ? "" : ", ") + m.name;
        throw InputError("--fill = '" + s.fill + "' is not a material of library '" + library.name() + "' (" + names + ")");
      }
      fill = *found;
    }
    layout = VoxelLayout(size, s.voxel_size_m, static_cast<MaterialIndex>(fill));
  }

  fem::MeshOptions mesh_options;
  mesh_options.order = s.order == "linear" ? fem::ElementOrder::kLinear : fem::ElementOrder::kQuadratic;
  mesh_options.refinement = s.refinement;
  mesh_options.plane_model = s.plane_strain ? fem::PlaneModel::kPlaneStrain : fem::PlaneModel::kPlaneStress;
  const fem::BoundaryConditions conditions = runs::parse_clamps(s.clamp, {0.0, 0.0, 0.0}, "--clamp");
  fem::ModalOptions options;
  options.mode_count = s.modes;
  options.residual_tolerance = s.tolerance;
  options.skip_rigid_body_modes = s.skip_rigid;
  options.verify_with_sturm_count = s.verify;

  // Outputs checked before the solve, which for a fine 3-D mesh takes minutes.
  if (!s.calculix_deck.empty()) prepare_output_file(s.calculix_deck, "--write-ccx");
  if (!s.vtu_file.empty()) prepare_output_file(s.vtu_file, "--vtu");
  if (!s.pictures_dir.empty()) create_output_directory(s.pictures_dir);
  for (std::size_t i = 0; i < s.frf_files.size(); ++i) {
    if (std::find(s.frf_files.begin(), s.frf_files.begin() + static_cast<std::ptrdiff_t>(i), s.frf_files[i]) !=
        s.frf_files.begin() + static_cast<std::ptrdiff_t>(i)) {
      throw InputError("--frf " + s.frf_files[i] + " is given twice (allowed: one file per response)");
    }
    prepare_output_file(s.frf_files[i], "--frf");
  }
  refuse_if_given(command, {"--frf-range", "--frf-points", "--base-motion", "--response-at", "--damping", "--rayleigh",
                            "--force-at", "--force-direction"},
                  s.frf_files.empty(), "describes the frequency response that --frf FILE writes; add --frf FILE");
  refuse_if_given(command, {"--base-motion"}, !s.frf.force_at_m.empty(),
                  "moves the supports, and --force-at drives the part with a force instead (its supports stay still)");
  refuse_if_given(command, {"--force-direction"}, s.frf.force_at_m.empty(),
                  "is the direction of the force --force-at applies, and none is given (base excitation: --base-motion)");
  refuse_if_given(command, {"--rayleigh"}, command.count("--damping") > 0,
                  "sets the damping as --damping does; give one of the two");
  const auto start = std::chrono::steady_clock::now();
  fem::ModalModel model(layout, library, mesh_options, conditions, options);
  const auto built = std::chrono::steady_clock::now();
  std::optional<FrfRequest> frf;
  if (!s.frf_files.empty()) frf = prepare_frf(s.frf, model.mesh(), model.clamped_node_flags(), s.modes, s.frf_files.size());
  const std::vector<resonance::MeasurementPoint> mac_points = parse_measurement_points(s.mac_at, "--mac-at");
  if (mac_points.size() == 1) {
    throw InputError("--mac-at: one point has no shape; give the points a test would measure, two or more");
  }
  const std::vector<std::size_t> mac_dofs = resonance::measurement_dofs(mac_points, model.mesh(), "--mac-at");
  refuse_if_given(command, {"--skip-rigid"}, frf && frf->free_part,
                  "leaves out the rigid-body modes, and a free part's response to a force needs them (its mass line)");
  if (frf && !s.calculix_deck.empty() && model.mesh().dimension == 2) {
    throw InputError(frf->force ? "--write-ccx with --frf: ccx's steady-state dynamics of plane elements (expanded to "
                                  "bricks) misreads a point force (a 20x4 cantilever answers at 0 Hz 24 times stiffer "
                                  "than ccx's own static step on the same deck); the point-force deck needs a 3-D layout"
                                : "--write-ccx with --frf: ccx's plane elements (expanded to bricks) do not move with "
                                  "*BASE MOTION (they answer with zero); the base-excitation deck needs a 3-D layout");
  }
  if (frf && frf->responses.size() > 1 && !s.calculix_deck.empty()) {
    throw InputError("--write-ccx with --frf: the deck computes the response of one point, and " +
                     std::to_string(frf->responses.size()) + " are asked for; write it with one --frf and --response-at");
  }
  if (frf && frf->free_part && !s.calculix_deck.empty()) {
    throw InputError("--write-ccx with --frf: ccx's steady-state dynamics answers a free part (rigid-body modes) with "
                     "NaN; clamp it (--clamp) for the ccx deck, or leave out --write-ccx");
  }
  const fem::ModalResult result =
      grading ? model.solve(fem::MaterialBlend::graded(layout, *grading)) : model.solve(layout);
  const auto solved = std::chrono::steady_clock::now();
  const double setup_ms = std::chrono::duration<double, std::milli>(built - start).count();
  const double solve_ms = std::chrono::duration<double, std::milli>(solved - built).count();
  const fem::Mesh& mesh = model.mesh();
  // --frf's range: --frf-range, else 0 Hz to the highest mode. A solve that ended without
  // frequencies gives no default: the ccx deck is then the frequency deck, so that ccx can say
  // how the same mesh fares.
  std::optional<std::array<double, 2>> frf_range;
  if (frf) frf_range = frf->range(result.frequencies_hz);
  if (frf && result.ok() && !frf_range) {
    throw InputError("--frf: every mode computed is a rigid-body mode, so there is no range to give by default; ask "
                     "for more modes (--modes) or give --frf-range");
  }
  const auto dimension = static_cast<std::size_t>(mesh.dimension);
  if (!s.calculix_deck.empty() && frf_range && frf->force) {
    // The same point force for ccx to compute (the supports stay still, so its damping is ours).
    fem::CalculixPointForce force;
    force.sweep = {.modes = s.modes, .low_hz = (*frf_range)[0], .high_hz = (*frf_range)[1], .damping = frf->damping};
    force.direction = static_cast<int>(frf->direction);
    force.force_node = frf->force_dof / dimension;
    force.response_node = frf->responses.front().dof / dimension;
    write_file_atomically(s.calculix_deck, fem::write_calculix_point_force_deck(mesh, model.clamped_node_flags(), library,
                                                                               layout.materials(), force));
  } else if (!s.calculix_deck.empty() && frf_range) {
    // The same base excitation for ccx to compute (its modal damping acts on absolute velocities:
    // base_excitation.h and docs/validation.md say how the two differ when damped).
    fem::CalculixBaseMotion motion;
    motion.sweep = {.modes = s.modes, .low_hz = (*frf_range)[0], .high_hz = (*frf_range)[1], .damping = frf->damping};
    motion.direction = static_cast<int>(frf->direction);
    motion.node = frf->responses.front().dof / dimension;
    write_file_atomically(s.calculix_deck, fem::write_calculix_base_motion_deck(mesh, model.clamped_node_flags(), library,
                                                                               layout.materials(), motion));
  } else if (!s.calculix_deck.empty()) {
    write_file_atomically(s.calculix_deck, fem::write_calculix_frequency_deck(mesh, model.clamped_node_flags(), library,
                                                                             layout.materials(), s.modes));
  }

  if (!s.vtu_file.empty() && result.ok()) {
    geometry::write_modes_vtu(mesh, layout.materials(), library, result, model.clamped_node_flags(), s.vtu_file);
  }
  std::vector<std::filesystem::path> pictures;
  if (!s.pictures_dir.empty() && result.ok()) {
    create_output_directory(s.pictures_dir);
    pictures = geometry::write_mode_shape_pngs(mesh, layout.materials(), library, result, s.pictures_dir);
  }

  // Participation needs the mode shapes: only of a converged solve.
  std::optional<fem::ModalParticipation> participation;
  double participation_ms = 0.0;
  if ((s.effective_mass || (frf && !frf->force)) && result.ok()) {
    participation = grading ? fem::modal_participation(model, fem::MaterialBlend::graded(layout, *grading), result)
                            : fem::modal_participation(model, layout.materials(), result);
    participation_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - solved).count();
  }
  std::optional<resonance::AutoMac> auto_mac;
  if (!mac_dofs.empty() && result.ok()) auto_mac = resonance::auto_mac(resonance::mode_shapes_at(mac_dofs, result));
  // Each response on the same frequencies, from the one solve; `peaks` index them.
  std::vector<std::vector<std::complex<double>>> responses;
  std::vector<double> frf_frequencies_hz;
  std::vector<std::size_t> peaks;
  if (frf && result.ok()) {
    frf_frequencies_hz = frf->frequencies(result.frequencies_hz, s.frf.points);
    for (std::size_t i = 0; i < frf->responses.size(); ++i) {
      responses.push_back(frf_response(*frf, i, model.mesh(), result, participation, frf_frequencies_hz));
      peaks.push_back(frf_peak(*frf, frf_frequencies_hz, responses.back()));
      write_file_atomically(s.frf_files[i], frf_csv(*frf, frf_frequencies_hz, responses.back()));
    }
  }

  if (s.json) {
    nlohmann::json out;
    out["status"] = std::string(fem::to_string(result.status));
    out["message"] = result.message;
    out["grid"] = {layout.size().nx, layout.size().ny, layout.size().nz};
    out["voxel_size_m"] = layout.voxel_size_m();
    out["material_library"] = library.name();
    if (grading) {
      out["graded"] = {{"graded_voxels", graded_voxels},
                       {"mixed_voxels", grading->mixed_count(layout)},
                       {"to", library.at(grading->to).name},
                       {"rule", "linear: E and density (1 - f) own + f second material"}};
    }
    out["element_type"] = std::string(fem::to_string(mesh.element_type));
    out["elements"] = mesh.element_count();
    out["nodes"] = mesh.node_count();
    out["free_dofs"] = model.free_dof_count();
    out["frequencies_hz"] = result.frequencies_hz;
    out["eigenvalues_rad2_per_s2"] = result.eigenvalues;
    out["relative_residuals"] = result.relative_residuals;
    out["backward_errors"] = result.backward_errors;
    out["rigid_body"] = result.rigid_body;
    if (result.sturm_count) out["sturm_count"] = *result.sturm_count;
    if (participation && s.effective_mass) {
      const Eigen::MatrixXd fractions = participation->fractions();
      nlohmann::json motions = nlohmann::json::array(), factors = nlohmann::json::array(),
                     masses = nlohmann::json::array(), shares = nlohmann::json::array();
      for (const fem::RigidMotion motion : participation->motions) motions.push_back(std::string(fem::to_string(motion)));
      for (Eigen::Index i = 0; i < fractions.rows(); ++i) {
        nlohmann::json f = nlohmann::json::array(), m = nlohmann::json::array(), sh = nlohmann::json::array();
        for (Eigen::Index j = 0; j < fractions.cols(); ++j) {
          f.push_back(participation->participation_factors(i, j));
          m.push_back(participation->effective_masses(i, j));
          sh.push_back(fractions(i, j));
        }
        factors.push_back(f);
        masses.push_back(m);
        shares.push_back(sh);
      }
      std::vector<double> totals(participation->totals.data(), participation->totals.data() + participation->totals.size());
      const Eigen::VectorXd sums = fractions.colwise().sum().transpose();
      out["effective_mass"] = {
          {"motions", motions},
          {"rotation_origin_m", participation->origin_m},
          {"units", "translations kg (factors kg^0.5), rotations kg m^2 (factors kg^0.5 m)"},
          {"totals", totals},
          {"participation_factors", factors},
          {"effective_masses", masses},
          {"fractions", shares},
          {"fraction_sums", std::vector<double>(sums.data(), sums.data() + sums.size())},
          {"ms", participation_ms}};
    }
    if (!responses.empty()) {
      // Each mode's damping ratio as used (null: a rigid-body mode under mass-proportional damping).
      nlohmann::json ratios = nlohmann::json::array();
      for (std::size_t i = 0; i < result.eigenvalues.size(); ++i) {
        const double lambda = result.rigid_body[i] ? 0.0 : std::max(result.eigenvalues[i], 0.0);
        const std::optional<double> zeta = frf->damping.ratio_of(i, lambda);
        ratios.push_back(zeta ? nlohmann::json(*zeta) : nlohmann::json(nullptr));
      }
      const fem::ModalDamping& d = frf->damping;
      nlohmann::json damping = {{"model", d.rayleigh ? "rayleigh" : d.per_mode.empty() ? "uniform" : "per_mode"},
                                {"ratios", ratios}};
      if (d.rayleigh) {
        damping["alpha_per_s"] = d.alpha_per_s;
        damping["beta_s"] = d.beta_s;
      }
      // The figure a user looks for first in response i (frf_peak).
      const auto peak_json = [&](std::size_t i) {
        const std::size_t k = peaks[i];
        const double magnitude = std::abs(responses[i][k]);
        if (!frf->force) return nlohmann::json{{"frequency_hz", frf_frequencies_hz[k]}, {"magnitude", magnitude}};
        const double omega = 2.0 * std::numbers::pi * frf_frequencies_hz[k];
        return nlohmann::json{{"frequency_hz", frf_frequencies_hz[k]},
                              {"accelerance_m_per_s2_per_n", omega * omega * magnitude},
                              {"receptance_m_per_n", magnitude}};
      };
      nlohmann::json each = nlohmann::json::array();
      for (std::size_t i = 0; i < responses.size(); ++i) {
        each.push_back({{"file", s.frf_files[i]}, {"node_m", frf->responses[i].node_m}, {"peak", peak_json(i)}});
      }
      const bool uniform = !d.rayleigh && d.per_mode.empty();
      nlohmann::json& f = out["frf"];
      // file, node_m and peak: the first response's (as when there is one); responses: all.
      f = {{"file", s.frf_files.front()},
           {"excitation", frf->force ? "force" : "base"},
           {"damping_ratio", uniform ? nlohmann::json(d.ratio) : nlohmann::json(nullptr)},
           {"damping", damping},
           {"node_m", frf->responses.front().node_m},
           {"points", frf_frequencies_hz.size()},
           {"range_hz", {frf_frequencies_hz.front(), frf_frequencies_hz.back()}},
           {"peak", peak_json(0)},
           {"responses", each}};
      if (!frf->force) {
        f["base_motion"] = s.frf.base_motion;
        f["quantity"] = "absolute motion of the node along the base motion over the base's (|T|)";
      } else {
        f["force_direction"] = s.frf.force_direction;
        f["force_node_m"] = frf->force_node_m;
        f["quantity"] = "receptance: displacement of the node along the force per newton (m/N)";
      }
    }
    if (auto_mac) {
      nlohmann::json rows = nlohmann::json::array();
      for (Eigen::Index i = 0; i < auto_mac->mac.rows(); ++i) {
        std::vector<double> row(static_cast<std::size_t>(auto_mac->mac.cols()));
        for (Eigen::Index j = 0; j < auto_mac->mac.cols(); ++j) row[static_cast<std::size_t>(j)] = auto_mac->mac(i, j);
        rows.push_back(row);
      }
      out["auto_mac"] = {{"points", s.mac_at},
                         {"mac", rows},
                         {"largest", auto_mac->largest},
                         {"most_alike_modes", auto_mac->most_alike_modes}};
    }
    out["factorization"] = {{"ordering", std::string(fem::to_string(model.fill_ordering()))},
                            {"factor_nonzeros", model.factor_nonzeros()}};
    out["setup_ms"] = setup_ms;
    out["solve_ms"] = solve_ms;
    std::cout << out.dump(2) << "\n";
  } else {
    std::printf("%dx%dx%d voxels of %g m, library '%s': %zu %s elements, %zu nodes, %zu free dofs\n",
                layout.size().nx, layout.size().ny, layout.size().nz, layout.voxel_size_m(), library.name().c_str(),
                mesh.element_count(), std::string(fem::to_string(mesh.element_type)).c_str(), mesh.node_count(),
                model.free_dof_count());
    if (grading) {
      std::printf("graded: %zu voxels hold some '%s' (%zu of them mixed), E and density linear in the fraction, as "
                  "the gradient methods' continuous optimum%s\n",
                  graded_voxels, library.at(grading->to).name.c_str(), grading->mixed_count(layout),
                  s.vtu_file.empty() && s.pictures_dir.empty() ? "" : "; the pictures colour each voxel by its own material");
    }
    std::printf("%4s  %16s  %12s  %14s\n", "mode", "frequency (Hz)", "residual", "backward error");
    for (std::size_t i = 0; i < result.frequencies_hz.size(); ++i) {
      std::printf("%4zu  %16.6f  %12.2e  %14.2e%s\n", i + 1, result.frequencies_hz[i], result.relative_residuals[i],
                  result.backward_errors[i],
                  result.rigid_body[i] ? "  (rigid-body mode)" : "");
    }
    std::printf("status: %s (%s); setup %.2f ms (%s ordering, %ld nonzeros in L), solve %.2f ms\n",
                std::string(fem::to_string(result.status)).c_str(), result.message.c_str(), setup_ms,
                std::string(fem::to_string(model.fill_ordering())).c_str(), model.factor_nonzeros(), solve_ms);
    if (participation && s.effective_mass) print_effective_masses(*participation, participation_ms);
    for (std::size_t i = 0; i < responses.size(); ++i) {
      const auto& at = frf->responses[i].node_m;
      const std::size_t k = peaks[i];
      const double magnitude = std::abs(responses[i][k]);
      if (!frf->force) {
        std::printf("transmissibility along %s at the node (%g, %g, %g) m, %s, %zu points over %g-%g Hz: "
                    "peak %.4g at %.6g Hz; written to %s (modal superposition of the %zu modes above: accurate up "
                    "to about the highest)\n",
                    s.frf.base_motion.c_str(), at[0], at[1], at[2], damping_description(frf->damping).c_str(),
                    frf_frequencies_hz.size(), frf_frequencies_hz.front(), frf_frequencies_hz.back(), magnitude,
                    frf_frequencies_hz[k], s.frf_files[i].c_str(), result.frequencies_hz.size());
      } else {
        const auto& by = frf->force_node_m;
        const double omega = 2.0 * std::numbers::pi * frf_frequencies_hz[k];
        std::printf("receptance along %s at the node (%g, %g, %g) m to a force on the node (%g, %g, %g) m, %s, %zu "
                    "points over %g-%g Hz: peak accelerance %.4g m/s^2/N (receptance %.4g m/N) at %.6g Hz; written "
                    "to %s (modal superposition of the %zu modes above: accurate up to about the highest)\n",
                    s.frf.force_direction.c_str(), at[0], at[1], at[2], by[0], by[1], by[2],
                    damping_description(frf->damping).c_str(), frf_frequencies_hz.size(), frf_frequencies_hz.front(),
                    frf_frequencies_hz.back(), omega * omega * magnitude, magnitude, frf_frequencies_hz[k],
                    s.frf_files[i].c_str(), result.frequencies_hz.size());
      }
    }
    if (auto_mac) print_auto_mac(*auto_mac, mac_points.size());
    if (result.sturm_count) std::printf("Sturm count below the check shift: %d\n", *result.sturm_count);
    if (!s.vtu_file.empty() && result.ok()) std::printf("ParaView file: %s\n", s.vtu_file.c_str());
    for (const auto& p : pictures) std::printf("mode picture: %s\n", p.c_str());
  }
  return result.ok() ? kExitSuccess : kExitComputationFailed;
}

}  // namespace

Action register_modes_command(CLI::App& app) {
  auto settings = std::make_shared<ModesSettings>();
  CLI::App* cmd = app.add_subcommand("modes", "Print the lowest natural frequencies of a voxel layout");
  cmd->add_option("--layout", settings->layout_file, "Layout JSON file (default: a filled --shape)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--shape", settings->shape, "Built-in shape NXxNY (2-D) or NXxNYxNZ (3-D)")->capture_default_str();
  cmd->add_option("--fill", settings->fill, "Material filling --shape (default: the stiffest of the library)");
  cmd->add_option("--materials", settings->materials, "Material library: built-in name or JSON file (default: a --layout file's own, else this)")
      ->capture_default_str();
  cmd->add_option("--modes", settings->modes, "Number of modes")->check(CLI::Range(1, 1000))->capture_default_str();
  cmd->add_option("--voxel-size", settings->voxel_size_m, "Voxel edge length in metres")
      ->check(kPositive)
      ->capture_default_str();
  cmd->add_option("--clamp", settings->clamp,
                  "Clamped region(s): grid faces x-min, x-max, y-min, y-max, z-min, z-max, boxes "
                  "box:X0,Y0,Z0,X1,Y1,Z1 in metres, or none")
      ->capture_default_str();
  cmd->add_option("--order", settings->order, "Element order: quadratic (Q8/H20) or linear (Q4/H8)")
      ->check(CLI::IsMember({"quadratic", "linear"}))
      ->capture_default_str();
  cmd->add_option("--refine", settings->refinement, "Elements per voxel edge")->check(CLI::Range(1, 16))->capture_default_str();
  cmd->add_flag("--plane-strain", settings->plane_strain, "2-D plane strain instead of plane stress");
  cmd->add_flag("--skip-rigid", settings->skip_rigid, "Skip zero-frequency rigid-body modes of free structures");
  cmd->add_flag("--verify", settings->verify, "Check with a Sturm count that no eigenvalue was missed");
  cmd->add_option("--tolerance", settings->tolerance, "Relative residual every mode must reach")
      ->check(CLI::Range(1e-14, 1e-2))
      ->capture_default_str();
  cmd->add_flag("--json", settings->json, "Machine-readable output");
  cmd->add_flag("--effective-mass", settings->effective_mass,
                "Also give each mode's participation factors and effective modal mass per rigid motion (x, y, z, "
                "rotations about the grid origin's axes), as shares of the free part's mass, as CalculiX prints them");
  cmd->add_option("--frf", settings->frf_files,
                  "Also write a frequency response as CSV, by modal superposition of the modes computed: the "
                  "transmissibility of a point (--response-at) when the clamped supports move harmonically along "
                  "--base-motion, or with --force-at its receptance (m/N) to a harmonic force, as a hammer test "
                  "measures. Once per point, each file with the --response-at of the same place in the order (a "
                  "roving test from one solve)")
      ->take_all()
      ->expected(1)
      ->allow_extra_args(false);
  cmd->add_option("--frf-range", settings->frf.range_hz, "--frf: LOW:HIGH in Hz (default 0 to the highest mode computed)")
      ->delimiter(':')
      ->expected(2);
  cmd->add_option("--frf-points", settings->frf.points,
                  "--frf: evenly spaced frequencies (the natural frequencies inside the range are added)")
      ->check(CLI::Range(2, 1000000))
      ->capture_default_str();
  cmd->add_option("--base-motion", settings->frf.base_motion, "--frf: direction the supports move in: x, y or z (3-D)")
      ->capture_default_str();
  cmd->add_option("--force-at", settings->frf.force_at_m,
                  "--frf: X,Y(,Z) in metres, where a harmonic force of 1 N drives the part (its nearest node, off the "
                  "supports; the part may be free); the response is its receptance instead of the transmissibility")
      ->delimiter(',')
      ->expected(2, 3);
  cmd->add_option("--force-direction", settings->frf.force_direction,
                  "--frf with --force-at: direction of the force and of the response: x, y or z (3-D)")
      ->capture_default_str();
  cmd->add_option("--response-at", settings->frf.response_at_m,
                  "--frf: X,Y(,Z) in metres, the point whose motion is given (its nearest node; default the centre of "
                  "the grid's x-max face); once per --frf file, in the same order")
      ->delimiter(',')
      ->expected(2, 3);
  cmd->add_option("--damping", settings->frf.damping,
                  "--frf: modal damping ratio of every mode, or one per mode (as many as --modes, lowest first), "
                  "each in [0, 1)")
      ->delimiter(',')
      ->capture_default_str();
  cmd->add_option("--rayleigh", settings->frf.rayleigh,
                  "--frf: Rayleigh damping ALPHA,BETA instead: C = alpha M + beta K (alpha in 1/s, beta in s), so "
                  "mode i's ratio is alpha / (2 omega_i) + beta omega_i / 2")
      ->delimiter(',')
      ->expected(2);
  cmd->add_option("--mac-at", settings->mac_at,
                  "X,Y[,Z]:DIR, once per point: the modes compared with each other at these points (auto-MAC), to "
                  "plan where a test measures")
      ->take_all()
      ->expected(1)
      ->allow_extra_args(false);
  cmd->add_option("--write-ccx", settings->calculix_deck,
                  "Also write the identical mesh as a CalculiX *FREQUENCY input deck (run: ccx -i NAME); with --frf "
                  "(3-D; with --force-at also 2-D), a *STEADY STATE DYNAMICS deck of the same excitation");
  cmd->add_option("--vtu", settings->vtu_file, "Also write the mesh, materials and mode shapes for ParaView (.vtu)");
  cmd->add_option("--pictures", settings->pictures_dir, "Also draw each mode shape as a PNG into this directory");
  return [settings, cmd]() { return run_modes(*settings, *cmd); };
}

}  // namespace evovox::cli
