#pragma once
// Every mode of a small model from a dense generalized eigensolver, independent of evovox's
// Lanczos: the reference of the completeness and superposition tests. Header-only, so the
// fixtures library stays on the materials layer; only suites that link evovox::fem include it.

#include <Eigen/Eigenvalues>

#include "evovox/fem/modal_model.h"

namespace evovox::test {

// The assembled K and M (dense, both triangles), and every mode as a ModalResult over the mesh's
// dofs (clamped dofs zero, M-normalised, ascending; none marked rigid).
struct DenseModes {
  Eigen::MatrixXd stiffness;
  Eigen::MatrixXd mass;
  fem::ModalResult modes;
};

inline DenseModes dense_modes(const fem::ModalModel& model, const fem::ModalModel::Matrices& matrices) {
  DenseModes result;
  result.stiffness = Eigen::MatrixXd(matrices.stiffness).selfadjointView<Eigen::Upper>();
  result.mass = Eigen::MatrixXd(matrices.mass).selfadjointView<Eigen::Upper>();
  const Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> solver(result.stiffness, result.mass);
  if (solver.info() != Eigen::Success) return result;  // no modes: the caller's checks fail
  const Eigen::VectorXd& lambda = solver.eigenvalues();
  result.modes.status = fem::ModalStatus::kConverged;
  result.modes.eigenvalues.assign(lambda.data(), lambda.data() + lambda.size());
  result.modes.rigid_body.assign(result.modes.eigenvalues.size(), false);
  result.modes.mode_shapes =
      Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(model.mesh().dof_count()), result.stiffness.cols());
  for (std::size_t dof = 0; dof < matrices.free_dof_of.size(); ++dof) {
    const int f = matrices.free_dof_of[dof];
    if (f >= 0) result.modes.mode_shapes.row(static_cast<Eigen::Index>(dof)) = solver.eigenvectors().row(f);
  }
  return result;
}

}  // namespace evovox::test
