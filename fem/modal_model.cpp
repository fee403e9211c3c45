#include "evovox/fem/modal_model.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdio>
#include <numbers>

#include <Eigen/Eigenvalues>
#include <Eigen/SparseCore>
#include <Spectra/SymEigsSolver.h>

#include "evovox/fem/element_matrices.h"
#include "evovox/fem/symmetric_block_product.h"
#include "evovox/materials/input_error.h"

namespace evovox::fem {

bool ModalOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& what) {
    if (error) *error = what;
    return false;
  };
  if (mode_count < 1 || mode_count > 1000) return fail("mode_count = " + std::to_string(mode_count) + " is outside 1..1000");
  if (!(residual_tolerance > 0.0 && residual_tolerance < 1.0)) return fail("residual_tolerance must lie in (0, 1)");
  if (!(backward_error_tolerance > 0.0 && backward_error_tolerance < 1.0)) {
    return fail("backward_error_tolerance must lie in (0, 1)");
  }
  if (guard_modes < 0 || guard_modes > 100) return fail("guard_modes must lie in 0..100");
  if (lanczos_vectors < 0) return fail("lanczos_vectors must be >= 0 (0 = automatic)");
  if (max_restarts < 1) return fail("max_restarts must be >= 1");
  if (!(lanczos_tolerance > 0.0 && lanczos_tolerance < 1.0)) return fail("lanczos_tolerance must lie in (0, 1)");
  if (max_refinement_steps < 0) return fail("max_refinement_steps must be >= 0");
  if (!(rigid_body_fraction > 0.0 && rigid_body_fraction < 1e-3)) return fail("rigid_body_fraction must lie in (0, 1e-3)");
  if (verify_with_sturm_count && guard_modes < 1) return fail("verify_with_sturm_count needs guard_modes >= 1");
  return true;
}

ModalOptions ModalOptions::FrequenciesOnly() {
  ModalOptions options;
  options.lanczos_tolerance = 1e-5;
  options.residual_tolerance = 1e-4;
  return options;
}

std::string_view to_string(ModalStatus status) {
  switch (status) {
    case ModalStatus::kConverged: return "converged";
    case ModalStatus::kNotConverged: return "not converged";
    case ModalStatus::kFactorizationFailed: return "factorization failed";
    case ModalStatus::kMissedEigenvalue: return "missed eigenvalue";
    case ModalStatus::kInvalidMaterials: return "invalid materials";
  }
  return "?";
}

namespace {

// max_j sum_i |A_ij| of a symmetric matrix stored as its upper triangle.
double one_norm(const std::vector<int>& starts, const std::vector<int>& rows, const std::vector<double>& values, int n) {
  std::vector<double> column_sums(static_cast<std::size_t>(n), 0.0);
  for (int j = 0; j < n; ++j) {
    for (int p = starts[static_cast<std::size_t>(j)]; p < starts[static_cast<std::size_t>(j) + 1]; ++p) {
      const int i = rows[static_cast<std::size_t>(p)];
      const double a = std::abs(values[static_cast<std::size_t>(p)]);
      column_sums[static_cast<std::size_t>(j)] += a;
      if (i != j) column_sums[static_cast<std::size_t>(i)] += a;
    }
  }
  return *std::max_element(column_sums.begin(), column_sums.end());
}

using SparseMap = Eigen::Map<const Eigen::SparseMatrix<double, Eigen::ColMajor, int>>;


// The shift-inverted pencil in symmetric standard form: with K - sigma M = L L^T,
// C = L^{-1} M L^{-T} has eigenvalues theta = 1 / (lambda - sigma) and eigenvectors y = L^T phi.
// Lanczos on C needs only Euclidean inner products, where the generalized form needs an M
// product for each of them.
struct SymmetricShiftInvertOperator {
  using Scalar = double;
  SparseCholesky* factor;
  const SparseMap* mass;
  Eigen::VectorXd* scratch_a;
  Eigen::VectorXd* scratch_b;
  int* applications;
  Eigen::Index rows() const { return factor->size(); }
  Eigen::Index cols() const { return factor->size(); }
  void perform_op(const double* x, double* y) const {
    factor->solve_upper(x, scratch_a->data());
    scratch_b->noalias() = mass->selfadjointView<Eigen::Upper>() * *scratch_a;
    factor->solve_lower(scratch_b->data(), y);
    ++*applications;
  }
};

}  // namespace

struct ModalModel::Impl {
  MaterialLibrary library;
  Mesh mesh;
  ModalOptions options;
  std::vector<char> clamped;
  int free_dofs = 0;
  int components = 1;
  std::vector<int> free_dof_of;  // mesh dof -> free index or -1

  // Upper-triangular CSC pattern of K and M over the free dofs.
  std::vector<int> column_starts;
  std::vector<int> row_indices;
  int nonzeros = 0;
  // Per element, the matrix slot of each packed upper-triangle local entry; entries that touch
  // a clamped dof go to the dummy slot `nonzeros`, which is never read.
  int packed_entries = 0;
  std::vector<int> slots;
  // Packed element matrices of each library material (index - 1).
  std::vector<std::vector<double>> element_stiffness;
  std::vector<std::vector<double>> element_mass;

  // The consistent mass matrix couples only equal displacement components, so it has about
  // half the entries of K's pattern: it gets a pattern of its own (upper-triangular CSC), which
  // halves the memory traffic of the M products in every Lanczos step.
  std::vector<int> mass_column_starts;
  std::vector<int> mass_row_indices;
  int mass_nonzeros = 0;
  std::vector<int> mass_packed_entries;  // packed element entries that are non-zero in M
  std::vector<int> mass_slots;           // per element and mass entry; dummy slot mass_nonzeros
  std::vector<int> mass_in_stiffness;    // slot of each M entry in K's pattern

  std::vector<double> stiffness_values;  // nonzeros + 1
  std::vector<double> mass_values;       // mass_nonzeros + 1
  std::vector<double> shifted_values;    // K - sigma M
  std::unique_ptr<SparseCholesky> factor;
  std::unique_ptr<SparseCholesky> sturm_factor;
  std::vector<MaterialIndex> element_materials;

  SparseMap stiffness_map() const {
    return SparseMap(free_dofs, free_dofs, nonzeros, column_starts.data(), row_indices.data(), stiffness_values.data());
  }
  SparseMap mass_map() const {
    return SparseMap(free_dofs, free_dofs, mass_nonzeros, mass_column_starts.data(), mass_row_indices.data(),
                     mass_values.data());
  }
  // values = K - shift M on K's pattern.
  void shifted_stiffness(double shift, double* values) const {
    std::copy(stiffness_values.begin(), stiffness_values.begin() + nonzeros, values);
    for (int s = 0; s < mass_nonzeros; ++s) {
      values[mass_in_stiffness[static_cast<std::size_t>(s)]] -= shift * mass_values[static_cast<std::size_t>(s)];
    }
  }

  void build_pattern();
  void build_mass_pattern();
  bool scatter(std::span<const MaterialIndex> voxel_materials, std::string* error);
};

void ModalModel::Impl::build_pattern() {
  const int d = mesh.dimension;
  const int npe = mesh.nodes_per_element();
  const int local_dofs = npe * d;
  packed_entries = local_dofs * (local_dofs + 1) / 2;

  // Column -> rows (upper triangle) from every element.
  std::vector<std::vector<int>> rows_of(static_cast<std::size_t>(free_dofs));
  std::vector<int> dofs(static_cast<std::size_t>(local_dofs));
  for (std::size_t e = 0; e < mesh.element_count(); ++e) {
    const int* nodes = mesh.element_nodes(e);
    for (int a = 0; a < npe; ++a)
      for (int c = 0; c < d; ++c) dofs[static_cast<std::size_t>(a * d + c)] = free_dof_of[static_cast<std::size_t>(nodes[a] * d + c)];
    for (int p = 0; p < local_dofs; ++p) {
      for (int q = 0; q < local_dofs; ++q) {
        const int gp = dofs[static_cast<std::size_t>(p)], gq = dofs[static_cast<std::size_t>(q)];
        if (gp < 0 || gq < 0 || gp > gq) continue;
        rows_of[static_cast<std::size_t>(gq)].push_back(gp);
      }
    }
  }
  column_starts.assign(static_cast<std::size_t>(free_dofs) + 1, 0);
  row_indices.clear();
  for (int j = 0; j < free_dofs; ++j) {
    auto& rows = rows_of[static_cast<std::size_t>(j)];
    std::sort(rows.begin(), rows.end());
    rows.erase(std::unique(rows.begin(), rows.end()), rows.end());
    row_indices.insert(row_indices.end(), rows.begin(), rows.end());
    column_starts[static_cast<std::size_t>(j) + 1] = static_cast<int>(row_indices.size());
    rows.clear();
    rows.shrink_to_fit();
  }
  nonzeros = static_cast<int>(row_indices.size());

  slots.assign(mesh.element_count() * static_cast<std::size_t>(packed_entries), nonzeros);
  for (std::size_t e = 0; e < mesh.element_count(); ++e) {
    const int* nodes = mesh.element_nodes(e);
    for (int a = 0; a < npe; ++a)
      for (int c = 0; c < d; ++c) dofs[static_cast<std::size_t>(a * d + c)] = free_dof_of[static_cast<std::size_t>(nodes[a] * d + c)];
    int k = 0;
    int* element_slots = slots.data() + e * static_cast<std::size_t>(packed_entries);
    for (int p = 0; p < local_dofs; ++p) {
      for (int q = p; q < local_dofs; ++q, ++k) {
        int gp = dofs[static_cast<std::size_t>(p)], gq = dofs[static_cast<std::size_t>(q)];
        if (gp < 0 || gq < 0) continue;
        if (gp > gq) std::swap(gp, gq);
        const int* begin = row_indices.data() + column_starts[static_cast<std::size_t>(gq)];
        const int* end = row_indices.data() + column_starts[static_cast<std::size_t>(gq) + 1];
        const int* found = std::lower_bound(begin, end, gp);
        assert(found != end && *found == gp);
        element_slots[k] = static_cast<int>(found - row_indices.data());
      }
    }
  }
}

void ModalModel::Impl::build_mass_pattern() {
  // Which packed element entries can be non-zero in M, over every material of the library.
  mass_packed_entries.clear();
  for (int k = 0; k < packed_entries; ++k) {
    const bool nonzero = std::any_of(element_mass.begin(), element_mass.end(),
                                     [k](const std::vector<double>& me) { return me[static_cast<std::size_t>(k)] != 0.0; });
    if (nonzero) mass_packed_entries.push_back(k);
  }
  // Keep the K slots those entries reach, in K's (sorted) order.
  std::vector<char> used(static_cast<std::size_t>(nonzeros) + 1, 0);
  const std::size_t per_element = mass_packed_entries.size();
  for (std::size_t e = 0; e < mesh.element_count(); ++e) {
    const int* element_slots = slots.data() + e * static_cast<std::size_t>(packed_entries);
    for (int k : mass_packed_entries) used[static_cast<std::size_t>(element_slots[k])] = 1;
  }
  used[static_cast<std::size_t>(nonzeros)] = 0;  // the dummy slot of clamped entries
  // Diagonal entries are always kept, so the last row of every column stays its diagonal.
  std::vector<int> compact_of(static_cast<std::size_t>(nonzeros) + 1, -1);
  mass_column_starts.assign(static_cast<std::size_t>(free_dofs) + 1, 0);
  mass_row_indices.clear();
  mass_in_stiffness.clear();
  for (int j = 0; j < free_dofs; ++j) {
    for (int p = column_starts[static_cast<std::size_t>(j)]; p < column_starts[static_cast<std::size_t>(j) + 1]; ++p) {
      const bool diagonal = row_indices[static_cast<std::size_t>(p)] == j;
      if (!used[static_cast<std::size_t>(p)] && !diagonal) continue;
      compact_of[static_cast<std::size_t>(p)] = static_cast<int>(mass_row_indices.size());
      mass_row_indices.push_back(row_indices[static_cast<std::size_t>(p)]);
      mass_in_stiffness.push_back(p);
    }
    mass_column_starts[static_cast<std::size_t>(j) + 1] = static_cast<int>(mass_row_indices.size());
  }
  mass_nonzeros = static_cast<int>(mass_row_indices.size());
  compact_of[static_cast<std::size_t>(nonzeros)] = mass_nonzeros;
  mass_slots.assign(mesh.element_count() * per_element, mass_nonzeros);
  for (std::size_t e = 0; e < mesh.element_count(); ++e) {
    const int* element_slots = slots.data() + e * static_cast<std::size_t>(packed_entries);
    for (std::size_t k = 0; k < per_element; ++k) {
      const int compact = compact_of[static_cast<std::size_t>(element_slots[mass_packed_entries[k]])];
      assert(compact >= 0);
      mass_slots[e * per_element + k] = compact;
    }
  }
}

bool ModalModel::Impl::scatter(std::span<const MaterialIndex> voxel_materials, std::string* error) {
  const std::size_t materials = library.size();
  if (voxel_materials.size() != mesh.voxel_grid.count()) {
    *error = "material assignment has " + std::to_string(voxel_materials.size()) + " voxels, the envelope grid " +
             std::to_string(mesh.voxel_grid.count());
    return false;
  }
  for (std::size_t e = 0; e < mesh.element_count(); ++e) {
    const MaterialIndex m = voxel_materials[mesh.element_voxel[e]];
    if (m == kEmptyVoxel || m > materials) {
      *error = "voxel " + std::to_string(mesh.element_voxel[e]) + " of the envelope has material index " +
               std::to_string(m) + ", allowed 1.." + std::to_string(materials);
      return false;
    }
    element_materials[e] = m;
  }
  std::fill(stiffness_values.begin(), stiffness_values.end(), 0.0);
  std::fill(mass_values.begin(), mass_values.end(), 0.0);
  double* k_values = stiffness_values.data();
  double* m_values = mass_values.data();
  const int entries = packed_entries;
  const std::size_t mass_entries = mass_packed_entries.size();
  for (std::size_t e = 0; e < mesh.element_count(); ++e) {
    const std::size_t m = element_materials[e] - 1u;
    const double* ke = element_stiffness[m].data();
    const double* me = element_mass[m].data();
    const int* s = slots.data() + e * static_cast<std::size_t>(entries);
    for (int k = 0; k < entries; ++k) k_values[s[k]] += ke[k];
    const int* ms = mass_slots.data() + e * mass_entries;
    for (std::size_t k = 0; k < mass_entries; ++k) m_values[ms[k]] += me[mass_packed_entries[k]];
  }
  return true;
}

ModalModel::ModalModel(const VoxelLayout& envelope, const MaterialLibrary& library, const MeshOptions& mesh_options,
                       const BoundaryConditions& conditions, const ModalOptions& options)
    : impl_(std::make_unique<Impl>()) {
  std::string error;
  if (!options.IsValid(&error)) throw InputError("modal options: " + error);
  Impl& m = *impl_;
  m.library = library;
  m.options = options;
  m.components = envelope.face_connected_components();
  if (m.components > 1 && !options.allow_disconnected) {
    throw InputError("layout: the occupied voxels form " + std::to_string(m.components) +
                     " face-disconnected pieces; pieces joined only at edges or corners, or not at all, give "
                     "spurious near-zero modes (allow them explicitly if this is intended)");
  }
  m.mesh = build_mesh(envelope, mesh_options);
  m.clamped = clamped_nodes(m.mesh, conditions);
  const int d = m.mesh.dimension;
  m.free_dof_of.assign(m.mesh.dof_count(), -1);
  for (std::size_t n = 0; n < m.mesh.node_count(); ++n) {
    if (m.clamped[n]) continue;
    for (int c = 0; c < d; ++c) m.free_dof_of[n * static_cast<std::size_t>(d) + static_cast<std::size_t>(c)] = m.free_dofs++;
  }
  if (m.free_dofs == 0) throw InputError("boundary conditions clamp every node: nothing can vibrate");

  for (const Material& material : library.materials()) {
    const ElementMatrices em = cube_element_matrices(m.mesh.element_type, m.mesh.plane_model, m.mesh.element_size_m,
                                                     m.mesh.thickness_m, material);
    std::vector<double> kp, mp;
    const Eigen::Index n = em.stiffness.rows();
    for (Eigen::Index p = 0; p < n; ++p)
      for (Eigen::Index q = p; q < n; ++q) {
        kp.push_back(em.stiffness(p, q));
        mp.push_back(em.mass(p, q));
      }
    m.element_stiffness.push_back(std::move(kp));
    m.element_mass.push_back(std::move(mp));
  }
  // Number the free dofs in CHOLMOD's fill-reducing order once, so that every later
  // factorization is L L^T of the matrix as assembled and the symmetric operator of solve()
  // needs no permutation.
  m.build_pattern();
  {
    const CscPattern natural{m.free_dofs, m.column_starts.data(), m.row_indices.data()};
    const std::vector<int> perm = SparseCholesky(natural, SparseCholesky::Options{}).permutation();
    std::vector<int> new_of_old(perm.size());
    for (std::size_t k = 0; k < perm.size(); ++k) new_of_old[static_cast<std::size_t>(perm[k])] = static_cast<int>(k);
    for (int& f : m.free_dof_of) {
      if (f >= 0) f = new_of_old[static_cast<std::size_t>(f)];
    }
    m.build_pattern();
  }
  m.build_mass_pattern();
  m.stiffness_values.assign(static_cast<std::size_t>(m.nonzeros) + 1, 0.0);
  m.mass_values.assign(static_cast<std::size_t>(m.mass_nonzeros) + 1, 0.0);
  m.shifted_values.assign(static_cast<std::size_t>(m.nonzeros), 0.0);
  m.element_materials.assign(m.mesh.element_count(), kEmptyVoxel);
  const CscPattern pattern{m.free_dofs, m.column_starts.data(), m.row_indices.data()};
  SparseCholesky::Options factor_options;
  factor_options.method = options.factorization;
  if (options.factorization == SparseCholesky::Options::Method::kAuto) {
    factor_options.method = m.mesh.dimension == 2 ? SparseCholesky::Options::Method::kSupernodalEigenBlocks
                                                  : SparseCholesky::Options::Method::kSupernodal;
  }
  // A simplicial LDL^T skips the square roots of LL^T; the symmetric solves fold D^{1/2} in.
  factor_options.ldlt = factor_options.method == SparseCholesky::Options::Method::kSimplicial;
  factor_options.ordering = SparseCholesky::Options::Ordering::kNatural;
  m.factor = std::make_unique<SparseCholesky>(pattern, factor_options);
}

ModalModel::~ModalModel() = default;

const Mesh& ModalModel::mesh() const { return impl_->mesh; }
const ModalOptions& ModalModel::options() const { return impl_->options; }
const MaterialLibrary& ModalModel::library() const { return impl_->library; }
const std::vector<char>& ModalModel::clamped_node_flags() const { return impl_->clamped; }
std::size_t ModalModel::free_dof_count() const { return static_cast<std::size_t>(impl_->free_dofs); }
long ModalModel::factor_nonzeros() const { return impl_->factor->factor_nonzeros(); }

ModalModel::Matrices ModalModel::assemble(std::span<const MaterialIndex> voxel_materials) const {
  std::string error;
  if (!impl_->scatter(voxel_materials, &error)) throw InputError(error);
  Matrices result;
  result.stiffness = impl_->stiffness_map();
  result.mass = impl_->mass_map();
  result.free_dof_of = impl_->free_dof_of;
  return result;
}

ModalResult ModalModel::solve(const VoxelLayout& layout, const ModalResult* warm_start) {
  if (!(layout.size() == impl_->mesh.voxel_grid)) {
    ModalResult result;
    result.status = ModalStatus::kInvalidMaterials;
    result.message = "layout grid differs from the envelope grid";
    return result;
  }
  return solve(layout.materials(), warm_start);
}

ModalResult ModalModel::solve(std::span<const MaterialIndex> voxel_materials, const ModalResult* warm_start) {
  Impl& m = *impl_;
  const ModalOptions& o = m.options;
  ModalResult result;
  if (!m.scatter(voxel_materials, &result.message)) {
    result.status = ModalStatus::kInvalidMaterials;
    return result;
  }
  const int n = m.free_dofs;
  const SparseMap K = m.stiffness_map();
  const SparseMap M = m.mass_map();

  // A bound on the spectrum (Gershgorin-like, from the diagonal), used to scale the shift and
  // the rigid-body threshold independently of units and materials.
  double spectrum_scale = 0.0;
  for (int j = 0; j < n; ++j) {
    // The last row of a column is its diagonal, in both patterns.
    const int k_diag = m.column_starts[static_cast<std::size_t>(j) + 1] - 1;
    const int m_diag = m.mass_column_starts[static_cast<std::size_t>(j) + 1] - 1;
    spectrum_scale = std::max(spectrum_scale, m.stiffness_values[static_cast<std::size_t>(k_diag)] /
                                                  m.mass_values[static_cast<std::size_t>(m_diag)]);
  }
  const double rigid_threshold = o.rigid_body_fraction * spectrum_scale;
  // A shift slightly below zero keeps K - sigma M positive definite even when K is singular
  // (free structures, floating pieces) without hurting convergence for clamped ones.
  const double sigma = -rigid_threshold;
  m.shifted_stiffness(sigma, m.shifted_values.data());
  if (m.factor->factorize(m.shifted_values.data()) != FactorizationStatus::kSuccess) {
    result.status = ModalStatus::kFactorizationFailed;
    result.message = "K - sigma M is not positive definite or could not be factorized";
    return result;
  }

  const bool clamped_somewhere = std::any_of(m.clamped.begin(), m.clamped.end(), [](char c) { return c != 0; });
  const int rigid_possible = (o.skip_rigid_body_modes && !clamped_somewhere)
                                 ? m.components * (m.mesh.dimension == 2 ? 3 : 6)
                                 : 0;
  const int wanted = std::min(n, o.mode_count + rigid_possible);
  const int nev = std::min(n - 1, wanted + o.guard_modes);
  if (nev < 1 || wanted < 1) {
    result.status = ModalStatus::kNotConverged;
    result.message = "the model has too few free degrees of freedom for the requested modes";
    return result;
  }
  const int ncv = std::min(n, o.lanczos_vectors > 0 ? std::max(o.lanczos_vectors, nev + 1) : std::max(2 * nev + 1, nev + 8));

  Eigen::VectorXd scratch_a(n), scratch_b(n);
  SymmetricShiftInvertOperator op{m.factor.get(), &M, &scratch_a, &scratch_b, &result.operator_applications};
  Spectra::SymEigsSolver<SymmetricShiftInvertOperator> eigs(op, nev, ncv);
  if (warm_start != nullptr && warm_start->mode_shapes.rows() == static_cast<Eigen::Index>(m.mesh.dof_count()) &&
      warm_start->mode_shapes.cols() > 0) {
    // y = L^{-1} M phi is parallel to L^T phi for an eigenvector phi: start from the sum of the
    // previous modes carried into the symmetric form.
    Eigen::VectorXd phi_sum = Eigen::VectorXd::Zero(n);
    for (std::size_t dof = 0; dof < m.free_dof_of.size(); ++dof) {
      const int f = m.free_dof_of[dof];
      if (f >= 0) phi_sum[f] = warm_start->mode_shapes.row(static_cast<Eigen::Index>(dof)).sum();
    }
    scratch_b.noalias() = M.selfadjointView<Eigen::Upper>() * phi_sum;
    Eigen::VectorXd start(n);
    m.factor->solve_lower(scratch_b.data(), start.data());
    ++result.operator_applications;
    if (start.norm() > 0.0) {
      eigs.init(start.data());
    } else {
      eigs.init();
    }
  } else {
    eigs.init();
  }
  eigs.compute(Spectra::SortRule::LargestAlge, o.max_restarts, o.lanczos_tolerance, Spectra::SortRule::LargestAlge);
  result.lanczos_restarts = static_cast<int>(eigs.num_iterations());
  const bool lanczos_ok = eigs.info() == Spectra::CompInfo::Successful;

  const Eigen::VectorXd theta = eigs.eigenvalues();
  const Eigen::MatrixXd Y = eigs.eigenvectors();
  Eigen::VectorXd lambda(theta.size());
  Eigen::MatrixXd X(n, Y.cols());
  for (Eigen::Index i = 0; i < theta.size(); ++i) {
    lambda[i] = sigma + 1.0 / theta[i];
    m.factor->solve_upper(Y.col(i).data(), X.col(i).data());
  }
  if (X.cols() < wanted) {
    result.status = ModalStatus::kNotConverged;
    result.message = "Lanczos iteration converged on " + std::to_string(X.cols()) + " of " + std::to_string(nev) +
                     " modes within " + std::to_string(o.max_restarts) + " restarts";
    return result;
  }
  // Ascending order (Spectra's sorting of transformed values is not relied on).
  {
    std::vector<int> order(static_cast<std::size_t>(lambda.size()));
    for (int i = 0; i < lambda.size(); ++i) order[static_cast<std::size_t>(i)] = i;
    std::sort(order.begin(), order.end(), [&](int a, int b) { return lambda[a] < lambda[b]; });
    Eigen::VectorXd sorted_lambda(lambda.size());
    Eigen::MatrixXd sorted_x(X.rows(), X.cols());
    for (int i = 0; i < lambda.size(); ++i) {
      sorted_lambda[i] = lambda[order[static_cast<std::size_t>(i)]];
      sorted_x.col(i) = X.col(order[static_cast<std::size_t>(i)]);
    }
    lambda = sorted_lambda;
    X = sorted_x;
  }

  // True residuals; refine with Rayleigh-Ritz on (K - sigma M)^{-1} M X until they pass.
  const double k_norm = one_norm(m.column_starts, m.row_indices, m.stiffness_values, n);
  const double m_norm = one_norm(m.mass_column_starts, m.mass_row_indices, m.mass_values, n);
  Eigen::MatrixXd KX, MX;
  std::vector<double> residuals(static_cast<std::size_t>(wanted));
  std::vector<double> backward(static_cast<std::size_t>(wanted));
  // KX = K X and MX = M X, both through the one-pass block kernel.
  auto multiply_both = [&](const Eigen::MatrixXd& vectors, Eigen::MatrixXd& k_product, Eigen::MatrixXd& m_product) {
    symmetric_block_product(n, m.column_starts.data(), m.row_indices.data(), m.stiffness_values.data(), vectors,
                            k_product);
    symmetric_block_product(n, m.mass_column_starts.data(), m.mass_row_indices.data(), m.mass_values.data(), vectors,
                            m_product);
  };
  auto compute_residuals = [&]() {
    multiply_both(X, KX, MX);
    bool all_pass = true;
    for (int i = 0; i < wanted; ++i) {
      const double scale = std::abs(lambda[i]) < rigid_threshold ? spectrum_scale : std::abs(lambda[i]);
      const double r_norm = (KX.col(i) - lambda[i] * MX.col(i)).norm();
      const double r = r_norm / (scale * MX.col(i).norm());
      const double b = r_norm / ((k_norm + std::abs(lambda[i]) * m_norm) * X.col(i).norm());
      residuals[static_cast<std::size_t>(i)] = r;
      backward[static_cast<std::size_t>(i)] = b;
      if (r > o.residual_tolerance && b > o.backward_error_tolerance) all_pass = false;
    }
    return all_pass;
  };
  bool all_pass = compute_residuals();
  Eigen::MatrixXd Z(n, X.cols());
  while (!all_pass && result.refinement_steps < o.max_refinement_steps) {
    for (Eigen::Index c = 0; c < X.cols(); ++c) {
      m.factor->solve(MX.col(c).data(), Z.col(c).data());
      ++result.operator_applications;
    }
    Eigen::MatrixXd KZ, MZ;
    multiply_both(Z, KZ, MZ);
    const Eigen::MatrixXd reduced_k = Z.transpose() * KZ;
    const Eigen::MatrixXd reduced_m = Z.transpose() * MZ;
    Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> small(reduced_k, reduced_m);
    if (small.info() != Eigen::Success) break;
    lambda = small.eigenvalues();
    X.noalias() = Z * small.eigenvectors();
    ++result.refinement_steps;
    all_pass = compute_residuals();
  }

  // Optional Sturm check: eigenvalues below a shift between the last wanted and the next mode.
  if (o.verify_with_sturm_count && lambda.size() > wanted) {
    const double check_shift = 0.5 * (lambda[wanted - 1] + lambda[wanted]);
    if (!m.sturm_factor) {
      const CscPattern pattern{n, m.column_starts.data(), m.row_indices.data()};
      m.sturm_factor = std::make_unique<SparseCholesky>(pattern, SparseCholesky::Options{
                                                                     SparseCholesky::Options::Method::kSimplicial, true});
    }
    std::vector<double> values(static_cast<std::size_t>(m.nonzeros));
    m.shifted_stiffness(check_shift, values.data());
    if (m.sturm_factor->factorize(values.data()) != FactorizationStatus::kFailure) {
      result.sturm_count = m.sturm_factor->negative_pivots();
    }
  }

  // Output: skip rigid-body modes if asked, expand to all mesh dofs, fix signs.
  std::vector<int> keep;
  for (int i = 0; i < wanted && static_cast<int>(keep.size()) < o.mode_count; ++i) {
    const bool rigid = std::abs(lambda[i]) < rigid_threshold;
    if (rigid && o.skip_rigid_body_modes) {
      ++result.rigid_body_modes_skipped;
      continue;
    }
    keep.push_back(i);
  }
  const int out = static_cast<int>(keep.size());
  result.mode_shapes = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(m.mesh.dof_count()), out);
  bool kept_pass = true;
  double worst_kept = 0.0;
  for (int k = 0; k < out; ++k) {
    const int i = keep[static_cast<std::size_t>(k)];
    const bool rigid = std::abs(lambda[i]) < rigid_threshold;
    const double value = rigid ? 0.0 : lambda[i];
    Eigen::VectorXd phi = X.col(i) / std::sqrt(X.col(i).dot(MX.col(i)));
    Eigen::Index arg = 0;
    phi.cwiseAbs().maxCoeff(&arg);
    if (phi[arg] < 0.0) phi = -phi;
    for (std::size_t dof = 0; dof < m.free_dof_of.size(); ++dof) {
      const int f = m.free_dof_of[dof];
      if (f >= 0) result.mode_shapes(static_cast<Eigen::Index>(dof), k) = phi[f];
    }
    result.eigenvalues.push_back(value);
    result.frequencies_hz.push_back(std::sqrt(std::max(value, 0.0)) / (2.0 * std::numbers::pi));
    result.relative_residuals.push_back(residuals[static_cast<std::size_t>(i)]);
    result.backward_errors.push_back(backward[static_cast<std::size_t>(i)]);
    if (residuals[static_cast<std::size_t>(i)] > o.residual_tolerance &&
        backward[static_cast<std::size_t>(i)] > o.backward_error_tolerance) {
      kept_pass = false;
    }
    result.rigid_body.push_back(rigid);
    worst_kept = std::max(worst_kept, residuals[static_cast<std::size_t>(i)]);
  }

  if (result.sturm_count && *result.sturm_count != wanted) {
    result.status = ModalStatus::kMissedEigenvalue;
    result.message = "Sturm count found " + std::to_string(*result.sturm_count) + " eigenvalues below the check shift, " +
                     "the iteration " + std::to_string(wanted);
  } else if (kept_pass) {
    result.status = ModalStatus::kConverged;
    result.message = lanczos_ok ? "converged" : "converged after refinement of an unfinished Lanczos run";
  } else {
    result.status = ModalStatus::kNotConverged;
    char worst_text[32];
    std::snprintf(worst_text, sizeof worst_text, "%.3g", worst_kept);
    result.message = std::string("largest relative residual ") + worst_text + " above tolerance after " +
                     std::to_string(result.refinement_steps) + " refinement steps";
  }
  if (out < o.mode_count) {
    result.status = ModalStatus::kNotConverged;
    result.message = "only " + std::to_string(out) + " modes available for " + std::to_string(o.mode_count) + " requested";
  }
  return result;
}

}  // namespace evovox::fem
