#include "analysis/motion_eval.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>

#include <driftflow/error.hpp>
#include <driftflow/metrics.hpp>

namespace driftflow::motion {

namespace {

// Appends `seconds` of rest.
void rest(Scenario& s, double rate, double seconds) {
  s.truth.insert(s.truth.end(), static_cast<std::size_t>(std::lround(seconds * rate)), 0.0);
}

// A turn of `angle` deg with a raised-cosine rate of peak `peak` deg/s: rate(t) =
// peak (1 - cos(2 pi t / T)) / 2 on [0, T], T = 2 angle / peak, so that its integral is angle.
void turn(Scenario& s, double rate, double angle, double peak) {
  const double T = 2 * std::abs(angle) / peak;
  const std::size_t n = static_cast<std::size_t>(std::lround(T * rate));
  const std::size_t begin = s.truth.size();
  const double sign = angle < 0 ? -1 : 1;
  for (std::size_t i = 0; i < n; ++i) {
    // The mid-point of each sample interval, so the sum times dt is the integral.
    const double t = (static_cast<double>(i) + 0.5) / rate;
    s.truth.push_back(sign * peak * (1 - std::cos(2 * std::numbers::pi * t / T)) / 2);
  }
  double sum = 0;
  for (std::size_t i = begin; i < s.truth.size(); ++i) sum += s.truth[i] / rate;
  s.motions.push_back({"turn", begin, s.truth.size(), sum});
}

}  // namespace

std::vector<Scenario> standard_scenarios(double rate, std::size_t samples) {
  std::vector<Scenario> out;
  for (double peak : {10.0, 20.0, 50.0, 100.0, 200.0}) {
    Scenario s;
    s.name = "turn 90 deg, peak " + std::to_string(static_cast<int>(peak)) + " deg/s";
    rest(s, rate, 5);
    turn(s, rate, 90, peak);
    rest(s, rate, 12);
    out.push_back(std::move(s));
  }
  {
    Scenario s;
    s.name = "back and forth, 2 x (+90, -90) at 50 deg/s";
    rest(s, rate, 5);
    for (int i = 0; i < 2; ++i) {
      turn(s, rate, 90, 50);
      turn(s, rate, -90, 50);
      rest(s, rate, 1);
    }
    rest(s, rate, 11);
    out.push_back(std::move(s));
  }
  {
    Scenario s;
    s.name = "step, 30 deg/s for 3 s";
    rest(s, rate, 5);
    const std::size_t begin = s.truth.size();
    const std::size_t n = static_cast<std::size_t>(std::lround(3 * rate));
    s.truth.insert(s.truth.end(), n, 30.0);
    s.motions.push_back({"step", begin, s.truth.size(), 30.0 * static_cast<double>(n) / rate});
    rest(s, rate, 12);
    out.push_back(std::move(s));
  }
  for (double f : {0.2, 0.5, 1.0, 2.0, 5.0}) {
    Scenario s;
    char name[64];
    std::snprintf(name, sizeof name, "sine %.1f Hz, 30 deg/s", f);
    s.name = name;
    rest(s, rate, 5);
    const std::size_t begin = s.truth.size();
    // Whole periods over about 10 s (at least two).
    const double periods = std::max(2.0, std::round(10 * f));
    const std::size_t n = static_cast<std::size_t>(std::lround(periods / f * rate));
    for (std::size_t i = 0; i < n; ++i) {
      s.truth.push_back(30 * std::sin(2 * std::numbers::pi * f * static_cast<double>(i) / rate));
    }
    s.motions.push_back({"sine", begin, s.truth.size(), 0.0});
    rest(s, rate, 12);
    out.push_back(std::move(s));
  }
  std::erase_if(out, [&](const Scenario& s) { return s.truth.size() > samples; });
  return out;
}

std::vector<Scenario> retention_scenarios(double rate, double sigma, std::size_t samples) {
  std::vector<Scenario> out;
  char name[96];
  // Both signs: the resting noise's own mean over a segment (bias wander) adds to a rate of one
  // sign what it takes from the other, so the mean of the two is the rule's retention with
  // that wander cancelled to first order, and their difference is the wander.
  for (double c : {0.5, 1.0, 2.0, 4.0, 20.0, -0.5, -1.0, -2.0, -4.0, -20.0}) {
    Scenario s;
    std::snprintf(name, sizeof name, "constant %g sigma (%.3g deg/s), 5000 samples", c, c * sigma);
    s.name = name;
    rest(s, rate, 5);
    const std::size_t begin = s.truth.size();
    s.truth.insert(s.truth.end(), 5000, c * sigma);
    s.motions.push_back({"constant", begin, s.truth.size(), c * sigma * 5000 / rate});
    rest(s, rate, 12);
    out.push_back(std::move(s));
  }
  {
    Scenario s;
    std::snprintf(name, sizeof name, "ramp 0 to 4 sigma (%.3g deg/s) over 20 s", 4 * sigma);
    s.name = name;
    rest(s, rate, 5);
    const std::size_t begin = s.truth.size();
    const std::size_t n = static_cast<std::size_t>(std::lround(20 * rate));
    double angle = 0;
    for (std::size_t i = 0; i < n; ++i) {
      s.truth.push_back(4 * sigma * (static_cast<double>(i) + 0.5) / static_cast<double>(n));
      angle += s.truth.back() / rate;
    }
    s.motions.push_back({"ramp", begin, s.truth.size(), angle});
    rest(s, rate, 12);
    out.push_back(std::move(s));
  }
  for (double f : {0.01, 0.1, 1.0}) {
    for (double a : {1.0, 4.0}) {
      Scenario s;
      std::snprintf(name, sizeof name, "sine %g sigma (%.3g deg/s) at %g Hz", a, a * sigma, f);
      s.name = name;
      rest(s, rate, 5);
      const std::size_t begin = s.truth.size();
      const double periods = f < 0.05 ? 1 : (f < 0.5 ? 2 : 10);
      const std::size_t n = static_cast<std::size_t>(std::lround(periods / f * rate));
      for (std::size_t i = 0; i < n; ++i) {
        s.truth.push_back(a * sigma *
                          std::sin(2 * std::numbers::pi * f * static_cast<double>(i) / rate));
      }
      s.motions.push_back({"sine", begin, s.truth.size(), 0.0});
      rest(s, rate, 12);
      out.push_back(std::move(s));
    }
  }
  std::erase_if(out, [&](const Scenario& s) { return s.truth.size() > samples; });
  return out;
}

Scenario mixed_scenario(double rate, double sigma, double seconds) {
  // The draws: std::mt19937's sequence is fixed by the standard; the distributions of <random>
  // are not, so each draw maps the raw 32-bit value itself.
  std::mt19937 gen(2019);
  const auto u = [&](double a, double b) { return a + (b - a) * (gen() / 4294967296.0); };
  Scenario s;
  char name[96];
  std::snprintf(name, sizeof name, "mixed, %.0f min of rest and motion", seconds / 60);
  s.name = name;
  const std::size_t n = static_cast<std::size_t>(std::lround(seconds * rate));
  double sign = 1;
  for (int kind = 0;; kind = (kind + 1) % 4, sign = -sign) {
    rest(s, rate, u(10, 60));
    // A motion only where it and 10 s of rest after it fit.
    if (s.truth.size() + static_cast<std::size_t>(std::lround(100 * rate)) > n) break;
    const std::size_t begin = s.truth.size();
    if (kind == 0) {
      // The peak first, then the angle, each drawn in a statement of its own: as two arguments
      // of one call their order was the compiler's (g++ drew the peak first, clang the angle),
      // and so was the scenario.
      const double peak = u(10, 200);
      const double angle = sign * u(30, 180);
      turn(s, rate, angle, peak);
    } else if (kind == 1) {
      const double c = sign * u(1, 4) * sigma;
      const std::size_t len = static_cast<std::size_t>(std::lround(u(10, 30) * rate));
      s.truth.insert(s.truth.end(), len, c);
      s.motions.push_back({"constant", begin, s.truth.size(), c * static_cast<double>(len) / rate});
    } else {
      const bool fast = kind == 2;
      const double a = sign * (fast ? u(5, 30) : u(1, 4) * sigma);
      const double f = fast ? u(0.2, 2) : u(0.02, 0.1);
      const double periods = fast ? std::round(u(2, 10)) : 1;
      const std::size_t len = static_cast<std::size_t>(std::lround(periods / f * rate));
      for (std::size_t i = 0; i < len; ++i) {
        s.truth.push_back(a * std::sin(2 * std::numbers::pi * f * static_cast<double>(i) / rate));
      }
      double angle = 0;
      for (std::size_t i = begin; i < s.truth.size(); ++i) angle += s.truth[i] / rate;
      s.motions.push_back({"sine", begin, s.truth.size(), angle});
    }
  }
  if (s.truth.size() < n) s.truth.resize(n, 0.0);
  if (s.truth.size() > n) s.truth.resize(n);  // the last rest, shortened
  return s;
}

std::vector<double> extend_by_mirroring(std::span<const double> x, std::size_t n) {
  if (x.size() < 2) throw Error("a recording of fewer than 2 samples cannot be extended");
  std::vector<double> out(x.begin(), x.end());
  out.reserve(n);
  // Walk back and forth over x, never repeating the sample at a turning point.
  std::size_t i = x.size() - 1;
  bool back = true;
  while (out.size() < n) {
    if (back) {
      if (i == 0) {
        back = false;
        continue;
      }
      --i;
    } else {
      if (i + 1 == x.size()) {
        back = true;
        continue;
      }
      ++i;
    }
    out.push_back(x[i]);
  }
  out.resize(std::max(n, x.size()));
  return out;
}

AngleError angle_error(std::span<const double> out, const Scenario& s, double bias, double rate,
                       std::vector<double>* running) {
  AngleError a;
  const std::size_t n = std::min(out.size(), s.truth.size());
  double e = 0, se = 0;
  if (running) running->resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    e += (out[k] - bias - s.truth[k]) / rate;
    if (running) (*running)[k] = e;
    se += e * e;
    a.max_deg = std::max(a.max_deg, std::abs(e));
  }
  a.final_deg = e;
  a.rms_deg = n ? std::sqrt(se / static_cast<double>(n)) : 0;
  return a;
}

CompensatorOptions with_phase_space(std::span<const double> noise, const CompensatorOptions& o) {
  if (o.method != Method::akf_psr || (o.tau != 0 && o.m != 0)) return o;
  const std::size_t n_min = static_cast<std::size_t>(o.n_min);
  if (noise.size() < n_min) return o;
  try {
    Compensator c(o);
    for (std::size_t k = 0; k < n_min; ++k) c.push(noise[k]);
    if (c.tau() == 0 || c.m() == 0) return o;
    CompensatorOptions out = o;
    out.tau = c.tau();
    out.m = c.m();
    return out;
  } catch (const Error&) {
    return o;  // the run meets it
  }
}

std::vector<double> output_on_rest(std::span<const double> noise, const CompensatorOptions& o,
                                   std::size_t samples, FalseAlarms* alarms) {
  const std::size_t n_min = static_cast<std::size_t>(o.n_min);
  Compensator c(o);
  std::vector<double> out;
  out.reserve(samples);
  for (std::size_t k = 0; k < n_min + samples && k < noise.size(); ++k) {
    const double y = c.push(noise[k]);
    if (k >= n_min) out.push_back(y);
  }
  if (alarms && c.akf()) *alarms = {c.akf()->motion_episodes(), c.akf()->motion_samples()};
  return out;
}

Result evaluate(const Scenario& s, std::span<const double> noise, const CompensatorOptions& o,
                double rate, std::vector<double>* output, std::span<const double> out_rest) {
  const std::size_t n_min = static_cast<std::size_t>(o.n_min);
  if (noise.size() < n_min + s.truth.size()) {
    throw Error("the noise recording has " + std::to_string(noise.size()) +
                " samples; the scenario '" + s.name + "' needs " +
                std::to_string(n_min + s.truth.size()));
  }
  const double bias = mean(noise.subspan(0, n_min));
  Compensator c(o);
  std::vector<double> raw(s.truth.size()), out(s.truth.size());
  if (output) output->clear();
  for (std::size_t k = 0; k < n_min; ++k) {
    const double y = c.push(noise[k]);
    if (output) output->push_back(y);
  }
  Result r;
  const std::size_t first_motion = s.motions.empty() ? s.truth.size() : s.motions.front().begin;
  for (std::size_t k = 0; k < s.truth.size(); ++k) {
    raw[k] = noise[n_min + k] + s.truth[k];
    out[k] = c.push(raw[k]);
    if (output) output->push_back(out[k]);
    if (k >= first_motion && std::isnan(r.detect_s) && c.akf() && c.akf()->moving()) {
      r.detect_s = static_cast<double>(k - first_motion) / rate;
    }
  }
  r.scenario = s.name;
  if (c.akf()) r.motion_samples = c.akf()->motion_samples();
  const double dt = 1 / rate;
  std::vector<bool> moving(s.truth.size(), false);
  for (const Motion& m : s.motions)
    std::fill(moving.begin() + m.begin, moving.begin() + m.end, true);

  // RMSE and peaks over the motion.
  double se_raw = 0, se_comp = 0, peak_e = 0, peak_t = 0;
  std::size_t n_motion = 0;
  for (std::size_t k = 0; k < s.truth.size(); ++k) {
    if (!moving[k]) continue;
    ++n_motion;
    se_raw += std::pow(raw[k] - bias - s.truth[k], 2);
    se_comp += std::pow(out[k] - bias - s.truth[k], 2);
    peak_e = std::max(peak_e, std::abs(out[k] - bias));
    peak_t = std::max(peak_t, std::abs(s.truth[k]));
  }
  r.rmse_raw = std::sqrt(se_raw / static_cast<double>(std::max<std::size_t>(n_motion, 1)));
  r.rmse_comp = std::sqrt(se_comp / static_cast<double>(std::max<std::size_t>(n_motion, 1)));
  r.peak_ratio = peak_t > 0 ? peak_e / peak_t : 0;

  // The angle of each turn and step, up to 1 s after its end.
  for (std::size_t i = 0; i < s.motions.size(); ++i) {
    const Motion& m = s.motions[i];
    if (m.angle == 0) continue;
    const std::size_t next = i + 1 < s.motions.size() ? s.motions[i + 1].begin : s.truth.size();
    const std::size_t stop = std::min(next, m.end + static_cast<std::size_t>(rate));
    double angle = 0;
    for (std::size_t k = m.begin; k < stop; ++k) angle += (out[k] - bias) * dt;
    r.angle_error_pct =
        std::max(r.angle_error_pct, 100 * std::abs(angle - m.angle) / std::abs(m.angle));
  }

  // Rest after recovery: at least 2 s after any motion, and before the first.
  const std::size_t settle = static_cast<std::size_t>(2 * rate);
  std::vector<double> rest_raw, rest_out;
  std::size_t last_end = 0;
  bool any = false;
  for (std::size_t k = 0; k < s.truth.size(); ++k) {
    if (moving[k]) {
      last_end = k + 1;
      any = true;
      continue;
    }
    if (any && k < last_end + settle) continue;
    rest_raw.push_back(raw[k]);
    rest_out.push_back(out[k]);
  }
  r.rest_ratio = sample_std(rest_out) / sample_std(rest_raw);
  if (!s.motions.empty()) {
    const auto span_of = [&](const std::vector<double>& v, std::size_t a, std::size_t b) {
      return std::span<const double>(v).subspan(a, b - a);
    };
    const std::size_t a = s.motions.front().begin;
    const std::size_t after = std::min(s.truth.size(), s.motions.back().end + settle);
    if (a > 1)
      r.rest_ratio_before = sample_std(span_of(out, 0, a)) / sample_std(span_of(raw, 0, a));
    if (s.truth.size() - after > 1) {
      r.rest_ratio_after = sample_std(span_of(out, after, s.truth.size())) /
                           sample_std(span_of(raw, after, s.truth.size()));
    }
    // The share of the added rate in `kept_k` (one value per sample): of its angle over the
    // segment and 2 s after, or for a sinusoid, whose integral is 0, of its amplitude.
    const auto share = [&](auto kept_k) {
      double kept = 0, added = 0;
      if (s.motions.front().kind == "sine") {
        for (const Motion& m : s.motions) {
          for (std::size_t k = m.begin; k < m.end; ++k) {
            kept += kept_k(k) * s.truth[k];
            added += s.truth[k] * s.truth[k];
          }
        }
      } else {
        for (std::size_t k = a; k < after; ++k) {
          kept += kept_k(k);
          added += s.truth[k];
        }
      }
      return kept / added;
    };
    r.retention_ideal = share([&](std::size_t k) { return raw[k] - bias; });
    if (out_rest.size() >= s.truth.size())
      r.retention = share([&](std::size_t k) { return out[k] - out_rest[k]; });
  }

  // Recovery: the std of e over a 1 s window, against that before the first motion.
  const std::size_t w = static_cast<std::size_t>(rate);
  const std::size_t first = s.motions.empty() ? s.truth.size() : s.motions.front().begin;
  const double steady =
      sample_std(std::span<const double>(out).subspan(0, first));  // the bias does not matter
  for (std::size_t i = 0; i < s.motions.size(); ++i) {
    const std::size_t end = s.motions[i].end;
    const std::size_t next = i + 1 < s.motions.size() ? s.motions[i + 1].begin : s.truth.size();
    if (next <= end) continue;  // motions back to back: no rest between them to recover in
    // Compensation resumes at the first sample after the motion that is not passed through.
    double resumed = static_cast<double>(next - end) * dt;
    for (std::size_t t = end; t < next; ++t) {
      if (out[t] != raw[t]) {
        resumed = static_cast<double>(t - end) * dt;
        break;
      }
    }
    r.resume_s = std::max(r.resume_s, resumed);
    double recovered = static_cast<double>(next - end) * dt;  // not within the rest: all of it
    for (std::size_t t = end; t + w <= next; ++t) {
      if (sample_std(std::span<const double>(out).subspan(t, w)) <= 1.1 * steady) {
        recovered = static_cast<double>(t - end) * dt;
        break;
      }
    }
    r.recovery_s = std::max(r.recovery_s, recovered);
  }
  return r;
}

}  // namespace driftflow::motion
