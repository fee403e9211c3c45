#pragma once
// CHOLMOD's side of every factorization: its workspace, the caller's pattern viewed as a
// cholmod_sparse, and the analysed (symbolic) factor. Shared by the CHOLMOD implementation and
// by evovox's supernodal kernel, which fills CHOLMOD's supernodal storage itself.

#include <cholmod.h>

#include "evovox/fem/factorization.h"

namespace evovox::fem {

struct CholmodAnalysis {
  CholmodAnalysis(const CscPattern& pattern, const FactorizationOptions& options);
  ~CholmodAnalysis();
  CholmodAnalysis(const CholmodAnalysis&) = delete;
  CholmodAnalysis& operator=(const CholmodAnalysis&) = delete;

  // Non-zeros of L, from the supernodal structure or the column counts.
  long factor_nonzeros() const;

  CscPattern pattern;
  cholmod_common common{};
  cholmod_sparse matrix{};  // views the pattern; values are set for each factorization
  cholmod_factor* factor = nullptr;

 private:
  void release();  // frees the factor and CHOLMOD's workspace
};

// OpenBLAS and OpenMP (CHOLMOD's supernodal loops) on the calling thread alone: evovox runs one
// model per thread. Called by every analysis and numeric factorization.
void keep_libraries_single_threaded();

// The two implementations behind make_factorization().
std::unique_ptr<Factorization> make_cholmod_factorization(const CscPattern& pattern, const FactorizationOptions& options);
std::unique_ptr<Factorization> make_supernodal_eigen_blocks(const CscPattern& pattern);

}  // namespace evovox::fem
