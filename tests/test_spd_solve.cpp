// detail::spd_solve (stages/akf/spd_solve.hpp): X = S^-1 B by Cholesky, checked by the
// definition (S X = B) and against Eigen's LLT.
#include <cmath>
#include <limits>

#include <Eigen/Cholesky>
#include <doctest/doctest.h>

#include "akf/spd_solve.hpp"
#include "support.hpp"

namespace {

template <int M>
void check_random(std::uint64_t seed) {
  test::Noise noise(seed);
  using Mat = Eigen::Matrix<double, M, M>;
  for (int trial = 0; trial < 200; ++trial) {
    Mat G, B;
    for (int i = 0; i < M; ++i) {
      for (int j = 0; j < M; ++j) {
        G(i, j) = noise.normal();
        B(i, j) = noise.normal();
      }
    }
    const Mat S = G * G.transpose() + 0.1 * Mat::Identity();  // symmetric positive definite
    Mat X;
    REQUIRE(driftflow::detail::spd_solve(S, B, X));
    CHECK((S * X - B).cwiseAbs().maxCoeff() <= 1e-9 * (1 + B.cwiseAbs().maxCoeff()));
    const Mat want = S.llt().solve(B);
    CHECK((X - want).cwiseAbs().maxCoeff() <= 1e-9 * (1 + want.cwiseAbs().maxCoeff()));
  }
}

}  // namespace

TEST_CASE("spd_solve solves S X = B for symmetric positive definite S, m = 2..5") {
  check_random<2>(1);
  check_random<3>(2);
  check_random<4>(3);
  check_random<5>(4);
}

TEST_CASE("spd_solve refuses a matrix that is not positive definite") {
  Eigen::Matrix2d S;
  S << 1, 2, 2, 1;  // eigenvalues 3 and -1
  Eigen::Matrix2d X;
  CHECK_FALSE(driftflow::detail::spd_solve(S, Eigen::Matrix2d::Identity().eval(), X));
}

TEST_CASE("spd_solve refuses NaN") {
  Eigen::Matrix2d S = Eigen::Matrix2d::Identity();
  S(1, 1) = std::numeric_limits<double>::quiet_NaN();
  Eigen::Matrix2d X;
  CHECK_FALSE(driftflow::detail::spd_solve(S, Eigen::Matrix2d::Identity().eval(), X));
}
