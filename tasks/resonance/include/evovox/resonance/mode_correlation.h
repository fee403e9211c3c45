#pragma once
// Test-analysis correlation: which of the model's modes each measured mode is, told by its
// shape. A hammer test with the response measured at several points (modal-fit over several
// responses) gives each mode's shape there; the model's modes, read at the same points and
// directions, are compared with them by the modal assurance criterion (fem/mac.h, in its complex
// form: a measured shape need not be real). Frequencies alone pair modes wrongly when the
// materials are off by several per cent, as modes of different kinds (bending, axial) move by
// different amounts: on the seed's beam with stiff skins printed with a soft material 12 %
// stiffer and a stiff one 7 % softer than nominal, the nominal model's nearest mode to the
// printed mode 8 is mode 9 (examples/ex10_hammer_test.cpp).
//
// The points also say how well they can tell modes apart: the model's modes compared with each
// other at the points (the auto-MAC). Two model modes that look alike there (a large
// off-diagonal auto-MAC) cannot be told apart by any measurement at those points: more points,
// or other directions, are needed.

#include <array>
#include <complex>
#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "evovox/fem/mesh.h"
#include "evovox/fem/modal_model.h"

namespace evovox::resonance {

// A point and direction the response was measured at.
struct MeasurementPoint {
  std::array<double, 3> position_m{};  // z 0 on a 2-D part
  int direction = 1;                   // 0 x, 1 y, 2 z
};

struct MeasuredMode {
  double frequency_hz = 0.0;
  std::vector<std::complex<double>> shape;  // at each point, in the order of MeasuredShapes::points
};

struct MeasuredShapes {
  std::vector<MeasurementPoint> points;
  std::vector<MeasuredMode> modes;  // ascending in frequency
  std::string origin;               // the file, for messages
};

// Reads the table `evovox modal-fit --shapes` writes (CSV with a header; columns by name, any
// case): peak (the measured mode's number), frequency_hz, x_m, y_m, z_m (optional: 0), direction
// (x, y or z), modal_constant_real_per_kg and modal_constant_imag_per_kg (optional: 0); other
// columns are ignored. One row per mode and point; every mode at the same points, and one
// frequency per mode. Throws InputError naming the file, the line and the column otherwise, and
// when there are fewer than two points (one value has no shape).
MeasuredShapes load_measured_shapes(const std::filesystem::path& path);
MeasuredShapes parse_measured_shapes(const std::string& text, const std::string& origin);

struct ModeCorrelationOptions {
  // A measured mode is paired with a model mode only when their MAC reaches this: 0.9 is the
  // usual threshold of "the same mode" in test-analysis correlation. Allowed: (0, 1].
  double min_mac = 0.9;
  bool IsValid(std::string* error) const;  // the message names --min-mac
};

struct ModePair {
  std::size_t measured = 0;  // index into MeasuredShapes::modes
  int model_mode = 0;        // 1 = the model's lowest
  double mac = 0.0;
  double measured_hz = 0.0, model_hz = 0.0;
};

// The model's modes compared with each other at a set of points: how well a test measuring
// there could tell them apart (pre-test analysis: choosing where to put the accelerometer).
struct AutoMac {
  Eigen::MatrixXd mac;  // model modes x model modes, unit diagonal
  // The largest off-diagonal entry, and its two modes (1-based; 0, 0 with fewer than two modes).
  // Near 1, no measurement at the points tells the two apart.
  double largest = 0.0;
  std::array<int, 2> most_alike_modes{0, 0};
};

// The mesh dof of each point: its nearest node's, along its direction. The node must lie
// within one voxel edge, and a 2-D part moves in x and y only: InputError naming `origin` and
// the point otherwise (so points can be checked before a long solve).
std::vector<std::size_t> measurement_dofs(const std::vector<MeasurementPoint>& points, const fem::Mesh& mesh,
                                          const std::string& origin);
// The model's `modes` at those dofs: one row per point, one column per mode.
Eigen::MatrixXd mode_shapes_at(const std::vector<std::size_t>& dofs, const fem::ModalResult& modes);
AutoMac auto_mac(const Eigen::MatrixXd& shapes_at_points);
// The same for measured shapes (complex modal constants; one row per point, one column per
// mode): off-diagonal entries near 1 say the points measured cannot tell two of the test's
// modes apart (too few points, or in the wrong places), whatever the model.
AutoMac auto_mac(const Eigen::MatrixXcd& shapes_at_points);

struct ModeCorrelation {
  Eigen::MatrixXd mac;  // measured modes x model modes
  AutoMac model;        // the model's modes at the points
  // Pairs, by the largest MAC first, each measured and each model mode at most once, every MAC
  // at least min_mac; in the order of the model's modes.
  std::vector<ModePair> pairs;
  std::vector<std::size_t> unpaired;     // measured modes with no model mode alike enough
};

// The model's modes `modes` (of `mesh`) at the points of `shapes` (measurement_dofs: InputError
// naming the shapes' origin for a point off the part), compared with the measured ones.
ModeCorrelation correlate_modes(const MeasuredShapes& shapes, const fem::Mesh& mesh, const fem::ModalResult& modes,
                                const ModeCorrelationOptions& options);

}  // namespace evovox::resonance
