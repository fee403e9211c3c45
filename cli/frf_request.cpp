#include "frf_request.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <sstream>

#include "evovox/fem/base_excitation.h"
#include "evovox/fem/forced_response.h"
#include "evovox/materials/input_error.h"

namespace evovox::cli {
namespace {

// A translation of the mesh named `name` (x, y, or z in 3-D), or an InputError naming `option`.
fem::RigidMotion translation(const std::string& name, const fem::Mesh& mesh, const std::string& option) {
  for (const fem::RigidMotion m : {fem::RigidMotion::kX, fem::RigidMotion::kY, fem::RigidMotion::kZ}) {
    if (m == fem::RigidMotion::kZ && mesh.dimension != 3) continue;
    if (std::string(fem::to_string(m)) == name) return m;
  }
  throw InputError(option + " = '" + name + "': allowed x, y" +
                   (mesh.dimension == 3 ? ", z" : " (a 2-D part moves in its plane)"));
}

// The node a point option names: X,Y(,Z) in metres (`fallback` when not given), within one voxel
// edge of the part; an InputError naming `option` otherwise.
std::size_t node_at(const std::vector<double>& given_m, const std::array<double, 3>& fallback_m, const fem::Mesh& mesh,
                    const std::string& option) {
  std::array<double, 3> at = fallback_m;
  if (!given_m.empty()) {
    if (given_m.size() != static_cast<std::size_t>(mesh.dimension)) {
      throw InputError(option + ": " + std::to_string(mesh.dimension) + " coordinates (metres) for a " +
                       std::to_string(mesh.dimension) + "-D part, got " + std::to_string(given_m.size()));
    }
    for (std::size_t c = 0; c < given_m.size(); ++c) {
      if (!std::isfinite(given_m[c])) throw InputError(option + ": coordinates are finite numbers (metres)");
      at[c] = given_m[c];
    }
  }
  const std::size_t node = fem::nearest_node(mesh, at);
  const auto& p = mesh.node_positions_m[node];
  const double distance = std::hypot(p[0] - at[0], p[1] - at[1], p[2] - at[2]);
  if (!(distance <= mesh.voxel_size_m)) {
    std::ostringstream where;
    where << option << " " << at[0] << "," << at[1];
    if (mesh.dimension == 3) where << "," << at[2];
    where << " lies " << distance << " m from the part's nearest node (allowed: within one voxel edge, "
          << mesh.voxel_size_m << " m)";
    throw InputError(where.str());
  }
  return node;
}

}  // namespace

FrfRequest prepare_frf(const FrfSettings& s, const fem::Mesh& mesh, const std::vector<char>& clamped_nodes,
                       int mode_count, std::size_t files) {
  FrfRequest request;
  request.force = !s.force_at_m.empty();
  request.free_part = std::find(clamped_nodes.begin(), clamped_nodes.end(), char{1}) == clamped_nodes.end();
  if (!request.force && request.free_part) {
    throw InputError("--frf: the part is free (--clamp none), so there are no supports to move; clamp it where it is "
                     "mounted, or drive it with a force (--force-at)");
  }
  request.direction = request.force ? translation(s.force_direction, mesh, "--force-direction")
                                    : translation(s.base_motion, mesh, "--base-motion");
  if (!s.rayleigh.empty()) {
    if (s.rayleigh.size() != 2) throw InputError("--rayleigh: ALPHA,BETA (1/s and s)");
    request.damping = fem::ModalDamping::proportional(s.rayleigh[0], s.rayleigh[1]);
  } else if (s.damping.size() == 1) {
    request.damping = fem::ModalDamping::uniform(s.damping[0]);
  } else {
    request.damping = fem::ModalDamping::per_mode_ratios(s.damping);
  }
  std::string why;
  if (!request.damping.IsValid(static_cast<std::size_t>(mode_count), &why)) {
    if (!s.rayleigh.empty()) throw InputError("--rayleigh: " + why);
    // A list's length is checked against the modes asked for: say where that number came from.
    if (s.damping.size() > 1) why += " (--modes " + std::to_string(mode_count) + ")";
    throw InputError("--damping: " + why);
  }
  const GridSize g = mesh.voxel_grid;
  const double h = mesh.voxel_size_m;
  const std::array<double, 3> free_end{g.nx * h, 0.5 * g.ny * h, mesh.dimension == 3 ? 0.5 * g.nz * h : 0.0};
  const auto dimension = static_cast<std::size_t>(mesh.dimension);
  const auto component = static_cast<std::size_t>(request.direction);
  // One point per file, in the order given; a single file may take the default point.
  if (s.response_at_m.size() != files && !(files == 1 && s.response_at_m.empty())) {
    throw InputError("--response-at is given " + std::to_string(s.response_at_m.size()) + " times for " +
                     std::to_string(files) + " --frf files (allowed: one point per file, in the same order)");
  }
  std::vector<std::pair<std::size_t, std::string>> nodes;  // to check against the supports
  for (std::size_t i = 0; i < std::max<std::size_t>(s.response_at_m.size(), 1); ++i) {
    const std::vector<double> none;
    const std::size_t node = node_at(s.response_at_m.empty() ? none : s.response_at_m[i], free_end, mesh, "--response-at");
    request.responses.push_back({node * dimension + component, mesh.node_positions_m[node]});
    nodes.emplace_back(node, "--response-at");
  }
  if (request.force) {
    const std::size_t force = node_at(s.force_at_m, free_end, mesh, "--force-at");
    request.force_node_m = mesh.node_positions_m[force];
    request.force_dof = force * dimension + component;
    nodes.emplace(nodes.begin(), force, "--force-at");
    // A support neither takes a force nor moves: the response would be zero by construction.
    for (const auto& [node, option] : nodes) {
      if (clamped_nodes[node] != 0) {
        const auto& p = mesh.node_positions_m[node];
        std::ostringstream why;
        why << option << ": the nearest node (" << p[0] << ", " << p[1] << ", " << p[2]
            << ") m is clamped, and a clamped node neither takes a force nor moves; choose a point off the supports";
        throw InputError(why.str());
      }
    }
  }
  if (!s.range_hz.empty()) {
    if (s.range_hz.size() != 2 || !(s.range_hz[0] >= 0.0) || !(s.range_hz[1] > s.range_hz[0]) ||
        !std::isfinite(s.range_hz[1])) {
      throw InputError("--frf-range: LOW:HIGH in Hz with 0 <= LOW < HIGH");
    }
    request.range_hz = std::array<double, 2>{s.range_hz[0], s.range_hz[1]};
  }
  return request;
}

std::string damping_description(const fem::ModalDamping& damping) {
  std::ostringstream out;
  if (damping.rayleigh) {
    out << "Rayleigh damping alpha " << damping.alpha_per_s << " 1/s, beta " << damping.beta_s << " s";
  } else if (!damping.per_mode.empty()) {
    out << "damping ratios";
    for (std::size_t i = 0; i < damping.per_mode.size(); ++i) out << (i == 0 ? " " : ", ") << damping.per_mode[i];
    out << " per mode";
  } else {
    out << "damping ratio " << damping.ratio;
  }
  return out.str();
}

std::optional<std::array<double, 2>> FrfRequest::range(const std::vector<double>& natural_hz) const {
  if (range_hz) return range_hz;
  if (natural_hz.empty() || !(natural_hz.back() > 0.0)) return std::nullopt;
  return std::array<double, 2>{0.0, natural_hz.back()};
}

std::vector<double> FrfRequest::frequencies(const std::vector<double>& natural_hz, int points) const {
  const auto r = range(natural_hz);
  if (!r) return {};
  const double low = (*r)[0], high = (*r)[1];
  std::vector<double> f;
  // A free part's response at 0 Hz is infinite (its mass line): the grid then starts one step up.
  const bool skip_zero = free_part && low == 0.0;
  for (int k = 0; k < points; ++k) {
    f.push_back(skip_zero ? high * (k + 1) / points : low + (high - low) * k / (points - 1));
  }
  for (const double natural : natural_hz) {
    if (natural > low && natural < high) f.push_back(natural);
  }
  std::sort(f.begin(), f.end());
  f.erase(std::unique(f.begin(), f.end()), f.end());
  return f;
}

std::vector<std::complex<double>> frf_response(const FrfRequest& request, std::size_t index, const fem::Mesh& mesh,
                                               const fem::ModalResult& modes,
                                               const std::optional<fem::ModalParticipation>& participation,
                                               const std::vector<double>& frequencies_hz) {
  const std::size_t response_dof = request.responses.at(index).dof;
  if (request.force) {
    return fem::receptance(mesh, modes, response_dof, request.force_dof, frequencies_hz,
                           fem::ForcedResponseOptions{.damping = request.damping});
  }
  fem::BaseExcitationOptions options;
  options.direction = request.direction;
  options.damping = request.damping;
  return fem::base_transmissibility(mesh, modes, participation.value(), response_dof, frequencies_hz, options);
}

std::string frf_csv(const FrfRequest& request, const std::vector<double>& frequencies_hz,
                    const std::vector<std::complex<double>>& response) {
  std::string out = request.force
                        ? "frequency_hz,magnitude_m_per_n,phase_deg,real_m_per_n,imag_m_per_n,accelerance_m_per_s2_per_n\n"
                        : "frequency_hz,magnitude,phase_deg,real,imag\n";
  char line[200];
  for (std::size_t k = 0; k < response.size(); ++k) {
    const std::complex<double> v = response[k];
    std::snprintf(line, sizeof line, "%.9g,%.9g,%.6f,%.9g,%.9g", frequencies_hz[k], std::abs(v),
                  std::arg(v) * 180.0 / std::numbers::pi, v.real(), v.imag());
    out += line;
    if (request.force) {
      const double omega = 2.0 * std::numbers::pi * frequencies_hz[k];
      std::snprintf(line, sizeof line, ",%.9g", omega * omega * std::abs(v));
      out += line;
    }
    out += "\n";
  }
  return out;
}

std::size_t frf_peak(const FrfRequest& request, const std::vector<double>& frequencies_hz,
                     const std::vector<std::complex<double>>& response) {
  std::size_t peak = 0;
  double largest = -1.0;
  for (std::size_t k = 0; k < response.size(); ++k) {
    const double omega = 2.0 * std::numbers::pi * frequencies_hz[k];
    const double value = request.force ? omega * omega * std::abs(response[k]) : std::abs(response[k]);
    if (value > largest) {
      largest = value;
      peak = k;
    }
  }
  return peak;
}

}  // namespace evovox::cli
