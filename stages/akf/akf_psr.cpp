#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <type_traits>
#include <variant>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include <driftflow/akf_psr.hpp>
#include <driftflow/ar1_kalman.hpp>
#include <driftflow/error.hpp>
#include <driftflow/rest_level.hpp>

#include "spd_solve.hpp"

namespace driftflow {

struct AkfPsr::Impl {
  virtual ~Impl() = default;
  virtual double update(double z) = 0;
  virtual double predict_only() = 0;
  virtual double r_now() const = 0;
  virtual Eigen::MatrixXd r_matrix() const = 0;
  virtual Eigen::MatrixXd p_matrix() const = 0;
  std::uint64_t motion_samples = 0, motion_episodes = 0, relevels = 0;
  bool moving = false;
};

namespace {

template <int M>
class Filter final : public AkfPsr::Impl {
 public:
  using Vec = Eigen::Matrix<double, M, 1>;
  using Mat = Eigen::Matrix<double, M, M>;

  // `model`: the neighbour model, already holding the prior's last n_max values.
  Filter(std::span<const double> prior, const AkfPsrOptions& o, NeighbourModel<M>&& model)
      : o_(o), model_(std::move(model)), span_((M - 1) * o.tau) {
    z_.assign(static_cast<std::size_t>(span_) + 1, 0.0);
    for (int i = 0; i <= span_; ++i)
      push_z(prior[prior.size() - 1 - static_cast<std::size_t>(span_ - i)]);
    Q_ = o.q * Mat::Identity();
    R_ = o.r * Mat::Identity();
    P_ = o.p0 * Mat::Identity();
    b_pow_ = o.b;
    double sum = 0;
    for (double y : prior) sum += y;
    level_ = sum / static_cast<double>(prior.size());
    last_z_ = prior.back();
    // A tenth of the prior: longer than the steady part of any turn of the harness, short
    // enough that a lane whose bias moved during a motion rests again within seconds.
    window_.assign(std::max<std::size_t>(50, prior.size() / 10), 0.0);
    r_lo_ = o.r / o.r_bound;
    r_hi_ = o.r * o.r_bound;
  }

  double update(double z) override {
    if (o_.adaptive == Adaptive::motion) return update_motion(z);
    Mat A;
    Vec x_pred;
    predict(A, x_pred);
    const Mat P_pred = A * P_ * A.transpose() + Q_;  // eq. 23
    push_z(z);
    return correct(x_pred, P_pred);
  }

  double predict_only() override {
    Mat A;
    Vec x_pred;
    predict(A, x_pred);
    if (moving) {
      // No measurement while moving: the motion goes on as far as anyone knows. The history
      // repeats the last measurement; the store and P wait for rest, as for a measured one.
      push_z(last_z_);
      ++motion_samples;
      return last_z_ + offset_;
    }
    P_ = A * P_ * A.transpose() + Q_;
    const double out = x_pred(M - 1);
    push_z(out);
    model_.push(out);
    return out + offset_;
  }

  double r_now() const override { return R_.trace() / M; }
  Eigen::MatrixXd r_matrix() const override { return R_; }
  Eigen::MatrixXd p_matrix() const override { return P_; }

 private:
  // The Kalman update with the measurement history (eqs. 24-27); stores the output and returns
  // it plus the offset.
  double correct(const Vec& x_pred, const Mat& P_pred) {
    const Vec nu = measurement() - x_pred;  // innovation
    if (o_.adaptive == Adaptive::sage_husa) adapt_r(nu, P_pred);
    // K = P- (P- + R)^-1 (eq. 24). P- and S are symmetric, so K^T = S^-1 P-.
    const Mat S = P_pred + R_;
    Mat Kt;
    if (!detail::spd_solve(S, P_pred, Kt)) Kt = S.llt().solve(P_pred);  // NaN in, NaN out
    const Mat K = Kt.transpose();
    const Vec x_post = x_pred + K * nu;       // eq. 25
    P_ = (Mat::Identity() - K) * P_pred;      // eq. 27
    P_ = 0.5 * (P_ + P_.transpose()).eval();  // keep it symmetric against drift
    const double out = x_post(M - 1);
    model_.push(out);  // the compensated value is the next a-priori value
    // The rest level follows slow bias changes, with the memory of the store.
    level_ += (out - level_) / static_cast<double>(o_.n_max);
    return out + offset_;
  }

  // adaptive: motion (include/driftflow/akf_psr.hpp, docs/MOTION.md). The filter works in
  // coordinates y = z - offset, where the offset is the shift of the rest level found after a
  // motion (0 until then).
  double update_motion(double z) {
    Mat A;
    Vec x_pred;
    predict(A, x_pred);
    Mat P_pred = A * P_ * A.transpose() + Q_;
    last_z_ = z - offset_;
    push_window(z);
    const double g = o_.motion_gate;
    // Is y at the rest level at all (a gyro at rest measures its bias plus noise)?
    auto off_level = [&](double y) { return (y - level_) * (y - level_) > g * o_.r; };
    if (!moving) {
      // ... and can the rest model explain it (its innovation)?
      const double nu_m = last_z_ - x_pred(M - 1);
      const double s = P_pred(M - 1, M - 1) + R_(M - 1, M - 1);
      if (nu_m * nu_m > g * s || off_level(last_z_)) {
        moving = true;
        ++motion_episodes;
        rest_run_ = 0;
      }
    } else {
      // Steady for a whole window, but at another level: the bias has moved (or the device
      // turns at a constant rate, which a gyro cannot tell from a bias). That level becomes
      // the rest level, by a shift of the filter's coordinates, and the lane can rest again.
      if (window_n_ == window_.size()) {
        const double n = static_cast<double>(window_n_);
        const double mean = window_sum_ / n;
        const double var = (window_sq_ - n * mean * mean) / (n - 1);
        if (var <= kSteady * o_.r && off_level(mean - offset_)) {
          offset_ = mean - level_;
          last_z_ = z - offset_;
          ++relevels;
          rest_run_ = 0;
        }
      }
      // Back at the level from before a shift (a constant-rate turn that ended): home again.
      if (offset_ != 0 && !off_level(z)) {
        offset_ = 0;
        last_z_ = z;
      }
      rest_run_ = off_level(last_z_) ? 0 : rest_run_ + 1;
      // At rest again once rest_hold samples, and a whole phase vector of them (span + 1),
      // are at the rest level: the measurement history then holds no motion.
      if (rest_run_ >= std::max(o_.rest_hold, span_ + 1)) {
        moving = false;
        P_ = o_.p0 * Mat::Identity();  // the state estimate is stale: start afresh
        P_pred = A * P_ * A.transpose() + Q_;
      }
    }
    push_z(last_z_);
    if (moving) {
      // Motion passes. Nothing enters the store: the library keeps the dynamics of rest, so
      // compensation resumes from it as soon as the lane rests; P waits too.
      ++motion_samples;
      return z;
    }
    return correct(x_pred, P_pred);
  }

  // The last inputs, for the steadiness test, with their running sums (a window of rest noise
  // in normalised units is O(1), so the sums lose nothing that matters over 50 samples).
  void push_window(double z) {
    if (window_n_ == window_.size()) {
      const double old = window_[window_next_];
      window_sum_ -= old;
      window_sq_ -= old * old;
    } else {
      ++window_n_;
    }
    window_[window_next_] = z;
    window_sum_ += z;
    window_sq_ += z * z;
    window_next_ = (window_next_ + 1) % window_.size();
  }

  // Neighbours, transition and prediction (eqs. 18-22).
  void predict(Mat& A, Vec& x_pred) {
    // The prediction depends on the store only: made once per value pushed.
    if (pred_valid_ && pred_count_ == model_.values_pushed()) {
      A = A_cache_;
      x_pred = x_cache_;
      return;
    }
    predict_from_store(A, x_pred);
    A_cache_ = A;
    x_cache_ = x_pred;
    pred_count_ = model_.values_pushed();
    pred_valid_ = true;
  }

  void predict_from_store(Mat& A, Vec& x_pred) {
    const auto nb = model_.nearest(o_.l);
    const Vec x = model_.state();
    Vec mean = Vec::Zero(), mean_next = Vec::Zero();
    for (const Neighbour& n : nb) {
      mean += model_.point(n.index);
      mean_next += model_.point(n.index + 1);
    }
    mean /= static_cast<double>(nb.size());
    mean_next /= static_cast<double>(nb.size());
    if (o_.transition == Transition::paper) {
      // A = X_k X_bar^T / (X_bar^T X_bar): the rank-one matrix with A X_bar = X_k. A zero mean
      // (possible only on data exactly centred) leaves no direction; fall back to A = I, the
      // plain nearest-neighbour forecast X- = X_bar+.
      const double den = mean.squaredNorm();
      A = den > 0 ? Mat(x * mean.transpose() / den) : Mat::Identity();
      x_pred = A * mean_next;
    } else {
      Mat G = Mat::Zero(), C = Mat::Zero();  // G = D D^T, C = E D^T
      for (const Neighbour& n : nb) {
        const Vec d = model_.point(n.index) - mean;
        const Vec e = model_.point(n.index + 1) - mean_next;
        G.noalias() += d * d.transpose();
        C.noalias() += e * d.transpose();
      }
      // lambda > 0 even when every neighbour is the same point (quantised data): then D = 0,
      // C = 0 and A = 0, the forecast X_bar+.
      const double lambda = std::max(o_.ridge * G.trace(), std::numeric_limits<double>::min());
      G.diagonal().array() += lambda;
      // A = C (G + lambda I)^-1, G symmetric
      Mat At;
      if (!detail::spd_solve(G, Mat(C.transpose()), At)) At = G.llt().solve(C.transpose());
      A = At.transpose();
      x_pred = mean_next + A * (x - mean);
    }
  }

  // Sage-Husa fading-memory estimate of R: R = (1 - d) R + d (nu nu^T - P-), with
  // d_k = (1 - b) / (1 - b^(k+1)) and k = 1, 2, ... counting the updates. Counting from 1 (not
  // 0, where d = 1 would discard R) keeps weight b / (1 + b) on the prior's r in the first step.
  // nu nu^T has rank one, so the estimate is often indefinite; and an R that grows without bound
  // lowers the gain until the filter runs on its own stored outputs, which can diverge. So R is
  // made symmetric and its eigenvalues are clamped to [r / r_bound, r * r_bound].
  void adapt_r(const Vec& nu, const Mat& P_pred) {
    b_pow_ *= o_.b;
    const double d = (1.0 - o_.b) / (1.0 - b_pow_);
    Mat cand = (1.0 - d) * R_ + d * (nu * nu.transpose() - P_pred);
    cand = 0.5 * (cand + cand.transpose()).eval();
    const Eigen::SelfAdjointEigenSolver<Mat> eig(cand);
    const Vec lambda = eig.eigenvalues().cwiseMax(r_lo_).cwiseMin(r_hi_);
    R_ = eig.eigenvectors() * lambda.asDiagonal() * eig.eigenvectors().transpose();
    R_ = 0.5 * (R_ + R_.transpose()).eval();
  }

  void push_z(double z) { z_[z_count_++ % z_.size()] = z; }
  // [z_{n-span}, z_{n-span+tau}, ..., z_n] with z_n the newest measurement.
  Vec measurement() const {
    Vec Z;
    const std::uint64_t newest = z_count_ - 1;
    for (int d = 0; d < M; ++d) {
      Z(d) = z_[(newest - static_cast<std::uint64_t>(span_ - d * o_.tau)) % z_.size()];
    }
    return Z;
  }

  AkfPsrOptions o_;
  NeighbourModel<M> model_;
  int span_;
  std::vector<double> z_;  // the last span + 1 normalised measurements, a ring
  std::uint64_t z_count_ = 0;
  Mat P_, Q_, R_;
  // The variance of a steady window, in units of r: a window of 50 or more samples of rest
  // noise exceeds 2 r with probability below 1e-4 (chi-square, 49 dof).
  static constexpr double kSteady = 2.0;
  int rest_run_ = 0;            // motion: measurements in a row at the rest level while moving
  double level_ = 0;            // motion: the rest level (bias), in filter coordinates
  double offset_ = 0;           // motion: normalised input minus filter coordinates
  double last_z_ = 0;           // motion: the last measurement, in filter coordinates
  std::vector<double> window_;  // motion: the last max(50, n_prior / 10) inputs, a ring
  std::size_t window_n_ = 0, window_next_ = 0;
  double window_sum_ = 0, window_sq_ = 0;
  bool pred_valid_ = false;
  std::uint64_t pred_count_ = 0;  // the store's count when the cached prediction was made
  Mat A_cache_;
  Vec x_cache_;
  double b_pow_ = 0;            // b^(k+1) for the Sage-Husa weight of update k
  double r_lo_ = 0, r_hi_ = 0;  // the range of R's eigenvalues under sage_husa
};

}  // namespace

AkfPsr::AkfPsr(std::span<const double> prior, const AkfPsrOptions& options)
    : AkfPsr(prior, options, AnyNeighbourModel{}) {}

AkfPsr::AkfPsr(std::span<const double> prior, const AkfPsrOptions& options,
               AnyNeighbourModel neighbours)
    : options_(options) {
  AkfPsrOptions& o = options_;
  if (o.l == 0) o.l = 2 * o.m + 2;
  check_phase_space(o.m, o.tau, o.l, o.theiler, prior.size());
  if (o.n_max == 0) o.n_max = static_cast<int>(prior.size());
  if (static_cast<std::size_t>(o.n_max) < prior.size()) {
    throw Error("n_max = " + std::to_string(o.n_max) + " is smaller than the prior window (" +
                std::to_string(prior.size()) + " samples); n_max >= n_min");
  }
  check_param(akf_params::ridge, o.ridge);
  check_param(akf_params::b, o.b);
  check_param(akf_params::r_bound, o.r_bound);
  check_param(akf_params::motion_gate, o.motion_gate);
  check_param(akf_params::rest_hold, o.rest_hold);
  const Ar1Fit fit = fit_ar1(prior);  // also rejects non-finite and constant priors
  if (o.r < 0) o.r = fit.variance;
  if (o.q < 0) o.q = fit.w;
  if (o.p0 < 0) o.p0 = o.r;
  if (o.adaptive == Adaptive::rest_level) {
    if (!(o.min_rate >= 0))
      throw Error("min_rate must be 0 (half the prior's long-run std) or positive");
    rest_ = std::make_unique<RestLevel>(
        prior,
        RestLevelOptions{.r = o.r, .phi = fit.phi, .min_rate = o.min_rate, .gate = o.motion_gate});
  }
  check_param(akf_params::r, o.r);
  check_param(akf_params::q, o.q);
  check_param(akf_params::p0, o.p0);
  const std::size_t keep = std::min(prior.size(), static_cast<std::size_t>(o.n_max));
  if (neighbours.index() == 0) {
    neighbours = make_neighbour_model(o.m, o.tau, o.n_max, o.theiler, o.search);
    std::visit(
        [&](auto& nm) {
          if constexpr (!std::is_same_v<std::decay_t<decltype(nm)>, std::monostate>) {
            for (std::size_t i = prior.size() - keep; i < prior.size(); ++i) nm.push(prior[i]);
          }
        },
        neighbours);
  }
  // A model built elsewhere (the neighbours stage) must be the one these options describe.
  std::visit(
      [&](auto& nm) {
        using T = std::decay_t<decltype(nm)>;
        if constexpr (!std::is_same_v<T, std::monostate>) {
          if (dimension_of(neighbours) != o.m || nm.tau() != o.tau || nm.n_max() != o.n_max ||
              nm.values_pushed() != keep) {
            throw Error(
                "the neighbour model (m = " + std::to_string(dimension_of(neighbours)) +
                ", tau = " + std::to_string(nm.tau()) + ", n_max = " + std::to_string(nm.n_max()) +
                ", " + std::to_string(nm.values_pushed()) +
                " values) does not match the filter (m = " + std::to_string(o.m) +
                ", tau = " + std::to_string(o.tau) + ", n_max = " + std::to_string(o.n_max) + ", " +
                std::to_string(keep) + " prior values)");
          }
          impl_ = std::make_unique<Filter<T::kDimension>>(prior, o, std::move(nm));
        }
      },
      neighbours);
}

AkfPsr::~AkfPsr() = default;
AkfPsr::AkfPsr(AkfPsr&&) noexcept = default;
AkfPsr& AkfPsr::operator=(AkfPsr&&) noexcept = default;

double AkfPsr::update(double z) {
  return rest_ ? rest_->update(z) : impl_->update(z);
}
double AkfPsr::predict_only() {
  return rest_ ? rest_->missing() : impl_->predict_only();
}
double AkfPsr::r_now() const {
  return impl_->r_now();
}
std::uint64_t AkfPsr::motion_samples() const {
  return rest_ ? rest_->motion_samples() : impl_->motion_samples;
}
std::uint64_t AkfPsr::motion_episodes() const {
  return rest_ ? rest_->motion_episodes() : impl_->motion_episodes;
}
bool AkfPsr::moving() const {
  return rest_ ? rest_->moving() : impl_->moving;
}
Eigen::MatrixXd AkfPsr::measurement_covariance() const {
  return impl_->r_matrix();
}
Eigen::MatrixXd AkfPsr::state_covariance() const {
  return impl_->p_matrix();
}

}  // namespace driftflow
