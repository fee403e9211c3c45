#include "evovox/fem/modal_participation.h"

#include <stdexcept>
#include <string>

namespace evovox::fem {

std::string_view to_string(RigidMotion motion) {
  switch (motion) {
    case RigidMotion::kX: return "x";
    case RigidMotion::kY: return "y";
    case RigidMotion::kZ: return "z";
    case RigidMotion::kRotationX: return "rx";
    case RigidMotion::kRotationY: return "ry";
    case RigidMotion::kRotationZ: return "rz";
  }
  return "unknown";
}

std::vector<RigidMotion> rigid_motions(const Mesh& mesh) {
  if (mesh.dimension == 2) return {RigidMotion::kX, RigidMotion::kY, RigidMotion::kRotationZ};
  return {RigidMotion::kX, RigidMotion::kY, RigidMotion::kZ,
          RigidMotion::kRotationX, RigidMotion::kRotationY, RigidMotion::kRotationZ};
}

namespace {

// The displacement of a point at `d` (from the origin) under a unit motion: e_j for a
// translation, e_j x d for a rotation.
std::array<double, 3> unit_motion(RigidMotion motion, const std::array<double, 3>& d) {
  switch (motion) {
    case RigidMotion::kX: return {1.0, 0.0, 0.0};
    case RigidMotion::kY: return {0.0, 1.0, 0.0};
    case RigidMotion::kZ: return {0.0, 0.0, 1.0};
    case RigidMotion::kRotationX: return {0.0, -d[2], d[1]};
    case RigidMotion::kRotationY: return {d[2], 0.0, -d[0]};
    case RigidMotion::kRotationZ: return {-d[1], d[0], 0.0};
  }
  return {0.0, 0.0, 0.0};
}

}  // namespace

Eigen::MatrixXd ModalParticipation::fractions() const {
  Eigen::MatrixXd result = Eigen::MatrixXd::Zero(effective_masses.rows(), effective_masses.cols());
  for (Eigen::Index j = 0; j < effective_masses.cols(); ++j) {
    if (totals[j] > 0.0) result.col(j) = effective_masses.col(j) / totals[j];
  }
  return result;
}

ModalParticipation modal_participation(const Mesh& mesh, const Eigen::SparseMatrix<double>& mass_upper,
                                       const std::vector<int>& free_dof_of, const Eigen::MatrixXd& mode_shapes,
                                       const std::array<double, 3>& origin_m) {
  const int d = mesh.dimension;
  const auto dofs = static_cast<Eigen::Index>(mesh.dof_count());
  if (static_cast<Eigen::Index>(free_dof_of.size()) != dofs || mode_shapes.rows() != dofs) {
    throw std::invalid_argument("modal_participation: the dof map (" + std::to_string(free_dof_of.size()) +
                                ") or the mode shapes (" + std::to_string(mode_shapes.rows()) +
                                " rows) do not cover the mesh's " + std::to_string(dofs) + " dofs");
  }
  const Eigen::Index free = mass_upper.rows();
  if (mass_upper.cols() != free) throw std::invalid_argument("modal_participation: the mass matrix is not square");

  ModalParticipation result;
  result.motions = rigid_motions(mesh);
  result.origin_m = origin_m;
  const auto motions = static_cast<Eigen::Index>(result.motions.size());

  // Influence vectors and mode shapes restricted to the free dofs.
  Eigen::MatrixXd influence = Eigen::MatrixXd::Zero(free, motions);
  Eigen::MatrixXd phi = Eigen::MatrixXd::Zero(free, mode_shapes.cols());
  for (std::size_t node = 0; node < mesh.node_count(); ++node) {
    const auto& p = mesh.node_positions_m[node];
    const std::array<double, 3> from_origin{p[0] - origin_m[0], p[1] - origin_m[1], p[2] - origin_m[2]};
    for (int c = 0; c < d; ++c) {
      const std::size_t dof = node * static_cast<std::size_t>(d) + static_cast<std::size_t>(c);
      const int f = free_dof_of[dof];
      if (f < 0) continue;
      if (f >= free) throw std::invalid_argument("modal_participation: the dof map points outside the mass matrix");
      for (Eigen::Index j = 0; j < motions; ++j) {
        influence(f, j) = unit_motion(result.motions[static_cast<std::size_t>(j)], from_origin)[static_cast<std::size_t>(c)];
      }
      phi.row(f) = mode_shapes.row(static_cast<Eigen::Index>(dof));
    }
  }
  const Eigen::MatrixXd m_influence = mass_upper.selfadjointView<Eigen::Upper>() * influence;
  result.participation_factors = phi.transpose() * m_influence;
  result.effective_masses = result.participation_factors.array().square().matrix();
  result.totals = (influence.array() * m_influence.array()).colwise().sum().transpose();
  return result;
}

namespace {

void check_modes(const ModalModel& model, const ModalResult& modes) {
  if (modes.mode_shapes.rows() != static_cast<Eigen::Index>(model.mesh().dof_count()) ||
      modes.mode_shapes.cols() != static_cast<Eigen::Index>(modes.eigenvalues.size())) {
    throw std::invalid_argument("modal_participation: the modes do not belong to this model");
  }
}

}  // namespace

ModalParticipation modal_participation(const ModalModel& model, std::span<const MaterialIndex> voxel_materials,
                                       const ModalResult& modes, const std::array<double, 3>& origin_m) {
  check_modes(model, modes);
  const ModalModel::Matrices matrices = model.assemble(voxel_materials);
  return modal_participation(model.mesh(), matrices.mass, matrices.free_dof_of, modes.mode_shapes, origin_m);
}

ModalParticipation modal_participation(const ModalModel& model, const MaterialBlend& blend, const ModalResult& modes,
                                       const std::array<double, 3>& origin_m) {
  check_modes(model, modes);
  const ModalModel::Matrices matrices = model.assemble(blend);
  return modal_participation(model.mesh(), matrices.mass, matrices.free_dof_of, modes.mode_shapes, origin_m);
}

}  // namespace evovox::fem
