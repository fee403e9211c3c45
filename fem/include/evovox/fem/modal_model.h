#pragma once
// The modal solve K phi = lambda M phi of a voxel structure whose envelope, mesh and boundary
// conditions are fixed while the material of each voxel changes: the hot path of every
// optimizer.
//
// Construction does everything that does not depend on materials: the mesh, the element
// matrices of each library material (all elements of a uniform grid share one geometry), the
// sparsity pattern, the scatter map from element entries to matrix slots and the symbolic
// factorization. solve() then only scatters values, factorizes numerically and iterates.
// One ModalModel per thread: solve() mutates internal workspaces.

#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/SparseCore>

#include "evovox/fem/blend.h"
#include "evovox/fem/boundary_conditions.h"
#include "evovox/fem/mesh.h"
#include "evovox/fem/factorization.h"
#include "evovox/materials/material_library.h"
#include "evovox/materials/voxel_layout.h"

namespace evovox::fem {

struct ModalOptions {
  // How many of the lowest modes to return.
  int mode_count = 10;
  // Each returned mode must reach ||K phi - lambda M phi|| / (lambda ||M phi||) below this
  // (the seed's Elmer runs used 1e-8).
  double residual_tolerance = 1e-8;
  // ...or a backward error ||K phi - lambda M phi|| / ((||K||_1 + lambda ||M||_1) ||phi||) below
  // this. Rounding alone leaves a residual of about eps ||K|| ||phi||, so the relative residual
  // of a low mode of a slender or finely meshed part cannot go below about
  // eps * omega_max^2 / lambda (1e-7 for a 200x4 cantilever's first mode): such a mode is as
  // accurate as double precision allows and is accepted.
  double backward_error_tolerance = 1e-15;
  // Modes iterated on beyond mode_count but not returned, so that a requested count that
  // splits a cluster of close eigenvalues does not lose one of them.
  int guard_modes = 1;
  // Lanczos basis size; 0 picks one from the wanted count (about twice it), which measured
  // fastest on the seed's beam.
  int lanczos_vectors = 0;
  // Restarts of the implicitly restarted Lanczos iteration before giving up.
  int max_restarts = 100;
  // Convergence tolerance of the Lanczos Ritz estimates (relative, in the shift-inverted
  // spectrum). Looser than residual_tolerance: a Rayleigh-Ritz refinement step that follows
  // removes the high-frequency error the estimate does not see.
  double lanczos_tolerance = 1e-9;
  // Rayleigh-Ritz refinement steps (one block solve each) allowed to meet residual_tolerance.
  // Usually none is needed; a mode close to the first unwanted one (the 10th mode of a small
  // all-stiff 12x3 beam, say) converges slowly and may need several.
  int max_refinement_steps = 10;
  // Free (unclamped) structures have zero-frequency rigid-body modes. By default they are
  // reported like any other mode (frequency ~0 Hz); with this flag they are skipped and
  // mode_count elastic modes are returned instead.
  bool skip_rigid_body_modes = false;
  // An eigenvalue below this fraction of the largest diagonal ratio K_ii / M_ii (a bound on the
  // spectrum) counts as a rigid-body mode.
  double rigid_body_fraction = 1e-10;
  // Verify that no eigenvalue was missed: factorize K - s M with s between the last returned
  // and the next eigenvalue and count negative pivots (costs one extra LDL^T factorization).
  bool verify_with_sturm_count = false;
  // A layout made of several face-disconnected pieces usually has floating pieces and
  // spurious modes; refuse it unless this is set.
  bool allow_disconnected = false;
  // Factorization method. kAuto: evovox's supernodal kernel for 2-D models, CHOLMOD's
  // supernodal (BLAS) factorization for 3-D ones: each measured fastest (docs/performance.md).
  FactorizationOptions::Method factorization = FactorizationOptions::Method::kAuto;
  // Fill-reducing ordering of the free dofs, found once per model (kAmd, kMetis or
  // kAmdOrMetis; not kNatural). Unset: AMD for 2-D models, kAmdOrMetis for 3-D ones, where METIS
  // made the factor 7-24 % smaller and a solve 1.1-2.2 times faster; on 2-D meshes AMD's factor
  // was the smaller and METIS only added analysis time (docs/performance.md).
  std::optional<FactorizationOptions::Ordering> ordering = std::nullopt;
  // The most memory one model may take, in bytes (estimated_modal_model_bytes, checked before
  // anything is allocated); 0: the machine's physical memory.
  std::size_t max_memory_bytes = 0;

  bool IsValid(std::string* error) const;

  // The settings for callers that use only the frequencies, such as the optimizers' fitness:
  // a Lanczos tolerance of 1e-5 and a relative residual of 1e-4 instead of 1e-9 and 1e-8. An
  // eigenvalue's error is of the order of its squared residual times lambda over the gap to
  // its neighbour, so the frequencies stay within about 1e-8 of the default solve (measured: at
  // most 4e-10 relative on 32 evolved 40x10 layouts), while the iteration needs about 4-6 fewer
  // solves and no refinement step (docs/performance.md). Mode shapes are then accurate to about
  // 1e-3 only: use the defaults for shapes that are exported or compared.
  static ModalOptions FrequenciesOnly();
};

enum class ModalStatus {
  kConverged,            // every returned mode meets residual_tolerance
  kNotConverged,         // iteration limit reached; modes returned with their residuals
  kFactorizationFailed,  // K - sigma M could not be factorized
  kMissedEigenvalue,     // the Sturm count disagrees with the number of modes found
  kInvalidMaterials,     // a voxel of the envelope has no material or an unknown index
};
std::string_view to_string(ModalStatus status);

struct ModalResult {
  ModalStatus status = ModalStatus::kNotConverged;
  std::string message;  // why it ended, in words

  std::vector<double> eigenvalues;     // lambda = omega^2, rad^2/s^2, ascending
  std::vector<double> frequencies_hz;  // sqrt(lambda) / (2 pi)
  // One column per mode over all mesh dofs (node-major, clamped dofs zero), M-normalised
  // (phi^T M phi = 1 with M in kg), largest component positive.
  Eigen::MatrixXd mode_shapes;
  // ||K phi - lambda M phi|| / (lambda ||M phi||); for rigid-body modes lambda is replaced by the
  // spectrum bound max K_ii / M_ii.
  std::vector<double> relative_residuals;
  std::vector<double> backward_errors;  // see ModalOptions::backward_error_tolerance
  std::vector<bool> rigid_body;            // mode is a zero-frequency rigid-body mode
  int rigid_body_modes_skipped = 0;

  int operator_applications = 0;  // solves with the factor of K - sigma M
  int lanczos_restarts = 0;
  int refinement_steps = 0;
  std::optional<int> sturm_count;  // eigenvalues below the check shift, when verified

  bool ok() const { return status == ModalStatus::kConverged; }
};

class ModalModel {
 public:
  // Throws InputError for an empty envelope, invalid options, a clamp face that touches
  // nothing, a disconnected envelope (unless allowed) or no free degree of freedom.
  ModalModel(const VoxelLayout& envelope, const MaterialLibrary& library, const MeshOptions& mesh_options = {},
             const BoundaryConditions& conditions = {}, const ModalOptions& options = {});
  ~ModalModel();
  ModalModel(const ModalModel&) = delete;
  ModalModel& operator=(const ModalModel&) = delete;

  // `voxel_materials` holds one library index per voxel of the grid (VoxelLayout order); every
  // voxel of the envelope needs a non-zero index, the others are ignored. `warm_start` may be
  // the result for a similar layout: its modes seed the iteration.
  ModalResult solve(std::span<const MaterialIndex> voxel_materials, const ModalResult* warm_start = nullptr);
  // The same for a layout on the envelope's grid.
  ModalResult solve(const VoxelLayout& layout, const ModalResult* warm_start = nullptr);
  // The same for continuous materials (blend.h): kInvalidMaterials with the reason when the
  // blend does not fit the grid or the library.
  ModalResult solve(const MaterialBlend& blend, const ModalResult* warm_start = nullptr);

  // d lambda_i / d x_v for every voxel v (rows, VoxelLayout order; 0 outside the envelope) and
  // every returned mode i (columns) of `modes`, the result of solve(blend):
  //   d lambda_i / d x_v = sum over the voxel's elements of phi_i^T (dK_e/dx - lambda_i dM_e/dx) phi_i
  // with M-normalised phi_i. Exact for simple eigenvalues; where two eigenvalues coincide (a
  // square section's bending pair) each is differentiable only along directions that keep
  // them apart, and this gives the derivative of the Rayleigh quotient of the returned mode.
  // d f / d x = (d lambda / d x) / (8 pi^2 f). Throws std::invalid_argument when `modes` has no
  // mode shapes or does not belong to this model.
  Eigen::MatrixXd eigenvalue_sensitivities(const MaterialBlend& blend, const ModalResult& modes) const;

  const Mesh& mesh() const;
  const ModalOptions& options() const;
  const MaterialLibrary& library() const;
  const std::vector<char>& clamped_node_flags() const;
  std::size_t free_dof_count() const;
  // Assembled matrices over the free dofs for a material assignment (upper triangle stored),
  // for callers that need K and M themselves (exports to other solvers, sensitivities). Leaves
  // the model's own buffers untouched.
  struct Matrices {
    Eigen::SparseMatrix<double> stiffness;
    Eigen::SparseMatrix<double> mass;
    std::vector<int> free_dof_of;  // mesh dof -> free dof index, or -1 when clamped
  };
  Matrices assemble(std::span<const MaterialIndex> voxel_materials) const;
  // The same for continuous materials (blend.h); throws InputError when the blend does not fit.
  Matrices assemble(const MaterialBlend& blend) const;
  // Non-zeros of the Cholesky factor (fill), for reports.
  long factor_nonzeros() const;
  // The fill-reducing ordering the model uses (kAmd or kMetis), for reports.
  FactorizationOptions::Ordering fill_ordering() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace evovox::fem
