#include "cholmod_analysis.h"

#include <mutex>
#include <stdexcept>

// OpenBLAS's own thread pool would compete with evovox's one-model-per-thread parallelism and
// make timings depend on the machine's load; the symbol exists only when OpenBLAS backs BLAS.
extern "C" void openblas_set_num_threads(int) __attribute__((weak));
// So would the OpenMP loops of CHOLMOD's supernodal factorization, built with num_threads(4)
// whatever OMP_NUM_THREADS says: on one core their threads switched 68 000 times a second and a
// 40x10x4 factorization took 320 ms instead of 212 (docs/performance.md). With no active
// parallel level every region runs on the calling thread alone. Whether the setting is the
// process's or the calling thread's differs between OpenMP versions, so every thread that
// factorizes sets it. The symbol exists when a library (CHOLMOD here) brings libgomp.
extern "C" void omp_set_max_active_levels(int) __attribute__((weak));

namespace evovox::fem {

void keep_libraries_single_threaded() {
  if (openblas_set_num_threads != nullptr) openblas_set_num_threads(1);
  if (omp_set_max_active_levels != nullptr) omp_set_max_active_levels(0);
}

CholmodAnalysis::CholmodAnalysis(const CscPattern& pattern_in, const FactorizationOptions& options)
    : pattern(pattern_in) {
  keep_libraries_single_threaded();

  cholmod_common& c = common;
  cholmod_start(&c);
  c.print = 0;
  c.error_handler = nullptr;  // failures come back as status codes
  switch (options.method) {
    case FactorizationOptions::Method::kAuto: c.supernodal = CHOLMOD_AUTO; break;
    case FactorizationOptions::Method::kSimplicial: c.supernodal = CHOLMOD_SIMPLICIAL; break;
    case FactorizationOptions::Method::kSupernodal: c.supernodal = CHOLMOD_SUPERNODAL; break;
    case FactorizationOptions::Method::kSupernodalEigenBlocks: c.supernodal = CHOLMOD_SUPERNODAL; break;
  }
  if (options.ldlt) {
    c.supernodal = CHOLMOD_SIMPLICIAL;
    c.final_ll = 0;
  } else {
    c.final_ll = 1;
  }
  // The orderings asked for, not CHOLMOD's default strategy: that tries METIS only when AMD's
  // factor has over 500 flops per nonzero and 5 times A's nonzeros, which missed a 10 % faster
  // METIS ordering of the 20x6x3 H20 beam (docs/performance.md).
  using Ordering = FactorizationOptions::Ordering;
  c.nmethods = 1;
  switch (options.ordering) {
    case Ordering::kAmd: c.method[0].ordering = CHOLMOD_AMD; break;
    case Ordering::kMetis: c.method[0].ordering = CHOLMOD_METIS; break;
    case Ordering::kAmdOrMetis:
      // CHOLMOD analyses both and keeps the ordering with fewer nonzeros in L.
      c.nmethods = 2;
      c.method[0].ordering = CHOLMOD_AMD;
      c.method[1].ordering = CHOLMOD_METIS;
      break;
    case Ordering::kNatural: c.method[0].ordering = CHOLMOD_NATURAL; break;
  }
  c.postorder = 1;

  cholmod_sparse& A = matrix;
  A.nrow = A.ncol = static_cast<size_t>(pattern.size);
  A.nzmax = static_cast<size_t>(pattern.column_starts[pattern.size]);
  A.p = const_cast<int*>(pattern.column_starts);
  A.i = const_cast<int*>(pattern.row_indices);
  A.nz = nullptr;
  A.x = nullptr;
  A.z = nullptr;
  A.stype = 1;  // upper triangle stored
  A.itype = CHOLMOD_INT;
  A.xtype = CHOLMOD_PATTERN;
  A.dtype = CHOLMOD_DOUBLE;
  A.sorted = 1;
  A.packed = 1;
  {
    // METIS draws on one random-number state per process, reseeded at each call: two orderings
    // found at once on two threads interleave their draws and come out different from either
    // alone (FillOrderings.MetisOnSeveralThreadsAtOnceOrdersAsAlone). One at a time, each is the
    // same on every thread, run and rank; AMD has no such state and is not held up.
    static std::mutex metis;
    std::unique_lock<std::mutex> one_at_a_time(metis, std::defer_lock);
    if (options.ordering == Ordering::kMetis || options.ordering == Ordering::kAmdOrMetis) one_at_a_time.lock();
    factor = cholmod_analyze(&A, &c);
  }
  // A constructor that throws runs no destructor: free what CHOLMOD holds before throwing.
  if (factor == nullptr) {
    release();
    throw std::runtime_error("CHOLMOD could not analyse the stiffness pattern");
  }
  if (options.ordering == FactorizationOptions::Ordering::kNatural) {
    const int* perm = static_cast<const int*>(factor->Perm);
    for (int k = 0; k < pattern.size; ++k) {
      if (perm[k] != k) {
        release();
        throw std::logic_error("CHOLMOD reordered a pattern analysed with natural ordering");
      }
    }
  }
}

void CholmodAnalysis::release() {
  if (factor != nullptr) cholmod_free_factor(&factor, &common);
  cholmod_finish(&common);
}

CholmodAnalysis::~CholmodAnalysis() { release(); }

long CholmodAnalysis::factor_nonzeros() const {
  const cholmod_factor* L = factor;
  if (L->is_super) {
    long total = 0;
    const int* super = static_cast<const int*>(L->super);
    const int* pi = static_cast<const int*>(L->pi);
    for (size_t s = 0; s < L->nsuper; ++s) {
      const long cols = super[s + 1] - super[s];
      const long rows = pi[s + 1] - pi[s];
      total += cols * rows - cols * (cols - 1) / 2;
    }
    return total;
  }
  const int* colcount = static_cast<const int*>(L->ColCount);
  long total = 0;
  for (size_t j = 0; j < L->n; ++j) total += colcount[j];
  return total;
}

std::unique_ptr<Factorization> make_factorization(const CscPattern& pattern, const FactorizationOptions& options) {
  if (options.method == FactorizationOptions::Method::kSupernodalEigenBlocks) {
    // The kernel scatters A without permuting it: the caller orders the pattern beforehand.
    if (options.ordering != FactorizationOptions::Ordering::kNatural || options.ldlt) {
      throw std::invalid_argument("kSupernodalEigenBlocks needs Ordering::kNatural and LL^T");
    }
    return make_supernodal_eigen_blocks(pattern);
  }
  return make_cholmod_factorization(pattern, options);
}

std::string_view to_string(FactorizationOptions::Ordering ordering) {
  switch (ordering) {
    case FactorizationOptions::Ordering::kAmd: return "amd";
    case FactorizationOptions::Ordering::kMetis: return "metis";
    case FactorizationOptions::Ordering::kAmdOrMetis: return "amd-or-metis";
    case FactorizationOptions::Ordering::kNatural: return "natural";
  }
  return "unknown";
}

FillReducingPermutation fill_reducing_permutation(const CscPattern& pattern, FactorizationOptions::Ordering ordering) {
  if (ordering == FactorizationOptions::Ordering::kNatural) {
    throw std::invalid_argument("fill_reducing_permutation: the natural ordering reduces no fill");
  }
  FactorizationOptions options;
  options.ordering = ordering;
  const CholmodAnalysis analysis(pattern, options);
  const int* perm = static_cast<const int*>(analysis.factor->Perm);
  FillReducingPermutation out;
  out.permutation.assign(perm, perm + analysis.factor->n);
  // CHOLMOD's record of the method it kept.
  if (analysis.factor->ordering == CHOLMOD_METIS) {
    out.used = FactorizationOptions::Ordering::kMetis;
  } else if (analysis.factor->ordering == CHOLMOD_AMD) {
    out.used = FactorizationOptions::Ordering::kAmd;
  } else {
    throw std::logic_error("CHOLMOD kept an ordering that was not asked for");
  }
  return out;
}

}  // namespace evovox::fem
