#include "analysis/prior_estimate.hpp"

#include <algorithm>
#include <chrono>

#include <tbb/global_control.h>

#include <driftflow/error.hpp>

namespace driftflow {

namespace {

std::string spelt(const char* name, Spelling s) {
  std::string out(name);
  if (s == Spelling::keywords) return out;
  std::replace(out.begin(), out.end(), '_', '-');
  return "--" + out;
}

}  // namespace

int t_max_for(int n_min, std::optional<int> given, Spelling s, std::string& note) {
  const int need = CcEstimate::kMinSubseriesPoints;
  note.clear();
  if (given) {
    const int t_max = *given;
    if (n_min / t_max >= need) return t_max;
    throw ArgumentError(spelt("t_max", s) + " " + std::to_string(t_max) + " leaves " +
                        std::to_string(n_min / t_max) + " points per subseries for " +
                        spelt("n_min", s) + " " + std::to_string(n_min) +
                        ", and the C-C estimate needs " + std::to_string(need) + ": use " +
                        spelt("t_max", s) + " " + std::to_string(n_min / need) + " or less, or " +
                        spelt("n_min", s) + " " + std::to_string(need * t_max) +
                        " or more, or give " + spelt("tau", s) + " and " + spelt("m", s));
  }
  const int dflt = static_cast<int>(cc_params::t_max.default_value);
  if (n_min / dflt >= need) return dflt;
  const int t_max = std::max(2, n_min / need);
  note = spelt("t_max", s) + " " + std::to_string(t_max) + " from " + spelt("n_min", s) + " " +
         std::to_string(n_min) + " (the default " + std::to_string(dflt) + " would leave " +
         std::to_string(n_min / dflt) + " points per C-C subseries, " + std::to_string(need) +
         " are needed)";
  return t_max;
}

PriorEstimate estimate_prior(std::vector<double> y, const CcOptions& options, double k_sigma,
                             int threads, const std::string& where) {
  PriorEstimate e;
  e.options = options;
  e.k_sigma = k_sigma;
  const OutlierClip clip = OutlierClip::fit(y, {k_sigma, ClipApply::prior});
  e.clipped = clip.clamp_prior(y);
  e.clip_lower = clip.lower();
  e.clip_upper = clip.upper();
  const Normaliser norm = [&] {
    try {
      return Normaliser::fit(y);
    } catch (const Error& err) {
      throw_like(err, where + ", prior window: " + err.what());
    }
  }();
  e.norm_lo = norm.lo();
  e.norm_hi = norm.hi();
  for (double& v : y) v = norm.forward(v);
  std::optional<tbb::global_control> limit;
  if (threads > 0) {
    limit.emplace(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
  }
  e.threads = static_cast<int>(
      tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism));
  const auto start = std::chrono::steady_clock::now();
  try {
    e.cc = CcEstimate(options)(y);
  } catch (const Interrupted&) {
    throw;
  } catch (const Error& err) {
    throw_like(err, where + ", prior window: " + err.what());
  }
  e.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return e;
}

nlohmann::json to_json(const PriorEstimate& e) {
  const CcResult& r = e.cc;
  nlohmann::json j;
  j["n"] = r.n;
  j["clipped"] = e.clipped;
  j["sigma"] = r.sigma;  // of the clipped, normalised prior
  j["sigma_unit"] = "normalised (the prior mapped onto [-1, 1])";
  j["t_max"] = e.options.t_max;
  j["tau_rule"] = choice_name(cc_params::tau_rule, e.options.tau_rule);
  j["m_rule"] = choice_name(cc_params::m_rule, e.options.m_rule);
  j["m_max"] = e.options.m_max;
  j["tau"] = r.tau;
  j["tau_w"] = r.tau_w;
  j["m"] = r.m;
  j["m_unclamped"] = r.m_unclamped;
  j["tau_localmin_ds"] = r.tau_localmin_ds;
  j["tau_zero_s"] = r.tau_zero_s;
  std::vector<int> t(r.curves.s_bar.size());
  for (std::size_t i = 0; i < t.size(); ++i) t[i] = static_cast<int>(i + 1);
  j["t"] = t;
  j["s_bar"] = r.curves.s_bar;
  j["ds_bar"] = r.curves.ds_bar;
  j["s_cor"] = r.curves.s_cor;
  j["warnings"] = r.warnings;
  j["seconds"] = e.seconds;
  j["threads"] = e.threads;
  return j;
}

}  // namespace driftflow
