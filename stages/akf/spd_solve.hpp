// X = S^-1 B for a small symmetric positive definite S (m x m, m <= 5), by Cholesky S = L L^T
// and two triangular solves, written out for fixed sizes.
//
// Every loop is unrolled (M, N <= 5): the indices are then constants and L, inv, y and the sums
// live in registers. Rolled, the triangular loops went through the stack, and each value a later
// step needed came back by a store and a load on the critical path of the Cholesky chain; the
// step at m = 5 took 14 % less unrolled (BM_RealStep, docs/PERFORMANCE.md). The operations and
// their order are the same, so the results are the same bits.
//
// Why not Eigen's LLT::solve: for a matrix right-hand side it goes through the general blocked
// triangular solver (triangular_solve_matrix with packing): for m = 2 about 7% of the
// instructions of a whole AKF-PSR step (callgrind), though little of its time
// (docs/PERFORMANCE.md). The loops below do the same arithmetic in a few dozen instructions.
// Depends on Eigen only; pure function, thread-safe.
#pragma once

#include <cmath>

#include <Eigen/Core>

namespace driftflow::detail {

// S must be symmetric positive definite (only its lower triangle is read). Returns false,
// leaving X unspecified, when a pivot is not positive (S not positive definite or NaN).
template <int M, int N>
bool spd_solve(const Eigen::Matrix<double, M, M>& S, const Eigen::Matrix<double, M, N>& B,
               Eigen::Matrix<double, M, N>& X) {
  // inv[j] = 1 / L(j, j): a division per column, not one per element (divisions are slow).
  double L[M][M] = {}, inv[M];
#pragma GCC unroll 5
  for (int j = 0; j < M; ++j) {
    double d = S(j, j);
#pragma GCC unroll 5
    for (int k = 0; k < j; ++k) d -= L[j][k] * L[j][k];
    if (!(d > 0)) return false;
    L[j][j] = std::sqrt(d);
    inv[j] = 1.0 / L[j][j];
#pragma GCC unroll 5
    for (int i = j + 1; i < M; ++i) {
      double s = S(i, j);
#pragma GCC unroll 5
      for (int k = 0; k < j; ++k) s -= L[i][k] * L[j][k];
      L[i][j] = s * inv[j];
    }
  }
#pragma GCC unroll 5
  for (int c = 0; c < N; ++c) {
    double y[M];
#pragma GCC unroll 5
    for (int i = 0; i < M; ++i) {  // L y = b
      double s = B(i, c);
#pragma GCC unroll 5
      for (int k = 0; k < i; ++k) s -= L[i][k] * y[k];
      y[i] = s * inv[i];
    }
#pragma GCC unroll 5
    for (int i = M - 1; i >= 0; --i) {  // L^T x = y
      double s = y[i];
#pragma GCC unroll 5
      for (int k = i + 1; k < M; ++k) s -= L[k][i] * X(k, c);
      X(i, c) = s * inv[i];
    }
  }
  return true;
}

}  // namespace driftflow::detail
