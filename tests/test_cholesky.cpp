// The sparse Cholesky wrapper: every method solves the same systems, including evovox's own
// supernodal kernel, and failures are statuses.

#include <gtest/gtest.h>

#include <optional>
#include <random>
#include <string>
#include <thread>

#include "evovox/fem/modal_model.h"
#include "evovox/fem/factorization.h"

// The OpenMP runtime, when a library (CHOLMOD) brought it into the process.
extern "C" int omp_get_max_active_levels() __attribute__((weak));

namespace evovox::fem {
namespace {

using Method = FactorizationOptions::Method;

Eigen::SparseMatrix<double> stiffness_of(GridSize size, std::uint32_t seed) {
  const MaterialLibrary library = MaterialLibrary::builtin("paper-two");
  VoxelLayout layout(size, 1e-3, MaterialIndex{1});
  std::mt19937 rng(seed);
  for (auto& m : layout.materials()) m = static_cast<MaterialIndex>(1 + rng() % 2);
  ModalModel model(layout, library);
  Eigen::SparseMatrix<double> K = model.assemble(layout.materials()).stiffness;
  K.makeCompressed();
  return K;
}

class CholeskyMethods : public ::testing::TestWithParam<std::tuple<Method, bool>> {};

TEST_P(CholeskyMethods, SolvesAndSymmetricFactorsAgreeWithTheMatrix) {
  const auto [method, ldlt] = GetParam();
  for (GridSize size : {GridSize{40, 10, 1}, GridSize{6, 4, 3}}) {
    const Eigen::SparseMatrix<double> K = stiffness_of(size, 3);
    const int n = static_cast<int>(K.rows());
    const CscPattern pattern{n, K.outerIndexPtr(), K.innerIndexPtr()};
    FactorizationOptions options;
    options.method = method;
    options.ldlt = ldlt;
    options.ordering = FactorizationOptions::Ordering::kNatural;
    const std::unique_ptr<Factorization> made = make_factorization(pattern, options);
    Factorization& factor = *made;
    ASSERT_EQ(factor.factorize(K.valuePtr()), FactorizationStatus::kSuccess);
    const Eigen::MatrixXd b = Eigen::MatrixXd::Random(n, 3);
    Eigen::MatrixXd x(n, 3);
    factor.solve(b.data(), x.data(), 3);
    const Eigen::MatrixXd Kx = K.selfadjointView<Eigen::Upper>() * x;
    EXPECT_LT((Kx - b).norm() / b.norm(), 1e-10);
    // G G^T = K: x = G^{-T} G^{-1} b is the same solve.
    Eigen::VectorXd y(n), z(n);
    factor.solve_lower(b.col(0).data(), y.data());
    factor.solve_upper(y.data(), z.data());
    EXPECT_LT((z - x.col(0)).norm() / x.col(0).norm(), 1e-10);
    // A second factorization with new values reuses the analysis.
    Eigen::SparseMatrix<double> K2 = 3.0 * K;
    ASSERT_EQ(factor.factorize(K2.valuePtr()), FactorizationStatus::kSuccess);
    factor.solve(b.data(), x.data(), 1);
    EXPECT_LT(((K2.selfadjointView<Eigen::Upper>() * x.col(0)) - b.col(0)).norm() / b.col(0).norm(), 1e-10);
  }
}

INSTANTIATE_TEST_SUITE_P(AllMethods, CholeskyMethods,
                         ::testing::Values(std::make_tuple(Method::kSimplicial, false),
                                           std::make_tuple(Method::kSimplicial, true),
                                           std::make_tuple(Method::kSupernodal, false),
                                           std::make_tuple(Method::kSupernodalEigenBlocks, false),
                                           std::make_tuple(Method::kAuto, false)));

TEST(Factorization, IndefiniteMatrixIsAStatus) {
  Eigen::SparseMatrix<double> K = stiffness_of({10, 3, 1}, 1);
  const int n = static_cast<int>(K.rows());
  const CscPattern pattern{n, K.outerIndexPtr(), K.innerIndexPtr()};
  Eigen::SparseMatrix<double> negative = -1.0 * K;
  for (Method method : {Method::kSimplicial, Method::kSupernodal, Method::kSupernodalEigenBlocks}) {
    FactorizationOptions options;
    options.method = method;
    options.ordering = FactorizationOptions::Ordering::kNatural;
    const std::unique_ptr<Factorization> factor = make_factorization(pattern, options);
    EXPECT_EQ(factor->factorize(negative.valuePtr()), FactorizationStatus::kNotPositiveDefinite);
    EXPECT_EQ(factor->factorize(K.valuePtr()), FactorizationStatus::kSuccess);
  }
}

TEST(Factorization, OwnKernelRefusesAnOrderingItWouldIgnore) {
  Eigen::SparseMatrix<double> K = stiffness_of({6, 2, 1}, 1);
  const CscPattern pattern{static_cast<int>(K.rows()), K.outerIndexPtr(), K.innerIndexPtr()};
  FactorizationOptions options;
  options.method = Method::kSupernodalEigenBlocks;
  options.ordering = FactorizationOptions::Ordering::kAmd;
  EXPECT_THROW(make_factorization(pattern, options), std::invalid_argument);
}

TEST(Factorization, LdltCountsNegativePivots) {
  // K - s M with s between the 3rd and 4th eigenvalue has exactly 3 negative pivots.
  const MaterialLibrary library = MaterialLibrary::builtin("paper-two");
  const VoxelLayout layout({12, 3, 1}, 1e-3, MaterialIndex{2});
  ModalOptions options;
  options.mode_count = 4;
  ModalModel model(layout, library, {}, {}, options);
  const ModalResult modes = model.solve(layout);
  ASSERT_TRUE(modes.ok());
  const auto matrices = model.assemble(layout.materials());
  const double s = 0.5 * (modes.eigenvalues[2] + modes.eigenvalues[3]);
  Eigen::SparseMatrix<double> shifted = matrices.stiffness - s * matrices.mass;
  shifted.makeCompressed();
  const CscPattern pattern{static_cast<int>(shifted.rows()), shifted.outerIndexPtr(), shifted.innerIndexPtr()};
  const std::unique_ptr<Factorization> factor = make_factorization(pattern, FactorizationOptions{Method::kSimplicial, true});
  ASSERT_NE(factor->factorize(shifted.valuePtr()), FactorizationStatus::kFailure);
  EXPECT_EQ(factor->negative_pivots(), 3);
}

TEST(ModalModel, EveryFactorizationMethodGivesTheSameModes) {
  const MaterialLibrary library = MaterialLibrary::builtin("paper-two");
  VoxelLayout layout({40, 10, 1}, 1e-3, MaterialIndex{1});
  std::mt19937 rng(17);
  for (auto& m : layout.materials()) m = static_cast<MaterialIndex>(1 + rng() % 2);
  std::vector<double> reference;
  for (Method method : {Method::kSimplicial, Method::kSupernodal, Method::kSupernodalEigenBlocks}) {
    ModalOptions options;
    options.factorization = method;
    ModalModel model(layout, library, {}, {}, options);
    const ModalResult result = model.solve(layout);
    ASSERT_TRUE(result.ok()) << result.message;
    if (reference.empty()) reference = result.frequencies_hz;
    for (int i = 0; i < 10; ++i) EXPECT_NEAR(result.frequencies_hz[i] / reference[i], 1.0, 1e-11);
  }
}

using Ordering = FactorizationOptions::Ordering;

// The fill-reducing orderings of the free dofs: each gives the same modes; kAmdOrMetis keeps the
// one with the smaller factor; the default is AMD in 2-D and kAmdOrMetis in 3-D; and METIS's
// ordering, like AMD's, is the same every time (a run's result may not depend on the model
// instance that solved it: one per thread or rank).
class FillOrderings : public ::testing::TestWithParam<GridSize> {};

TEST_P(FillOrderings, GiveTheSameModesAndKeepTheSmallerFactor) {
  const GridSize size = GetParam();
  const MaterialLibrary library = MaterialLibrary::builtin("paper-two");
  VoxelLayout layout(size, 1e-3, MaterialIndex{1});
  std::mt19937 rng(5);
  for (auto& m : layout.materials()) m = static_cast<MaterialIndex>(1 + rng() % 2);
  const auto solve_with = [&](std::optional<Ordering> ordering, long* nonzeros, Ordering* used) {
    ModalOptions options;
    options.ordering = ordering;
    ModalModel model(layout, library, {}, {}, options);
    const ModalResult result = model.solve(layout);
    EXPECT_TRUE(result.ok()) << result.message;
    *nonzeros = model.factor_nonzeros();
    *used = model.fill_ordering();
    return result.frequencies_hz;
  };
  long amd = 0, metis = 0, either = 0, default_nonzeros = 0;
  Ordering used{}, default_used{};
  const std::vector<double> reference = solve_with(Ordering::kAmd, &amd, &used);
  EXPECT_EQ(used, Ordering::kAmd);
  const std::vector<double> by_metis = solve_with(Ordering::kMetis, &metis, &used);
  EXPECT_EQ(used, Ordering::kMetis);
  const std::vector<double> by_either = solve_with(Ordering::kAmdOrMetis, &either, &used);
  EXPECT_EQ(either, std::min(amd, metis));
  EXPECT_EQ(used, amd <= metis ? Ordering::kAmd : Ordering::kMetis);
  const std::vector<double> by_default = solve_with(std::nullopt, &default_nonzeros, &default_used);
  EXPECT_EQ(default_used, size.nz == 1 ? Ordering::kAmd : used);
  EXPECT_EQ(default_nonzeros, size.nz == 1 ? amd : either);
  ASSERT_EQ(reference.size(), 10u);
  for (const std::vector<double>* other : {&by_metis, &by_either, &by_default}) {
    ASSERT_EQ(other->size(), reference.size());
    for (std::size_t i = 0; i < reference.size(); ++i) EXPECT_NEAR((*other)[i] / reference[i], 1.0, 1e-10) << i;
  }
  long again_nonzeros = 0;
  EXPECT_EQ(solve_with(Ordering::kMetis, &again_nonzeros, &used), by_metis);
  EXPECT_EQ(again_nonzeros, metis);
}

INSTANTIATE_TEST_SUITE_P(TwoAndThreeD, FillOrderings,
                         ::testing::Values(GridSize{40, 10, 1}, GridSize{12, 3, 1}, GridSize{6, 4, 3}, GridSize{8, 8, 4}),
                         [](const ::testing::TestParamInfo<GridSize>& info) {
                           return std::to_string(info.param.nx) + "x" + std::to_string(info.param.ny) + "x" +
                                  std::to_string(info.param.nz);
                         });

// METIS draws on one random-number state per process: orderings found at the same time on
// several threads (models built at once: serve's request threads, or any caller's) must still be
// the ordering found alone, or a result would depend on thread timing.
TEST(FillOrderings, MetisOnSeveralThreadsAtOnceOrdersAsAlone) {
  const Eigen::SparseMatrix<double> K = stiffness_of({8, 6, 4}, 2);
  const CscPattern pattern{static_cast<int>(K.rows()), K.outerIndexPtr(), K.innerIndexPtr()};
  const std::vector<int> alone = fill_reducing_permutation(pattern, Ordering::kMetis).permutation;
  constexpr int kThreads = 4, kRepeats = 6;
  std::vector<std::vector<std::vector<int>>> found(kThreads);
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&, t] {
      for (int r = 0; r < kRepeats; ++r) found[t].push_back(fill_reducing_permutation(pattern, Ordering::kMetis).permutation);
    });
  }
  for (std::thread& thread : threads) thread.join();
  for (int t = 0; t < kThreads; ++t) {
    for (int r = 0; r < kRepeats; ++r) EXPECT_EQ(found[t][r], alone) << "thread " << t << ", repeat " << r;
  }
}

// CHOLMOD's supernodal factorization runs OpenMP regions of four threads, compiled in; evovox
// holds them to the thread that factorizes (docs/performance.md, "CHOLMOD's own threads"): after
// a factorization on a fresh thread, that thread allows no active parallel level.
TEST(Factorization, HoldsCholmodsOpenMpLoopsToTheFactorizingThread) {
  if (omp_get_max_active_levels == nullptr) GTEST_SKIP() << "no OpenMP runtime in this process";
  const Eigen::SparseMatrix<double> K = stiffness_of({6, 4, 3}, 4);
  const CscPattern pattern{static_cast<int>(K.rows()), K.outerIndexPtr(), K.innerIndexPtr()};
  FactorizationOptions options;
  options.method = Method::kSupernodal;
  const std::unique_ptr<Factorization> factor = make_factorization(pattern, options);
  int levels = -1;
  std::thread worker([&] {
    EXPECT_EQ(factor->factorize(K.valuePtr()), FactorizationStatus::kSuccess);
    levels = omp_get_max_active_levels();
  });
  worker.join();
  EXPECT_EQ(levels, 0);
}

TEST(FillOrderings, NaturalIsRefused) {
  ModalOptions options;
  options.ordering = Ordering::kNatural;
  std::string error;
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_NE(error.find("ordering"), std::string::npos) << error;
  Eigen::SparseMatrix<double> K = stiffness_of({6, 2, 1}, 1);
  const CscPattern pattern{static_cast<int>(K.rows()), K.outerIndexPtr(), K.innerIndexPtr()};
  EXPECT_THROW(fill_reducing_permutation(pattern, Ordering::kNatural), std::invalid_argument);
}

}  // namespace
}  // namespace evovox::fem
