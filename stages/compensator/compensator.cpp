// The whole per-lane chain of stages (clip, normalise, C-C, neighbours, AKF) behind one push().
#include <cmath>
#include <limits>
#include <string>

#include <driftflow/compensator.hpp>
#include <driftflow/error.hpp>

namespace driftflow {

void validate(const CompensatorOptions& o) {
  check_param(compensator_params::n_min, o.n_min);
  check_param(neighbour_params::n_max, o.n_max);
  check_param(compensator_params::tau, o.tau);
  check_param(compensator_params::m, o.m);
  check_param(neighbour_params::l, o.l);
  if (o.q >= 0) check_param(akf_params::q, o.q);
  if (o.r >= 0) check_param(akf_params::r, o.r);
  if (o.p0 >= 0) check_param(akf_params::p0, o.p0);
  check_param(outlier_clip_params::k_sigma, o.k_sigma);
  check_param(cc_params::t_max, o.t_max);
  check_param(cc_params::m_max, o.m_max);
  check_param(neighbour_params::theiler, o.theiler);
  check_param(akf_params::ridge, o.ridge);
  check_param(akf_params::b, o.b);
  check_param(akf_params::r_bound, o.r_bound);
  if (o.n_max != 0 && o.n_max < o.n_min) {
    throw Error("n_max = " + std::to_string(o.n_max) +
                " must be at least n_min = " + std::to_string(o.n_min));
  }
  if (o.l != 0 && o.m != 0 && o.l <= o.m + 1) {
    throw Error("l = " + std::to_string(o.l) + " must be greater than m + 1 = " +
                std::to_string(o.m + 1) + " (the paper's condition on the neighbours)");
  }
  if (o.m != 0 && o.m > o.m_max) {
    throw Error("m = " + std::to_string(o.m) + " is above m_max = " + std::to_string(o.m_max));
  }
}

Compensator::Compensator(const CompensatorOptions& options) : options_(options) {
  validate(options_);
  prior_.reserve(static_cast<std::size_t>(options_.n_min));
}

Compensator::~Compensator() = default;
Compensator::Compensator(Compensator&&) noexcept = default;
Compensator& Compensator::operator=(Compensator&&) noexcept = default;

double Compensator::push(double raw) {
  // A compensator whose fit failed stays failed: passing raw values on would look like
  // compensation, and collecting more prior would grow without bound.
  if (failure_) throw Error(*failure_);
  const std::uint64_t k = pushed_++;
  if (!fitted_) {
    if (!std::isfinite(raw)) {
      throw Error("sample " + std::to_string(k) + " inside the prior window (n_min = " +
                      std::to_string(options_.n_min) + ") is not a finite number",
                  k);
    }
    prior_.push_back(raw);
    if (prior_.size() == static_cast<std::size_t>(options_.n_min)) {
      try {
        fit();
      } catch (const Error& e) {
        failure_ = e.what();
        prior_.clear();
        prior_.shrink_to_fit();
        throw;
      }
    }
    return raw;
  }
  if (!std::isfinite(raw)) {
    ++nonfinite_;
    if (akf_) akf_->predict_only();
    if (ar1_) ar1_->predict_only();
    return std::numeric_limits<double>::quiet_NaN();
  }
  if (ar1_) return ar1_->update(raw);
  const double z = norm_->forward(clip_->stream(raw));
  return norm_->inverse(akf_->update(z));
}

void Compensator::fit() {
  const CompensatorOptions& o = options_;
  if (o.method == Method::ar1_kf) {
    // The paper's baseline is fitted on the raw prior, not clipped (spec section 7).
    ar1_.emplace(Ar1Kalman::from_prior(prior_));
  } else {
    clip_.emplace(OutlierClip::fit(prior_, {o.k_sigma, o.clip_apply}));
    std::vector<double> y = prior_;
    clip_->clamp_prior(y);
    norm_.emplace(Normaliser::fit(y));
    for (double& v : y) v = norm_->forward(v);
    int tau = o.tau, m = o.m;
    if (tau == 0 || m == 0) {
      const CcEstimate cc({o.t_max, o.tau_rule, o.m_rule, o.m_max});
      cc_.emplace(cc(y));
      if (tau == 0) tau = cc_->tau;
      if (m == 0) {
        // A given tau with an estimated m: the dimension follows the delay window,
        // m = tau_w / tau + 1 (eq. 12), for the tau in use.
        m = tau == cc_->tau ? cc_->m : cc.dimension(cc_->tau_w, tau);
      }
    }
    AkfPsrOptions a;
    a.tau = tau;
    a.m = m;
    a.l = o.l;
    a.n_max = o.n_max == 0 ? o.n_min : o.n_max;
    a.theiler = o.theiler;
    a.search = o.search;
    a.transition = o.transition;
    a.adaptive = o.adaptive;
    a.q = o.q;
    a.r = o.r;
    a.p0 = o.p0;
    a.ridge = o.ridge;
    a.b = o.b;
    a.r_bound = o.r_bound;
    akf_.emplace(y, a);
  }
  prior_.clear();
  prior_.shrink_to_fit();
  fitted_ = true;
}

int Compensator::tau() const {
  return akf_ ? akf_->tau() : 0;
}
int Compensator::m() const {
  return akf_ ? akf_->m() : 0;
}
int Compensator::l() const {
  return akf_ ? akf_->l() : 0;
}
double Compensator::q() const {
  return akf_ ? akf_->q() : (ar1_ ? ar1_->q() : std::numeric_limits<double>::quiet_NaN());
}
double Compensator::r() const {
  return akf_ ? akf_->r() : (ar1_ ? ar1_->r() : std::numeric_limits<double>::quiet_NaN());
}

}  // namespace driftflow
