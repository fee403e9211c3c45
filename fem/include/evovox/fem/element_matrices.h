#pragma once
// Stiffness and consistent mass matrices of one cubic element, integrated with the full Gauss
// rule (2 points per direction for Q4/H8, 3 for Q8/H20).

#include <Eigen/Core>

#include "evovox/fem/element.h"
#include "evovox/materials/material.h"

namespace evovox::fem {

struct ElementMatrices {
  // Degrees of freedom are node-major: local node a, component c -> a * dimension + c.
  Eigen::MatrixXd stiffness;  // N/m
  Eigen::MatrixXd mass;       // kg
};

// Isotropic elasticity matrix (Voigt order xx, yy, [zz,] xy, [yz, xz]; engineering shear).
Eigen::MatrixXd elasticity_matrix(int dimension, PlaneModel plane_model, double youngs_modulus_pa,
                                  double poisson_ratio);

// Matrices of an element with edge length `edge_m` (a square of thickness `thickness_m` in 2-D,
// a cube in 3-D; `thickness_m` is ignored in 3-D).
ElementMatrices cube_element_matrices(ElementType type, PlaneModel plane_model, double edge_m,
                                      double thickness_m, const Material& material);

}  // namespace evovox::fem
