#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <type_traits>
#include <variant>
#include <vector>

#include <Eigen/Cholesky>

#include <driftflow/adaptive_rule.hpp>
#include <driftflow/akf_psr.hpp>
#include <driftflow/ar1_kalman.hpp>
#include <driftflow/error.hpp>

#include "spd_solve.hpp"

namespace driftflow {

struct AkfPsr::Impl {
  virtual ~Impl() = default;
  virtual double update(double z) = 0;
  virtual double predict_only() = 0;
  virtual double r_now() const = 0;
  virtual Eigen::MatrixXd r_matrix() const = 0;
  virtual Eigen::MatrixXd p_matrix() const = 0;
};

namespace {

// The value the filter stores, its output, checked. The filter works in the normalised
// coordinates of its prior window: its middle 0, its half-range 1. No source lets through a
// value more than max_excursion (at most 1e12) of those half-ranges from the middle, and the
// filter's estimate follows its inputs; one beyond kDivergedAt, a thousand times farther, or
// not a number, means the filter diverged: its stored outputs feed its next predictions, so an
// unstable transition grows without bound (to inf and NaN, or to an output that overflows when
// it is scaled back). Stop at the first such output and say why, rather than hand it on (0.1.0
// wrote NaN to the end of the lane; a sink then failed on it, naming itself). A rule's own
// output (a measurement let through as motion) is not the filter's and is not checked here.
constexpr double kDivergedAt = 1e15;
[[noreturn, gnu::cold]] void diverged(double out, double z, const AkfPsrOptions& o) {
  const auto half_ranges = [](double v) {
    char text[32];
    std::snprintf(text, sizeof text, "%.3g", std::fabs(v));
    return std::string(text) + " half-ranges of the prior window from its middle";
  };
  if (std::isfinite(z) && std::fabs(z) > kDivergedAt) {
    // Not the filter's doing: the measurement itself was that far (the Compensator takes any
    // finite value; the sources hold such a value as a bad row, max_excursion).
    throw Error("the measurement is " + half_ranges(z) +
                ", no reading of a gyro, and so is the filter's output: hold such values out "
                "(the file and serial sources count them as bad rows, max_excursion)");
  }
  std::string why = std::isfinite(out) ? "the filter's output is " + half_ranges(out)
                                       : std::string("the filter's output is not a finite number");
  why += ": it diverged (its stored outputs feed its predictions)";
  if (o.transition == Transition::local_linear) {
    why +=
        "; the local_linear transition, a least-squares fit on the neighbours, can be "
        "unstable on motion the library does not hold: try transition: paper";
  }
  throw Error(why);
}
// `z`: the measurement of this step, NaN for a missing one.
double checked_output(double out, double z, const AkfPsrOptions& o) {
  if (!(std::fabs(out) <= kDivergedAt)) diverged(out, z, o);
  return out;
}

template <int M>
class Filter final : public AkfPsr::Impl {
 public:
  using Vec = Eigen::Matrix<double, M, 1>;
  using Mat = Eigen::Matrix<double, M, M>;

  // `model`: the neighbour model, already holding the prior's last n_max values. `rule`: the
  // adaptive rule, owned by the AkfPsr, which outlives this.
  Filter(std::span<const double> prior, const AkfPsrOptions& o, NeighbourModel<M>&& model,
         AdaptiveRule& rule)
      : o_(o), model_(std::move(model)), rule_(rule), span_((M - 1) * o.tau) {
    z_.assign(static_cast<std::size_t>(span_) + 1, 0.0);
    for (int i = 0; i <= span_; ++i)
      push_z(prior[prior.size() - 1 - static_cast<std::size_t>(span_ - i)]);
    Q_ = o.q * Mat::Identity();
    R_ = o.r * Mat::Identity();
    P_ = o.p0 * Mat::Identity();
  }

  double update(double z) override {
    Mat A;
    Vec x_pred;
    predict(A, x_pred);
    Mat P_pred = A * P_ * A.transpose() + Q_;  // eq. 23
    const Verdict v =
        rule_.measure(z, {.x = x_pred(M - 1), .s = P_pred(M - 1, M - 1) + R_(M - 1, M - 1)});
    if (v.restart) {
      P_ = o_.p0 * Mat::Identity();
      P_pred = A * P_ * A.transpose() + Q_;
    }
    push_z(v.y.value_or(z));
    if (v.pass) return v.out;
    return correct(x_pred, P_pred);
  }

  double predict_only() override {
    Mat A;
    Vec x_pred;
    predict(A, x_pred);
    const Verdict v = rule_.missing();
    if (v.pass) {
      push_z(v.y.value_or(x_pred(M - 1)));
      return v.out;
    }
    P_ = A * P_ * A.transpose() + Q_;
    const double out = checked_output(x_pred(M - 1), std::numeric_limits<double>::quiet_NaN(), o_);
    push_z(out);
    model_.push(out);
    return rule_.output(out, false);
  }

  double r_now() const override { return R_.trace() / M; }
  Eigen::MatrixXd r_matrix() const override { return R_; }
  Eigen::MatrixXd p_matrix() const override { return P_; }

 private:
  // The Kalman update with the measurement history (eqs. 24-27); stores the output and returns
  // it as the rule maps it.
  double correct(const Vec& x_pred, const Mat& P_pred) {
    const Vec nu = measurement() - x_pred;  // innovation
    rule_.adapt(R_, nu, P_pred);
    Mat K;
    if (!rule_.gain(K, P_pred, R_)) {
      // K = P- (P- + R)^-1 (eq. 24). P- and S are symmetric, so K^T = S^-1 P-.
      const Mat S = P_pred + R_;
      Mat Kt;
      if (!detail::spd_solve(S, P_pred, Kt)) Kt = S.llt().solve(P_pred);  // NaN in, NaN out
      K = Kt.transpose();
    }
    const Vec x_post = x_pred + K * nu;       // eq. 25
    P_ = (Mat::Identity() - K) * P_pred;      // eq. 27
    P_ = 0.5 * (P_ + P_.transpose()).eval();  // keep it symmetric against drift
    const double out = checked_output(x_post(M - 1), z_[(z_count_ - 1) % z_.size()], o_);
    model_.push(out);  // the compensated value is the next a-priori value
    return rule_.output(out, true);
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
  AdaptiveRule& rule_;
  int span_;
  std::vector<double> z_;  // the last span + 1 normalised measurements, a ring
  std::uint64_t z_count_ = 0;
  Mat P_, Q_, R_;
  bool pred_valid_ = false;
  std::uint64_t pred_count_ = 0;  // the store's count when the cached prediction was made
  Mat A_cache_;
  Vec x_cache_;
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
    throw ArgumentError("n_max = " + std::to_string(o.n_max) +
                        " is smaller than the prior window (" + std::to_string(prior.size()) +
                        " samples); n_max >= n_min");
  }
  check_fields<AkfParams>(akf_fields, o);  // q, r and p0 again below, once defaulted
  const Ar1Fit fit = fit_ar1(prior);       // also rejects non-finite and constant priors
  if (o.r < 0) o.r = fit.variance;
  if (o.q < 0) o.q = fit.w;
  if (o.p0 < 0) o.p0 = o.r;
  check_param(akf_params::r, o.r);
  check_param(akf_params::q, o.q);
  check_param(akf_params::p0, o.p0);
  rule_type_ = &driftflow::rule_type(o.adaptive.str());
  // The rule's own parameters: as given in rule_values (a stage's values), else their defaults.
  ParamValues values(rule_type_->params);
  for (const ParamSpec* p : rule_type_->params) {
    if (!o.rule_values.has(*p)) continue;
    if (p->type == ParamType::text)
      values.set(*p, ParamValue(o.rule_values.text(*p)));
    else if (p->type == ParamType::text_list)
      values.set(*p, ParamValue(o.rule_values.list(*p)));
    else
      values.set(*p, o.rule_values.number(*p));
  }
  rule_ = rule_type_->make({prior, o, fit.phi, values});
  if (!rule_) throw Error("adaptive rule '" + o.adaptive.str() + "' made no rule");
  // A rule that makes every output itself needs no phase space: a model built by the
  // neighbours stage is dropped unused.
  if (!rule_type_->uses_model) return;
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
          impl_ = std::make_unique<Filter<T::kDimension>>(prior, o, std::move(nm), *rule_);
        }
      },
      neighbours);
}

AkfPsr::~AkfPsr() = default;
AkfPsr::AkfPsr(AkfPsr&&) noexcept = default;
AkfPsr& AkfPsr::operator=(AkfPsr&&) noexcept = default;

// Without a filter the rule makes every output (rest_level): its verdicts pass.
double AkfPsr::update(double z) {
  if (impl_) return impl_->update(z);
  const Verdict v = rule_->measure(z, {});
  if (!v.pass) throw Error("adaptive rule " + rule_type_->name + " made no output");
  return v.out;
}
double AkfPsr::predict_only() {
  if (impl_) return impl_->predict_only();
  const Verdict v = rule_->missing();
  if (!v.pass) throw Error("adaptive rule " + rule_type_->name + " made no output");
  return v.out;
}
double AkfPsr::r_now() const {
  return impl_ ? impl_->r_now() : options_.r;
}
std::uint64_t AkfPsr::motion_samples() const {
  return rule_->motion_samples();
}
std::uint64_t AkfPsr::motion_episodes() const {
  return rule_->motion_episodes();
}
bool AkfPsr::moving() const {
  return rule_->moving();
}
Eigen::MatrixXd AkfPsr::measurement_covariance() const {
  return impl_ ? impl_->r_matrix()
               : Eigen::MatrixXd(options_.r * Eigen::MatrixXd::Identity(options_.m, options_.m));
}
Eigen::MatrixXd AkfPsr::state_covariance() const {
  return impl_ ? impl_->p_matrix()
               : Eigen::MatrixXd(options_.p0 * Eigen::MatrixXd::Identity(options_.m, options_.m));
}

bool AkfParams::lets_motion_through() const {
  return driftflow::lets_motion_through(adaptive);
}

bool AkfParams::outputs_rest_level() const {
  return adaptive == Adaptive::rest_level;
}

void AkfParams::check_rule() const {
  try {
    rule_type(adaptive.str());
  } catch (const Error& e) {
    throw ArgumentError(std::string(akf_params::adaptive.name) + ": " + e.what());
  }
}

void AkfParams::check_behind_clip(bool stream_clip, bool in_yaml) const {
  check_rule_behind_clip(adaptive, stream_clip, in_yaml);
}

void AkfParams::use_fixed_filter() {
  adaptive = Adaptive::none;
}

std::string AkfParams::describe() const {
  ParamValues v(akf_params::all);
  write_fields<AkfParams>(akf_fields, *this, v);
  std::string s;
  for (const ParamSpec* p : akf_params::all) {
    if (p->type != ParamType::choice && p->type != ParamType::text) continue;
    s += (s.empty() ? "" : ", ") + std::string(p->name) + " " + v.describe(*p);
  }
  return s;
}

AkfParams AkfParams::in_normalised_units(double scale) const {
  ParamValues v(akf_params::all);
  write_fields<AkfParams>(akf_fields, *this, v);
  for (const ParamField<AkfParams>& f : akf_fields) {
    if (f.spec->unit == "lane units") v.set(*f.spec, f.number(*this) / scale);
  }
  AkfParams out;
  read_fields<AkfParams>(akf_fields, out, ValuesSource(v));
  return out;
}

bool is_rule_choice(const ParamSpec& p) {
  return &p == &akf_params::adaptive;
}

void check_rule_values(const ParamValues& v, bool stream_clip) {
  const RuleType& chosen = rule_type(v.text(akf_params::adaptive));
  check_rule_behind_clip(RuleName(chosen.name), stream_clip, true);
  for (const ParamSpec* p : chosen.params) {
    if (!v.has(*p)) {
      throw ArgumentError("adaptive rule " + chosen.name + " comes from " + chosen.origin +
                          ", which this pipeline does not load: name it under plugins:");
    }
  }
  for (const RuleType* rule : rule_types()) {
    if (rule == &chosen) continue;
    for (const ParamSpec* p : rule->params) {
      const bool its_own =
          std::find(chosen.params.begin(), chosen.params.end(), p) != chosen.params.end();
      if (!its_own && v.has(*p) && v.given(*p)) {
        throw ArgumentError(std::string(p->name) + " is a parameter of adaptive rule " +
                            rule->name + ", not of " + chosen.name);
      }
    }
  }
  check_builtin_rule_params(v, chosen.origin == "built-in" ? chosen.name : "");
  const auto transition = v.choice_as<Transition>(akf_params::transition);
  if (v.has(akf_params::ridge) && v.given(akf_params::ridge) &&
      transition != Transition::local_linear) {
    throw ArgumentError("ridge is a parameter of transition local_linear, not of " +
                        std::string(choice_name(akf_params::transition, transition)));
  }
}

}  // namespace driftflow
