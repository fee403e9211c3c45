#pragma once
// Modal participation factors and effective modal masses: how strongly each mode answers a rigid
// motion of the supports (a shaker table, a launch), the table an engineer reads to know which
// modes a base excitation drives and whether the modes kept carry enough of the mass.
//
// For the M-normalised mode phi_i and the influence vector r_j of direction j (a unit translation
// along x, y or z, or a unit rotation about an axis through `origin_m`, on the free dofs):
//   participation factor  Gamma_ij = phi_i^T M r_j   (kg^(1/2); kg^(1/2) m for rotations)
//   effective modal mass  m_ij     = Gamma_ij^2      (kg; kg m^2 for rotations)
//   total                 m_j      = r_j^T M r_j     (mass, or moment of inertia, of the free dofs)
// Over all modes the effective masses of a direction add up to its total exactly. CalculiX
// prints the same table after *FREQUENCY ("EFFECTIVE MODAL MASS", rotations about the origin).

#include <array>
#include <span>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <Eigen/SparseCore>

#include "evovox/fem/blend.h"
#include "evovox/fem/mesh.h"
#include "evovox/fem/modal_model.h"
#include "evovox/materials/voxel_layout.h"

namespace evovox::fem {

enum class RigidMotion { kX, kY, kZ, kRotationX, kRotationY, kRotationZ };
// "x", "y", "z", "rx", "ry", "rz".
std::string_view to_string(RigidMotion motion);
// The motions a mesh can make: x, y and rz in 2-D (the plane), all six in 3-D.
std::vector<RigidMotion> rigid_motions(const Mesh& mesh);

struct ModalParticipation {
  std::vector<RigidMotion> motions;       // the columns below
  std::array<double, 3> origin_m{};       // the point rotations turn about (mesh frame)
  Eigen::MatrixXd participation_factors;  // modes x motions; the sign follows the mode's
  Eigen::MatrixXd effective_masses;       // modes x motions, Gamma^2
  Eigen::VectorXd totals;                 // per motion, r^T M r

  // effective_masses / totals: a column's sum is the share of the total these modes carry
  // (1 with every mode). A motion whose total is zero gives zeros.
  Eigen::MatrixXd fractions() const;
};

// From the assembled mass matrix over the free dofs (upper triangle stored, as
// ModalModel::assemble returns it), the map mesh dof -> free dof (-1 clamped) and mode shapes
// over all mesh dofs (one column per mode, node-major, M-normalised). Throws
// std::invalid_argument when the sizes do not fit together.
ModalParticipation modal_participation(const Mesh& mesh, const Eigen::SparseMatrix<double>& mass_upper,
                                       const std::vector<int>& free_dof_of, const Eigen::MatrixXd& mode_shapes,
                                       const std::array<double, 3>& origin_m = {0.0, 0.0, 0.0});

// The same for `modes`, the result of model.solve() of these materials or of this blend.
ModalParticipation modal_participation(const ModalModel& model, std::span<const MaterialIndex> voxel_materials,
                                       const ModalResult& modes, const std::array<double, 3>& origin_m = {0.0, 0.0, 0.0});
ModalParticipation modal_participation(const ModalModel& model, const MaterialBlend& blend, const ModalResult& modes,
                                       const std::array<double, 3>& origin_m = {0.0, 0.0, 0.0});

}  // namespace evovox::fem
