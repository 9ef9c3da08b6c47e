// An AKF-PSR written straight from the specification (sections 4-6), for tests only: dynamic
// Eigen sizes, a brute-force neighbour scan with std::sort, an LU solve, every definition
// spelled out, no incremental index. It shares no code with the library.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <deque>
#include <limits>
#include <optional>
#include <utility>
#include <vector>

#include <Eigen/Dense>

namespace test {

struct ReferenceOptions {
  int tau = 1, m = 2, l = 0, n_max = 0, theiler = 0;
  bool local_linear = false, sage_husa = false;
  double q = -1, r = -1, ridge = 1e-6, b = 0.97, r_bound = 10;
};

class ReferenceAkf {
 public:
  ReferenceAkf(const std::vector<double>& prior, const ReferenceOptions& o) : o_(o) {
    if (o_.l == 0) o_.l = 2 * o_.m + 2;
    if (o_.n_max == 0) o_.n_max = static_cast<int>(prior.size());
    const std::size_t keep = std::min<std::size_t>(prior.size(), o_.n_max);
    for (std::size_t i = prior.size() - keep; i < prior.size(); ++i) store_.push_back(prior[i]);
    first_ = prior.size() - keep;
    z_ = prior;
    // r = sample variance; q = variance of the AR(1) residuals of the demeaned prior.
    const double n = static_cast<double>(prior.size());
    double mu = 0;
    for (double v : prior) mu += v;
    mu /= n;
    double ss = 0, num = 0, den = 0;
    for (std::size_t k = 0; k < prior.size(); ++k) {
      ss += (prior[k] - mu) * (prior[k] - mu);
      if (k) {
        num += (prior[k] - mu) * (prior[k - 1] - mu);
        den += (prior[k - 1] - mu) * (prior[k - 1] - mu);
      }
    }
    const double phi = num / den;
    std::vector<double> e;
    for (std::size_t k = 1; k < prior.size(); ++k)
      e.push_back((prior[k] - mu) - phi * (prior[k - 1] - mu));
    double em = 0;
    for (double v : e) em += v;
    em /= static_cast<double>(e.size());
    double es = 0;
    for (double v : e) es += (v - em) * (v - em);
    r0_ = o_.r >= 0 ? o_.r : ss / (n - 1);
    const double q = o_.q >= 0 ? o_.q : es / static_cast<double>(e.size() - 1);
    const int m = o_.m;
    Q_ = q * Eigen::MatrixXd::Identity(m, m);
    R_ = r0_ * Eigen::MatrixXd::Identity(m, m);
    P_ = r0_ * Eigen::MatrixXd::Identity(m, m);
  }

  // A measurement, or nullopt for a missing one; returns the output.
  double step(std::optional<double> z) {
    const int m = o_.m, span = (m - 1) * o_.tau;
    const std::uint64_t newest = first_ + store_.size() - 1;
    const std::uint64_t k = newest - span;  // the state X_k
    const Eigen::VectorXd x = point(k);
    std::vector<std::pair<double, std::uint64_t>> all;
    for (std::uint64_t i = first_; i < k; ++i) {
      if (k - i <= static_cast<std::uint64_t>(o_.theiler)) continue;
      const Eigen::VectorXd p = point(i);
      double d2 = 0;
      for (int d = 0; d < m; ++d) d2 += (p(d) - x(d)) * (p(d) - x(d));
      all.emplace_back(d2, i);
    }
    std::sort(all.begin(), all.end());  // by distance, then by index: the older first
    Eigen::VectorXd mean = Eigen::VectorXd::Zero(m), next = Eigen::VectorXd::Zero(m);
    for (int j = 0; j < o_.l; ++j) {
      mean += point(all[j].second);
      next += point(all[j].second + 1);
    }
    mean /= o_.l;
    next /= o_.l;
    Eigen::MatrixXd A(m, m);
    Eigen::VectorXd xp(m);
    if (!o_.local_linear) {
      A = x * mean.transpose() / mean.squaredNorm();
      xp = A * next;
    } else {
      Eigen::MatrixXd D(m, o_.l), E(m, o_.l);
      for (int j = 0; j < o_.l; ++j) {
        D.col(j) = point(all[j].second) - mean;
        E.col(j) = point(all[j].second + 1) - next;
      }
      Eigen::MatrixXd G = D * D.transpose();
      const double lambda = std::max(o_.ridge * G.trace(), std::numeric_limits<double>::min());
      G += lambda * Eigen::MatrixXd::Identity(m, m);
      A = E * D.transpose() * G.inverse();
      xp = next + A * (x - mean);
    }
    const Eigen::MatrixXd Pp = A * P_ * A.transpose() + Q_;
    double out;
    if (z) {
      z_.push_back(*z);
      Eigen::VectorXd Z(m);
      for (int d = 0; d < m; ++d) Z(d) = z_[z_.size() - 1 - span + d * o_.tau];
      const Eigen::VectorXd nu = Z - xp;
      if (o_.sage_husa) {
        ++updates_;
        const double dk = (1 - o_.b) / (1 - std::pow(o_.b, updates_ + 1));
        Eigen::MatrixXd c = (1 - dk) * R_ + dk * (nu * nu.transpose() - Pp);
        c = 0.5 * (c + c.transpose()).eval();
        Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(c);
        Eigen::VectorXd ev = eig.eigenvalues();
        for (int d = 0; d < m; ++d) ev(d) = std::clamp(ev(d), r0_ / o_.r_bound, r0_ * o_.r_bound);
        R_ = eig.eigenvectors() * ev.asDiagonal() * eig.eigenvectors().transpose();
      }
      const Eigen::MatrixXd K = Pp * (Pp + R_).inverse();
      const Eigen::VectorXd xu = xp + K * nu;
      P_ = (Eigen::MatrixXd::Identity(m, m) - K) * Pp;
      out = xu(m - 1);
    } else {
      P_ = Pp;
      out = xp(m - 1);
      z_.push_back(out);
    }
    store_.push_back(out);
    if (store_.size() > static_cast<std::size_t>(o_.n_max)) {
      store_.pop_front();
      ++first_;
    }
    return out;
  }

 private:
  Eigen::VectorXd point(std::uint64_t i) const {
    Eigen::VectorXd p(o_.m);
    for (int d = 0; d < o_.m; ++d) p(d) = store_[i - first_ + d * o_.tau];
    return p;
  }

  ReferenceOptions o_;
  std::deque<double> store_;
  std::uint64_t first_ = 0;
  std::vector<double> z_;
  Eigen::MatrixXd P_, Q_, R_;
  double r0_ = 0;
  int updates_ = 0;
};

}  // namespace test
