#include "evovox/fem/element_matrices.h"

#include <cassert>

namespace evovox::fem {

Eigen::MatrixXd elasticity_matrix(int dimension, PlaneModel plane_model, double E, double nu) {
  if (dimension == 2) {
    Eigen::MatrixXd D = Eigen::MatrixXd::Zero(3, 3);
    if (plane_model == PlaneModel::kPlaneStress) {
      const double c = E / (1.0 - nu * nu);
      D << c, c * nu, 0.0, c * nu, c, 0.0, 0.0, 0.0, c * (1.0 - nu) / 2.0;
    } else {
      const double c = E / ((1.0 + nu) * (1.0 - 2.0 * nu));
      D << c * (1.0 - nu), c * nu, 0.0, c * nu, c * (1.0 - nu), 0.0, 0.0, 0.0, c * (1.0 - 2.0 * nu) / 2.0;
    }
    return D;
  }
  assert(dimension == 3);
  Eigen::MatrixXd D = Eigen::MatrixXd::Zero(6, 6);
  const double lambda = E * nu / ((1.0 + nu) * (1.0 - 2.0 * nu));
  const double mu = E / (2.0 * (1.0 + nu));
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) D(i, j) = lambda;
    D(i, i) = lambda + 2.0 * mu;
    D(3 + i, 3 + i) = mu;
  }
  return D;
}

ElementMatrices cube_element_matrices(ElementType type, PlaneModel plane_model, double edge_m, double thickness_m,
                                      const Material& material) {
  const int d = spatial_dimension(type);
  const int n = nodes_per_element(type);
  const int dofs = n * d;
  const int strains = d == 2 ? 3 : 6;
  const Eigen::MatrixXd D = elasticity_matrix(d, plane_model, material.youngs_modulus_pa, material.poisson_ratio);
  const GaussRule1d rule = gauss_legendre(is_quadratic(type) ? 3 : 2);
  // Every element is an axis-aligned cube: x = x0 + xi * h / 2, so dxi/dx = 2 / h everywhere.
  const double inverse_jacobian = 2.0 / edge_m;
  const double det_jacobian = d == 2 ? (edge_m / 2.0) * (edge_m / 2.0) : (edge_m / 2.0) * (edge_m / 2.0) * (edge_m / 2.0);
  const double out_of_plane = d == 2 ? thickness_m : 1.0;

  ElementMatrices result{Eigen::MatrixXd::Zero(dofs, dofs), Eigen::MatrixXd::Zero(dofs, dofs)};
  std::array<double, kMaxElementNodes> N{};
  std::array<std::array<double, 3>, kMaxElementNodes> dN{};
  Eigen::MatrixXd B = Eigen::MatrixXd::Zero(strains, dofs);
  Eigen::MatrixXd Nmat = Eigen::MatrixXd::Zero(d, dofs);
  const int nz = d == 3 ? rule.count : 1;
  for (int i = 0; i < rule.count; ++i) {
    for (int j = 0; j < rule.count; ++j) {
      for (int k = 0; k < nz; ++k) {
        const std::array<double, 3> xi{rule.points[i], rule.points[j], d == 3 ? rule.points[k] : 0.0};
        const double weight = rule.weights[i] * rule.weights[j] * (d == 3 ? rule.weights[k] : 1.0) * det_jacobian *
                              out_of_plane;
        evaluate_shape_functions(type, xi, N, dN);
        B.setZero();
        Nmat.setZero();
        for (int a = 0; a < n; ++a) {
          const double gx = dN[a][0] * inverse_jacobian;
          const double gy = dN[a][1] * inverse_jacobian;
          const double gz = dN[a][2] * inverse_jacobian;
          const int c = a * d;
          if (d == 2) {
            B(0, c) = gx;
            B(1, c + 1) = gy;
            B(2, c) = gy;
            B(2, c + 1) = gx;
          } else {
            B(0, c) = gx;
            B(1, c + 1) = gy;
            B(2, c + 2) = gz;
            B(3, c) = gy;
            B(3, c + 1) = gx;
            B(4, c + 1) = gz;
            B(4, c + 2) = gy;
            B(5, c) = gz;
            B(5, c + 2) = gx;
          }
          for (int comp = 0; comp < d; ++comp) Nmat(comp, c + comp) = N[a];
        }
        result.stiffness.noalias() += weight * (B.transpose() * D * B);
        result.mass.noalias() += (weight * material.density_kg_per_m3) * (Nmat.transpose() * Nmat);
      }
    }
  }
  // Symmetrise away round-off so that upper and lower triangles agree exactly.
  result.stiffness = 0.5 * (result.stiffness + result.stiffness.transpose()).eval();
  result.mass = 0.5 * (result.mass + result.mass.transpose()).eval();
  return result;
}

}  // namespace evovox::fem
