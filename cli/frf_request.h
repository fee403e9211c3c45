#pragma once
// evovox modes --frf: the inputs of a frequency response (base excitation, or a point force with
// --force-at), checked against the mesh before the solve, and the response computed from its
// modes after it.

#include <array>
#include <complex>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "evovox/fem/mesh.h"
#include "evovox/fem/modal_damping.h"
#include "evovox/fem/modal_model.h"
#include "evovox/fem/modal_participation.h"

namespace evovox::cli {

// What the options say, as given.
struct FrfSettings {
  std::vector<double> range_hz;       // LOW:HIGH; default 0 (or just above, for a free part) to the highest mode
  int points = 1000;
  std::string base_motion = "y";
  std::vector<double> force_at_m;     // empty: base excitation
  std::string force_direction = "y";
  // X,Y(,Z) of each response, one per --frf file in order; none: one response at the centre of
  // the grid's x-max face.
  std::vector<std::vector<double>> response_at_m;
  std::vector<double> damping{0.02};   // one ratio for every mode, or one per mode
  std::vector<double> rayleigh;        // ALPHA,BETA (1/s, s) instead of --damping
};

// Where one response is read: a node's motion along the request's direction.
struct FrfResponsePoint {
  std::size_t dof = 0;
  std::array<double, 3> node_m{};
};

struct FrfRequest {
  bool force = false;  // a point force at force_node; else the supports move
  fem::RigidMotion direction = fem::RigidMotion::kY;  // of the base motion or the force (and the response)
  fem::ModalDamping damping;
  bool free_part = false;  // no supports: rigid-body modes, so 0 Hz is left out
  std::vector<FrfResponsePoint> responses;  // one per --frf file, in order
  std::size_t force_dof = 0;
  std::array<double, 3> force_node_m{};
  std::optional<std::array<double, 2>> range_hz;  // --frf-range; else from the solve

  // The frequencies to evaluate: `points` evenly spaced over the range (--frf-range, else 0 to
  // the highest natural frequency; a free part's from range / points up, as its response at 0 Hz
  // is infinite), plus the natural frequencies inside it, so that no resonance falls between
  // points. Empty when the solve gave no frequencies and no range was given.
  std::vector<double> frequencies(const std::vector<double>& natural_hz, int points) const;
  std::optional<std::array<double, 2>> range(const std::vector<double>& natural_hz) const;
};

// Throws InputError naming the option when the settings do not fit the mesh or the `mode_count`
// modes asked for (a direction it cannot move in, a point off the part or on a support, base
// excitation of a free part, a damping ratio per mode for another number of modes, another
// number of --response-at points than the `files` to write, ...).
FrfRequest prepare_frf(const FrfSettings& s, const fem::Mesh& mesh, const std::vector<char>& clamped_nodes,
                       int mode_count, std::size_t files);

// How the damping reads in a report: "damping ratio 0.02", "damping ratios 0.01, ... per mode",
// "Rayleigh damping alpha A 1/s, beta B s".
std::string damping_description(const fem::ModalDamping& damping);

// Response `index` at `frequencies_hz`: the transmissibility (base) or the receptance in m/N (force).
std::vector<std::complex<double>> frf_response(const FrfRequest& request, std::size_t index, const fem::Mesh& mesh,
                                               const fem::ModalResult& modes,
                                               const std::optional<fem::ModalParticipation>& participation,
                                               const std::vector<double>& frequencies_hz);

// The CSV --frf writes (docs/file-formats.md): magnitude, phase, real and imaginary parts, and
// for a force the accelerance's magnitude too.
std::string frf_csv(const FrfRequest& request, const std::vector<double>& frequencies_hz,
                    const std::vector<std::complex<double>>& response);

// The index of the figure a user looks for first: the largest |T| (base), the largest
// accelerance omega^2 |H| (force: the receptance of a free part grows without bound towards 0 Hz).
std::size_t frf_peak(const FrfRequest& request, const std::vector<double>& frequencies_hz,
                     const std::vector<std::complex<double>>& response);

}  // namespace evovox::cli
