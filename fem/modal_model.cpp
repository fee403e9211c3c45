#include "evovox/fem/modal_model.h"
#include "evovox/fem/memory_estimate.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <optional>
#include <stdexcept>

#include <Eigen/Eigenvalues>
#include <Eigen/SparseCore>
#include <Spectra/SymEigsSolver.h>

#include "evovox/fem/element_matrices.h"
#include "shift_invert_operator.h"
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
  if (ordering == FactorizationOptions::Ordering::kNatural) return fail("ordering = natural reduces no fill (amd, metis or amd-or-metis)");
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
  std::unique_ptr<Factorization> factor;
  std::unique_ptr<Factorization> sturm_factor;
  FactorizationOptions::Ordering fill_ordering = FactorizationOptions::Ordering::kAmd;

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

  // Copies of the patterns with these values (from scatter or scatter_blend): matrices the
  // caller owns.
  ModalModel::Matrices owned_matrices(const std::vector<double>& k_values, const std::vector<double>& m_values) const {
    ModalModel::Matrices result;
    result.stiffness =
        SparseMap(free_dofs, free_dofs, nonzeros, column_starts.data(), row_indices.data(), k_values.data());
    result.mass = SparseMap(free_dofs, free_dofs, mass_nonzeros, mass_column_starts.data(), mass_row_indices.data(),
                            m_values.data());
    result.free_dof_of = free_dof_of;
    return result;
  }

  void build_pattern();
  void build_mass_pattern();
  // K and M of a material assignment into `k_values` (nonzeros + 1) and `m_values`
  // (mass_nonzeros + 1); false with the reason when an envelope voxel has no valid material.
  bool scatter(std::span<const MaterialIndex> voxel_materials, std::vector<double>& k_values,
               std::vector<double>& m_values, std::string* error) const;
  // The same for continuous materials.
  bool scatter_blend(const MaterialBlend& blend, std::vector<double>& k_values, std::vector<double>& m_values,
                     std::string* error) const;
  // Phases 2-7 of a solve on the assembled K and M.
  ModalResult solve_assembled(const ModalResult* warm_start, ModalResult result);

  // The phases of solve(), in order.
  double spectrum_bound() const;
  bool factorize_shifted(double sigma);
  struct RitzPairs {
    Eigen::VectorXd lambda;  // ascending
    Eigen::MatrixXd x;       // one column per pair, over the free dofs
    bool lanczos_converged = false;
  };
  RitzPairs lanczos(double sigma, int nev, int ncv, const ModalResult* warm_start, ModalResult& result);
  struct Residuals {
    std::vector<double> relative;
    std::vector<double> backward;
    Eigen::MatrixXd mx;  // M X of the final pairs
  };
  Residuals refine(RitzPairs& pairs, int wanted, double rigid_threshold, double spectrum_scale, ModalResult& result);
  std::optional<int> sturm_count(const RitzPairs& pairs, int wanted);
  void collect_modes(const RitzPairs& pairs, const Residuals& residuals, int wanted, double rigid_threshold,
                     ModalResult& result) const;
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

bool ModalModel::Impl::scatter(std::span<const MaterialIndex> voxel_materials, std::vector<double>& k_out,
                               std::vector<double>& m_out, std::string* error) const {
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
  }
  k_out.assign(static_cast<std::size_t>(nonzeros) + 1, 0.0);
  m_out.assign(static_cast<std::size_t>(mass_nonzeros) + 1, 0.0);
  double* k_values = k_out.data();
  double* m_values = m_out.data();
  const int entries = packed_entries;
  const std::size_t mass_entries = mass_packed_entries.size();
  for (std::size_t e = 0; e < mesh.element_count(); ++e) {
    const std::size_t m = voxel_materials[mesh.element_voxel[e]] - 1u;
    const double* ke = element_stiffness[m].data();
    const double* me = element_mass[m].data();
    const int* s = slots.data() + e * static_cast<std::size_t>(entries);
    for (int k = 0; k < entries; ++k) k_values[s[k]] += ke[k];
    const int* ms = mass_slots.data() + e * mass_entries;
    for (std::size_t k = 0; k < mass_entries; ++k) m_values[ms[k]] += me[mass_packed_entries[k]];
  }
  return true;
}

bool ModalModel::Impl::scatter_blend(const MaterialBlend& blend, std::vector<double>& k_out,
                                     std::vector<double>& m_out, std::string* error) const {
  if (!blend.IsValid(mesh.voxel_grid.count(), library.size(), error)) return false;
  k_out.assign(static_cast<std::size_t>(nonzeros) + 1, 0.0);
  m_out.assign(static_cast<std::size_t>(mass_nonzeros) + 1, 0.0);
  double* stiffness_out = k_out.data();
  double* mass_out = m_out.data();
  const int entries = packed_entries;
  const std::size_t mass_entries = mass_packed_entries.size();
  for (std::size_t e = 0; e < mesh.element_count(); ++e) {
    const std::size_t v = mesh.element_voxel[e];
    const double x = blend.fraction[v];
    const double wk = std::pow(x, blend.penalty), wm = x;
    const double* ka = element_stiffness[blend.from[v] - 1u].data();
    const double* kb = element_stiffness[blend.to[v] - 1u].data();
    const double* ma = element_mass[blend.from[v] - 1u].data();
    const double* mb = element_mass[blend.to[v] - 1u].data();
    const int* sl = slots.data() + e * static_cast<std::size_t>(entries);
    // (1 - w) a + w b rather than a + w (b - a): exactly the discrete matrices at w = 0 and 1.
    for (int k = 0; k < entries; ++k) stiffness_out[sl[k]] += (1.0 - wk) * ka[k] + wk * kb[k];
    const int* ms = mass_slots.data() + e * mass_entries;
    for (std::size_t k = 0; k < mass_entries; ++k) {
      const int p = mass_packed_entries[k];
      mass_out[ms[k]] += (1.0 - wm) * ma[p] + wm * mb[p];
    }
  }
  return true;
}

ModalModel::ModalModel(const VoxelLayout& envelope, const MaterialLibrary& library, const MeshOptions& mesh_options,
                       const BoundaryConditions& conditions, const ModalOptions& options)
    : impl_(std::make_unique<Impl>()) {
  std::string error;
  if (!options.IsValid(&error)) throw InputError("modal options: " + error);
  // Before anything of the model is allocated.
  {
    const int dimension = envelope.is_2d() ? 2 : 3;
    const std::size_t elements = modal_model_elements(envelope, mesh_options.refinement);
    if (elements > kMaxModelElements) {
      throw InputError("the modal model would have " + std::to_string(elements) + (dimension == 2 ? " Q8" : " H20") +
                       " elements, more than the " + std::to_string(kMaxModelElements) +
                       " allowed (one solve of that size takes about 25 s and 3 GB, and a design run needs thousands); "
                       "use a coarser voxel grid");
    }
    check_memory(estimated_modal_model_bytes(elements, dimension), options.max_memory_bytes,
                 "the modal model of " + std::to_string(elements) + (dimension == 2 ? " Q8" : " H20") + " elements");
  }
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
  {
    // Lanczos finds at most free_dofs - 1 pairs, and an unclamped part spends some on its
    // rigid-body modes: asking for more is a question the model cannot answer, not a
    // convergence failure.
    const bool clamped_somewhere = std::any_of(m.clamped.begin(), m.clamped.end(), [](char c) { return c != 0; });
    const int rigid = (options.skip_rigid_body_modes && !clamped_somewhere) ? m.components * (m.mesh.dimension == 2 ? 3 : 6) : 0;
    const int available = m.free_dofs - 1 - rigid;
    if (options.mode_count > available) {
      throw InputError("modes = " + std::to_string(options.mode_count) + " is more than this model has: " +
                       std::to_string(m.free_dofs) + " free degrees of freedom give at most " +
                       std::to_string(std::max(available, 0)) + " modes" +
                       (rigid > 0 ? " after its " + std::to_string(rigid) + " rigid-body modes" : std::string()) +
                       " (allowed: 1.." + std::to_string(std::max(available, 1)) + "; refine the mesh or ask for fewer)");
    }
  }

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
    const FactorizationOptions::Ordering asked =
        options.ordering.value_or(m.mesh.dimension == 2 ? FactorizationOptions::Ordering::kAmd
                                                        : FactorizationOptions::Ordering::kAmdOrMetis);
    const FillReducingPermutation order = fill_reducing_permutation(natural, asked);
    m.fill_ordering = order.used;
    const std::vector<int>& perm = order.permutation;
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
  const CscPattern pattern{m.free_dofs, m.column_starts.data(), m.row_indices.data()};
  FactorizationOptions factor_options;
  factor_options.method = options.factorization;
  if (options.factorization == FactorizationOptions::Method::kAuto) {
    factor_options.method = m.mesh.dimension == 2 ? FactorizationOptions::Method::kSupernodalEigenBlocks
                                                  : FactorizationOptions::Method::kSupernodal;
  }
  // A simplicial LDL^T skips the square roots of LL^T; the symmetric solves fold D^{1/2} in.
  factor_options.ldlt = factor_options.method == FactorizationOptions::Method::kSimplicial;
  factor_options.ordering = FactorizationOptions::Ordering::kNatural;
  m.factor = make_factorization(pattern, factor_options);
}

ModalModel::~ModalModel() = default;

const Mesh& ModalModel::mesh() const { return impl_->mesh; }
const ModalOptions& ModalModel::options() const { return impl_->options; }
const MaterialLibrary& ModalModel::library() const { return impl_->library; }
const std::vector<char>& ModalModel::clamped_node_flags() const { return impl_->clamped; }
std::size_t ModalModel::free_dof_count() const { return static_cast<std::size_t>(impl_->free_dofs); }
long ModalModel::factor_nonzeros() const { return impl_->factor->factor_nonzeros(); }
FactorizationOptions::Ordering ModalModel::fill_ordering() const { return impl_->fill_ordering; }

ModalModel::Matrices ModalModel::assemble(std::span<const MaterialIndex> voxel_materials) const {
  const Impl& m = *impl_;
  std::string error;
  std::vector<double> k_values, m_values;
  if (!m.scatter(voxel_materials, k_values, m_values, &error)) throw InputError(error);
  return m.owned_matrices(k_values, m_values);
}

ModalModel::Matrices ModalModel::assemble(const MaterialBlend& blend) const {
  const Impl& m = *impl_;
  std::string error;
  std::vector<double> k_values, m_values;
  if (!m.scatter_blend(blend, k_values, m_values, &error)) throw InputError(error);
  return m.owned_matrices(k_values, m_values);
}

Eigen::MatrixXd ModalModel::eigenvalue_sensitivities(const MaterialBlend& blend, const ModalResult& modes) const {
  const Impl& m = *impl_;
  std::string error;
  if (!blend.IsValid(m.mesh.voxel_grid.count(), m.library.size(), &error)) throw std::invalid_argument(error);
  if (modes.mode_shapes.rows() != static_cast<Eigen::Index>(m.mesh.dof_count()) ||
      modes.mode_shapes.cols() != static_cast<Eigen::Index>(modes.eigenvalues.size())) {
    throw std::invalid_argument("eigenvalue_sensitivities: the modes do not belong to this model");
  }
  const int d = m.mesh.dimension;
  const int npe = m.mesh.nodes_per_element();
  const int local = npe * d;
  const Eigen::Index count = modes.mode_shapes.cols();
  Eigen::MatrixXd sensitivities = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(m.mesh.voxel_grid.count()), count);
  Eigen::MatrixXd phi(local, count);                 // the element's dofs of every mode
  std::vector<double> dk(static_cast<std::size_t>(m.packed_entries)), dm(dk.size());
  Eigen::MatrixXd dk_full(local, local), dm_full(local, local), k_phi(local, count), m_phi(local, count);
  for (std::size_t e = 0; e < m.mesh.element_count(); ++e) {
    const std::size_t v = m.mesh.element_voxel[e];
    const double x = blend.fraction[v];
    const double p = blend.penalty;
    // d/dx of the rules in blend.h; p x^(p-1) is 0 at x = 0 for p > 1, p for p = 1.
    const double dwk = p == 1.0 ? 1.0 : p * std::pow(x, p - 1.0);
    const std::vector<double>& ka = m.element_stiffness[blend.from[v] - 1u];
    const std::vector<double>& kb = m.element_stiffness[blend.to[v] - 1u];
    const std::vector<double>& ma = m.element_mass[blend.from[v] - 1u];
    const std::vector<double>& mb = m.element_mass[blend.to[v] - 1u];
    int k = 0;
    for (int a = 0; a < local; ++a)
      for (int b = a; b < local; ++b, ++k) {
        dk_full(a, b) = dk_full(b, a) = dwk * (kb[static_cast<std::size_t>(k)] - ka[static_cast<std::size_t>(k)]);
        dm_full(a, b) = dm_full(b, a) = mb[static_cast<std::size_t>(k)] - ma[static_cast<std::size_t>(k)];
      }
    const int* nodes = m.mesh.element_nodes(e);
    for (int a = 0; a < npe; ++a)
      for (int c = 0; c < d; ++c) {
        phi.row(a * d + c) = modes.mode_shapes.row(static_cast<Eigen::Index>(nodes[a]) * d + c);
      }
    // Two small dense products per element for all modes at once.
    k_phi.noalias() = dk_full * phi;
    m_phi.noalias() = dm_full * phi;
    for (Eigen::Index i = 0; i < count; ++i) {
      sensitivities(static_cast<Eigen::Index>(v), i) +=
          phi.col(i).dot(k_phi.col(i)) - modes.eigenvalues[static_cast<std::size_t>(i)] * phi.col(i).dot(m_phi.col(i));
    }
  }
  return sensitivities;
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

// A bound on the spectrum (Gershgorin-like, from the diagonal), used to scale the shift and the
// rigid-body threshold independently of units and materials.
double ModalModel::Impl::spectrum_bound() const {
  double bound = 0.0;
  for (int j = 0; j < free_dofs; ++j) {
    // The last row of a column is its diagonal, in both patterns.
    const int k_diag = column_starts[static_cast<std::size_t>(j) + 1] - 1;
    const int m_diag = mass_column_starts[static_cast<std::size_t>(j) + 1] - 1;
    bound = std::max(bound, stiffness_values[static_cast<std::size_t>(k_diag)] / mass_values[static_cast<std::size_t>(m_diag)]);
  }
  return bound;
}

bool ModalModel::Impl::factorize_shifted(double sigma) {
  shifted_stiffness(sigma, shifted_values.data());
  return factor->factorize(shifted_values.data()) == FactorizationStatus::kSuccess;
}

// Models with at most this many free dofs are solved densely.
constexpr int kDenseDofs = 64;

// Implicitly restarted Lanczos (Spectra) on the symmetric shift-inverted operator, then the
// pairs carried back to the pencil and sorted ascending. Fewer than nev pairs when it fails.
// Tiny models are solved densely instead.
ModalModel::Impl::RitzPairs ModalModel::Impl::lanczos(double sigma, int nev, int ncv, const ModalResult* warm_start,
                                                      ModalResult& result) {
  const int n = free_dofs;
  const SparseMap M = mass_map();
  const ModalOptions& o = options;
  if (2 * ncv >= n || n <= kDenseDofs) {
    // A tiny model (a handful of elements), or a basis spanning half the space: the iteration's
    // restarts gain nothing and its pairs can refine poorly. The dense pencil's exact solution
    // (through Eigen) costs under a millisecond here.
    const Eigen::SparseMatrix<double> K_full = stiffness_map().selfadjointView<Eigen::Upper>();
    const Eigen::SparseMatrix<double> M_full = M.selfadjointView<Eigen::Upper>();
    const Eigen::MatrixXd K_dense(K_full), M_dense(M_full);
    const Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> dense(K_dense, M_dense);
    RitzPairs pairs;
    if (dense.info() != Eigen::Success) return pairs;  // no pairs: reported as not converged
    pairs.lanczos_converged = true;
    pairs.lambda = dense.eigenvalues().head(nev);       // ascending
    pairs.x = dense.eigenvectors().leftCols(nev);       // M-orthonormal
    return pairs;
  }
  SymmetricShiftInvertOperator op(*factor, M, result.operator_applications);
  Spectra::SymEigsSolver<SymmetricShiftInvertOperator> eigs(op, nev, ncv);
  if (warm_start != nullptr && warm_start->mode_shapes.rows() == static_cast<Eigen::Index>(mesh.dof_count()) &&
      warm_start->mode_shapes.cols() > 0) {
    // y = L^{-1} M phi is parallel to L^T phi for an eigenvector phi: start from the sum of the
    // previous modes carried into the symmetric form.
    Eigen::VectorXd phi_sum = Eigen::VectorXd::Zero(n);
    for (std::size_t dof = 0; dof < free_dof_of.size(); ++dof) {
      const int f = free_dof_of[dof];
      if (f >= 0) phi_sum[f] = warm_start->mode_shapes.row(static_cast<Eigen::Index>(dof)).sum();
    }
    const Eigen::VectorXd m_phi = M.selfadjointView<Eigen::Upper>() * phi_sum;
    Eigen::VectorXd start(n);
    factor->solve_lower(m_phi.data(), start.data());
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

  RitzPairs pairs;
  pairs.lanczos_converged = eigs.info() == Spectra::CompInfo::Successful;
  const Eigen::VectorXd theta = eigs.eigenvalues();
  const Eigen::MatrixXd Y = eigs.eigenvectors();
  Eigen::VectorXd lambda(theta.size());
  Eigen::MatrixXd X(n, Y.cols());
  for (Eigen::Index i = 0; i < theta.size(); ++i) {
    lambda[i] = sigma + 1.0 / theta[i];
    factor->solve_upper(Y.col(i).data(), X.col(i).data());
  }
  // Ascending order (Spectra's sorting of transformed values is not relied on).
  std::vector<int> order(static_cast<std::size_t>(lambda.size()));
  for (int i = 0; i < lambda.size(); ++i) order[static_cast<std::size_t>(i)] = i;
  std::sort(order.begin(), order.end(), [&](int a, int b) { return lambda[a] < lambda[b]; });
  pairs.lambda.resize(lambda.size());
  pairs.x.resize(X.rows(), X.cols());
  for (int i = 0; i < lambda.size(); ++i) {
    pairs.lambda[i] = lambda[order[static_cast<std::size_t>(i)]];
    pairs.x.col(i) = X.col(order[static_cast<std::size_t>(i)]);
  }
  return pairs;
}

// True residuals of the first `wanted` pairs; Rayleigh-Ritz on (K - sigma M)^{-1} M X until
// each passes the residual or the backward-error tolerance, or the step limit is reached.
ModalModel::Impl::Residuals ModalModel::Impl::refine(RitzPairs& pairs, int wanted, double rigid_threshold,
                                                     double spectrum_scale, ModalResult& result) {
  const int n = free_dofs;
  const ModalOptions& o = options;
  Eigen::VectorXd& lambda = pairs.lambda;
  Eigen::MatrixXd& X = pairs.x;
  const double k_norm = one_norm(column_starts, row_indices, stiffness_values, n);
  const double m_norm = one_norm(mass_column_starts, mass_row_indices, mass_values, n);
  Residuals r;
  r.relative.resize(static_cast<std::size_t>(wanted));
  r.backward.resize(static_cast<std::size_t>(wanted));
  Eigen::MatrixXd KX;
  // KX = K X and MX = M X, both through the one-pass block kernel.
  auto multiply_both = [&](const Eigen::MatrixXd& vectors, Eigen::MatrixXd& k_product, Eigen::MatrixXd& m_product) {
    symmetric_block_product(n, column_starts.data(), row_indices.data(), stiffness_values.data(), vectors, k_product);
    symmetric_block_product(n, mass_column_starts.data(), mass_row_indices.data(), mass_values.data(), vectors,
                            m_product);
  };
  auto compute_residuals = [&]() {
    multiply_both(X, KX, r.mx);
    bool all_pass = true;
    for (int i = 0; i < wanted; ++i) {
      const double scale = std::abs(lambda[i]) < rigid_threshold ? spectrum_scale : std::abs(lambda[i]);
      const double r_norm = (KX.col(i) - lambda[i] * r.mx.col(i)).norm();
      const double rel = r_norm / (scale * r.mx.col(i).norm());
      const double back = r_norm / ((k_norm + std::abs(lambda[i]) * m_norm) * X.col(i).norm());
      r.relative[static_cast<std::size_t>(i)] = rel;
      r.backward[static_cast<std::size_t>(i)] = back;
      if (rel > o.residual_tolerance && back > o.backward_error_tolerance) all_pass = false;
    }
    return all_pass;
  };
  bool all_pass = compute_residuals();
  Eigen::MatrixXd Z(n, X.cols());
  while (!all_pass && result.refinement_steps < o.max_refinement_steps) {
    for (Eigen::Index c = 0; c < X.cols(); ++c) {
      factor->solve(r.mx.col(c).data(), Z.col(c).data());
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
  return r;
}

// Eigenvalues below a shift between the last wanted and the next pair, by the inertia of an
// LDL^T factorization (Sylvester); none when there is no next pair or the factorization fails.
std::optional<int> ModalModel::Impl::sturm_count(const RitzPairs& pairs, int wanted) {
  if (pairs.lambda.size() <= wanted) return std::nullopt;
  const double check_shift = 0.5 * (pairs.lambda[wanted - 1] + pairs.lambda[wanted]);
  if (!sturm_factor) {
    const CscPattern pattern{free_dofs, column_starts.data(), row_indices.data()};
    // The pattern is already in the model's fill-reducing order (METIS's for most 3-D models):
    // kept, not ordered again by AMD.
    FactorizationOptions sturm_options{FactorizationOptions::Method::kSimplicial, true};
    sturm_options.ordering = FactorizationOptions::Ordering::kNatural;
    sturm_factor = make_factorization(pattern, sturm_options);
  }
  std::vector<double> values(static_cast<std::size_t>(nonzeros));
  shifted_stiffness(check_shift, values.data());
  if (sturm_factor->factorize(values.data()) == FactorizationStatus::kFailure) return std::nullopt;
  return sturm_factor->negative_pivots();
}

// The returned modes: rigid-body ones skipped if asked, M-normalised, largest component
// positive, expanded to every mesh dof; then the status and the message that explains it.
void ModalModel::Impl::collect_modes(const RitzPairs& pairs, const Residuals& residuals, int wanted,
                                     double rigid_threshold, ModalResult& result) const {
  const ModalOptions& o = options;
  const Eigen::VectorXd& lambda = pairs.lambda;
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
  result.mode_shapes = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(mesh.dof_count()), out);
  bool kept_pass = true;
  double worst_kept = 0.0;
  for (int k = 0; k < out; ++k) {
    const int i = keep[static_cast<std::size_t>(k)];
    const bool rigid = std::abs(lambda[i]) < rigid_threshold;
    const double value = rigid ? 0.0 : lambda[i];
    Eigen::VectorXd phi = pairs.x.col(i) / std::sqrt(pairs.x.col(i).dot(residuals.mx.col(i)));
    Eigen::Index arg = 0;
    phi.cwiseAbs().maxCoeff(&arg);
    if (phi[arg] < 0.0) phi = -phi;
    for (std::size_t dof = 0; dof < free_dof_of.size(); ++dof) {
      const int f = free_dof_of[dof];
      if (f >= 0) result.mode_shapes(static_cast<Eigen::Index>(dof), k) = phi[f];
    }
    const double rel = residuals.relative[static_cast<std::size_t>(i)];
    const double back = residuals.backward[static_cast<std::size_t>(i)];
    result.eigenvalues.push_back(value);
    result.frequencies_hz.push_back(std::sqrt(std::max(value, 0.0)) / (2.0 * std::numbers::pi));
    result.relative_residuals.push_back(rel);
    result.backward_errors.push_back(back);
    if (rel > o.residual_tolerance && back > o.backward_error_tolerance) kept_pass = false;
    result.rigid_body.push_back(rigid);
    worst_kept = std::max(worst_kept, rel);
  }

  if (result.sturm_count && *result.sturm_count != wanted) {
    result.status = ModalStatus::kMissedEigenvalue;
    result.message = "Sturm count found " + std::to_string(*result.sturm_count) + " eigenvalues below the check shift, " +
                     "the iteration " + std::to_string(wanted);
  } else if (kept_pass) {
    result.status = ModalStatus::kConverged;
    result.message = pairs.lanczos_converged ? "converged" : "converged after refinement of an unfinished Lanczos run";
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
}

ModalResult ModalModel::solve(std::span<const MaterialIndex> voxel_materials, const ModalResult* warm_start) {
  ModalResult result;
  // 1. Values of K and M for this material assignment on the fixed patterns.
  if (!impl_->scatter(voxel_materials, impl_->stiffness_values, impl_->mass_values, &result.message)) {
    result.status = ModalStatus::kInvalidMaterials;
    return result;
  }
  return impl_->solve_assembled(warm_start, std::move(result));
}

ModalResult ModalModel::solve(const MaterialBlend& blend, const ModalResult* warm_start) {
  ModalResult result;
  if (!impl_->scatter_blend(blend, impl_->stiffness_values, impl_->mass_values, &result.message)) {
    result.status = ModalStatus::kInvalidMaterials;
    return result;
  }
  return impl_->solve_assembled(warm_start, std::move(result));
}

ModalResult ModalModel::Impl::solve_assembled(const ModalResult* warm_start, ModalResult result) {
  Impl& m = *this;
  const ModalOptions& o = m.options;
  // 2. A shift slightly below zero keeps K - sigma M positive definite even when K is singular
  //    (free structures, floating pieces) without hurting convergence for clamped ones.
  const double spectrum_scale = m.spectrum_bound();
  const double rigid_threshold = o.rigid_body_fraction * spectrum_scale;
  const double sigma = -rigid_threshold;
  if (!m.factorize_shifted(sigma)) {
    result.status = ModalStatus::kFactorizationFailed;
    result.message = "K - sigma M is not positive definite or could not be factorized";
    return result;
  }
  // 3. How many pairs: the modes asked for, the rigid-body modes to skip, guard modes.
  const int n = m.free_dofs;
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
  // 4. Lanczos on the shift-inverted operator.
  Impl::RitzPairs pairs;
  try {
    pairs = m.lanczos(sigma, nev, ncv, warm_start, result);
  } catch (const std::exception& e) {  // Spectra reports a failed inner eigen-decomposition by throwing
    result.status = ModalStatus::kNotConverged;
    result.message = std::string("the Lanczos iteration failed: ") + e.what();
    return result;
  }
  if (pairs.x.cols() < wanted) {
    result.status = ModalStatus::kNotConverged;
    result.message = "Lanczos iteration converged on " + std::to_string(pairs.x.cols()) + " of " + std::to_string(nev) +
                     " modes within " + std::to_string(o.max_restarts) + " restarts";
    return result;
  }
  // 5. True residuals, refined until they pass.
  const Impl::Residuals residuals = m.refine(pairs, wanted, rigid_threshold, spectrum_scale, result);
  // 6. Optional check that no eigenvalue was missed.
  if (o.verify_with_sturm_count) result.sturm_count = m.sturm_count(pairs, wanted);
  // 7. The modes returned and how the solve ended.
  m.collect_modes(pairs, residuals, wanted, rigid_threshold, result);
  return result;
}

}  // namespace evovox::fem
