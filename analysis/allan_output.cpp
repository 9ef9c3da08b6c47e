#include "analysis/allan_output.hpp"

#include <cmath>
#include <numbers>
#include <sstream>

#include <driftflow/error.hpp>

#include "engine/table.hpp"

namespace driftflow::allan_output {

RateUnit unit_of(const std::string& given, const std::string& column, bool scaled,
                 std::string& text) {
  const RateUnit u = !given.empty() ? rate_unit_named(given)
                     : scaled       ? RateUnit::deg_per_s
                                    : rate_unit_named(column);
  text = u != RateUnit::other ? rate_unit_name(u) : given.empty() ? "native" : given;
  return u;
}

TauSpacing tau_spacing(const std::string& s, int& per_decade, const std::string& name) {
  if (s == "octave") return TauSpacing::octave;
  if (s == "all") return TauSpacing::all;
  if (s.rfind("decade", 0) == 0) {
    per_decade = 10;
    if (s.size() > 6) {
      const std::string n = s.substr(s.find(':') == 6 ? 7 : s.size());
      // At most four digits before stoi, which throws for a number beyond int.
      if (n.empty() || n.size() > 4 || n.find_first_not_of("0123456789") != std::string::npos ||
          std::stoi(n) < 1 || std::stoi(n) > 1000) {
        throw ArgumentError(name + " " + s +
                            ": decade:N needs N, points per decade, from 1 to 1000");
      }
      per_decade = std::stoi(n);
    }
    return TauSpacing::decade;
  }
  throw ArgumentError(name + " " + s + ": octave, decade, decade:N or all");
}

namespace {

nlohmann::json num(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}

nlohmann::json nums(const std::vector<double>& v) {
  nlohmann::json a = nlohmann::json::array();
  for (double x : v) a.push_back(num(x));
  return a;
}

nlohmann::json term(const NoiseTerm& t, const std::string& unit) {
  return {{"value", num(t.value)},
          {"unit", unit},
          {"tau_range_s", {num(t.tau_lo_s), num(t.tau_hi_s)}},
          {"is_bound", t.is_bound},
          {"points", t.points}};
}

bool convertible(RateUnit u) {
  return u != RateUnit::other;
}

// "0.123" or "<= 0.123" for a bound.
std::string shown(const NoiseTerm& t, double value, int digits = 3) {
  if (!std::isfinite(value)) return "-";
  return (t.is_bound ? "<= " : "") + fmt(value, digits);
}

}  // namespace

std::string term_unit(const std::string& u, double power_of_s) {
  // A rate unit "X/s" (deg/s, rad/s) takes powers of s into its own: X/s * s = X.
  const bool per_s = u.size() > 2 && u.compare(u.size() - 2, 2, "/s") == 0;
  const std::string base = per_s ? u.substr(0, u.size() - 2) : u;
  if (per_s) {
    if (power_of_s == 1) return base;
    if (power_of_s == 0.5) return base + "/sqrt(s)";
    if (power_of_s == 0) return u;
    if (power_of_s == -0.5) return u + "/sqrt(s)";
    if (power_of_s == -1) return base + "/s^2";
  }
  if (power_of_s == 1) return u + "*s";
  if (power_of_s == 0.5) return u + "*sqrt(s)";
  if (power_of_s == 0) return u;
  if (power_of_s == -0.5) return u + "/sqrt(s)";
  return u + "/s";
}

nlohmann::json to_json(const Column& c) {
  const AllanResult& r = c.result;
  const NoiseParameters& p = r.noise;
  const std::string& u = c.unit_text;
  nlohmann::json noise = {{"quantisation_Q", term(p.quantisation_Q, term_unit(u, 1))},
                          {"arw_N", term(p.arw_N, term_unit(u, 0.5))},
                          {"bias_instability_B", term(p.bias_instability_B, u)},
                          {"bias_instability_tau_s", num(p.bias_instability_tau_s)},
                          {"bias_instability_is_bound", p.bias_instability_B.is_bound},
                          {"rrw_K", term(p.rrw_K, term_unit(u, -0.5))},
                          {"rate_ramp_R", term(p.rate_ramp_R, term_unit(u, -1))}};
  nlohmann::json kalibr = {{"gyroscope_noise_density", nullptr},
                           {"gyroscope_random_walk", nullptr}};
  if (convertible(c.unit)) {
    const double deg = to_deg_per_s(c.unit);
    noise["quantisation_Q"]["deg"] = num(p.quantisation_Q.value * deg);
    noise["arw_N"]["deg_per_sqrt_h"] = num(arw_deg_per_sqrt_h(p.arw_N.value, c.unit));
    noise["arw_N"]["rad_per_s_per_sqrt_hz"] = num(arw_rad_per_s_sqrt_hz(p.arw_N.value, c.unit));
    noise["bias_instability_B"]["deg_per_h"] =
        num(bias_deg_per_h(p.bias_instability_B.value, c.unit));
    noise["rrw_K"]["deg_per_h_per_sqrt_h"] = num(rrw_deg_per_h_sqrt_h(p.rrw_K.value, c.unit));
    noise["rrw_K"]["rad_per_s2_per_sqrt_hz"] = num(rrw_rad_per_s2_sqrt_hz(p.rrw_K.value, c.unit));
    noise["rate_ramp_R"]["deg_per_h_per_h"] = num(p.rate_ramp_R.value * deg * 3600 * 3600);
    kalibr = {{"gyroscope_noise_density", num(arw_rad_per_s_sqrt_hz(p.arw_N.value, c.unit))},
              {"gyroscope_random_walk", num(rrw_rad_per_s2_sqrt_hz(p.rrw_K.value, c.unit))}};
  }
  return {{"rate_hz", r.rate_hz},
          {"n", r.n},
          {"unit", u},
          {"tau_s", nums(r.tau_s)},
          {"m", r.m},
          {"adev", nums(r.adev)},
          {"adev_lo", nums(r.adev_lo)},
          {"adev_hi", nums(r.adev_hi)},
          {"mdev", nums(r.mdev)},
          {"hdev", nums(r.hdev)},
          {"clusters", r.clusters},
          {"edf", nums(r.edf)},
          {"alpha", r.alpha},
          {"noise", noise},
          {"kalibr", kalibr}};
}

std::string noise_table(const std::vector<Column>& columns) {
  if (columns.empty()) return "";
  const Column& first = columns.front();
  const bool sheet = convertible(first.unit);
  const std::string& u = first.unit_text;
  Table t({"column", sheet ? "N (deg/sqrt(h))" : "N (" + term_unit(u, 0.5) + ")",
           sheet ? "B (deg/h)" : "B (" + u + ")", "B at tau (s)",
           sheet ? "K (deg/h/sqrt(h))" : "K (" + term_unit(u, -0.5) + ")",
           sheet ? "Q (deg)" : "Q (" + term_unit(u, 1) + ")",
           sheet ? "R (deg/h^2)" : "R (" + term_unit(u, -1) + ")"});
  for (const Column& c : columns) {
    const NoiseParameters& p = c.result.noise;
    const double deg = sheet ? to_deg_per_s(c.unit) : 1;
    t.add({c.name,
           shown(p.arw_N, sheet ? arw_deg_per_sqrt_h(p.arw_N.value, c.unit) : p.arw_N.value),
           shown(p.bias_instability_B, sheet ? bias_deg_per_h(p.bias_instability_B.value, c.unit)
                                             : p.bias_instability_B.value),
           fmt(p.bias_instability_tau_s, 3),
           shown(p.rrw_K, sheet ? rrw_deg_per_h_sqrt_h(p.rrw_K.value, c.unit) : p.rrw_K.value),
           shown(p.quantisation_Q, p.quantisation_Q.value * deg),
           shown(p.rate_ramp_R, p.rate_ramp_R.value * deg * (sheet ? 3600 * 3600 : 1))});
  }
  return t.str();
}

std::string kalibr_yaml(const std::vector<Column>& gyro, const std::vector<Column>& accel,
                        const std::string& rostopic, double update_rate_hz,
                        const std::string& source) {
  if (gyro.empty()) throw Error("kalibr: no gyro column");
  double n = 0, k = 0;
  bool n_bound = false, k_bound = false;
  std::string names;
  for (const Column& c : gyro) {
    if (!convertible(c.unit)) {
      throw Error("kalibr: column " + c.name + " is in " + c.unit_text +
                  ", not deg/s or rad/s: give --unit (or --scale to deg/s)");
    }
    n += arw_rad_per_s_sqrt_hz(c.result.noise.arw_N.value, c.unit) /
         static_cast<double>(gyro.size());
    k += rrw_rad_per_s2_sqrt_hz(c.result.noise.rrw_K.value, c.unit) /
         static_cast<double>(gyro.size());
    n_bound = n_bound || c.result.noise.arw_N.is_bound;
    k_bound = k_bound || c.result.noise.rrw_K.is_bound;
    names += (names.empty() ? "" : ", ") + c.name;
  }
  std::ostringstream o;
  o.precision(6);
  o << "# Kalibr IMU noise model, from " << source << " by driftflow allan.\n"
    << "# Gyroscope: the mean of " << names
    << "; noise density N in rad/s/sqrt(Hz), random walk K in rad/s^2/sqrt(Hz).\n";
  if (n_bound || k_bound)
    o << "# " << (n_bound ? "N" : "") << (n_bound && k_bound ? " and " : "") << (k_bound ? "K" : "")
      << ": upper bounds (the curve has no part of that slope; docs/ALLAN.md).\n";
  o << "rostopic: " << rostopic << "\n"
    << "update_rate: " << update_rate_hz << "\n"
    << "gyroscope_noise_density: " << n << "\n"
    << "gyroscope_random_walk: " << k << "\n";
  if (!accel.empty()) {
    double an = 0, ak = 0;
    for (const Column& c : accel) {
      an += c.result.noise.arw_N.value / static_cast<double>(accel.size());
      ak += c.result.noise.rrw_K.value / static_cast<double>(accel.size());
    }
    o << "# Accelerometer (rates in m/s^2): N in m/s^2/sqrt(Hz), K in m/s^3/sqrt(Hz).\n"
      << "accelerometer_noise_density: " << an << "\n"
      << "accelerometer_random_walk: " << ak << "\n";
  }
  return o.str();
}

plot::Panel allan_panel(const std::string& title, const std::vector<Curve>& curves, RateUnit unit,
                        const std::string& unit_text) {
  plot::Panel p;
  p.title = title;
  p.x_label = "cluster time tau (s)";
  p.y_label = "Allan deviation (" + unit_text + ")";
  p.log_x = p.log_y = true;
  for (const Curve& c : curves) {
    const AllanResult& r = *c.result;
    plot::Series band{c.label + ": confidence interval", r.tau_s, r.adev_hi, c.color};
    band.y_lo = r.adev_lo;
    p.series.push_back(std::move(band));
    p.series.push_back({c.label, r.tau_s, r.adev, c.color});
  }
  if (curves.empty() || curves.front().result->tau_s.empty()) return p;
  const AllanResult& r = *curves.front().result;
  const NoiseParameters& n = r.noise;
  const double t0 = r.tau_s.front(), t1 = r.tau_s.back();
  const bool sheet = unit != RateUnit::other;
  // Each term read from a part of the curve: its line over the curve's taus, and its point.
  const auto line = [&](const NoiseTerm& t, double slope, double factor, const std::string& name,
                        double at, const std::string& text, const std::string& color) {
    if (!std::isfinite(t.value)) return;
    const double c = t.value / factor;  // adev = c tau^slope
    if (!t.is_bound) {
      plot::Series s{name, {t0, t1}, {c * std::pow(t0, slope), c * std::pow(t1, slope)}, color};
      s.dotted = true;
      p.series.push_back(std::move(s));
    }
    // A bound touches the curve at one point: labelled there, not at 1 s or 3 s below it.
    const double x = t.is_bound ? t.tau_lo_s : at;
    p.labels.push_back({x, c * std::pow(x, slope), text, color});
  };
  const auto val = [](const NoiseTerm& t, double v, const std::string& u) {
    return std::string(t.is_bound ? " <= " : " = ") + fmt(v, 3) + " " + u;
  };
  const double deg = sheet ? to_deg_per_s(unit) : 1;
  line(n.arw_N, -0.5, 1, "slope -1/2 (angle random walk)", 1.0,
       "N" + val(n.arw_N, sheet ? arw_deg_per_sqrt_h(n.arw_N.value, unit) : n.arw_N.value,
                 sheet ? "deg/sqrt(h)" : term_unit(unit_text, 0.5)),
       "#2ca02c");
  line(n.rrw_K, 0.5, std::sqrt(3.0), "slope +1/2 (rate random walk)", 3.0,
       "K" + val(n.rrw_K, sheet ? rrw_deg_per_h_sqrt_h(n.rrw_K.value, unit) : n.rrw_K.value,
                 sheet ? "deg/h/sqrt(h)" : term_unit(unit_text, -0.5)),
       "#d62728");
  if (!n.quantisation_Q.is_bound)
    line(n.quantisation_Q, -1, 1 / std::sqrt(3.0), "slope -1 (quantisation)",
         n.quantisation_Q.tau_lo_s,
         "Q" + val(n.quantisation_Q, n.quantisation_Q.value * deg,
                   sheet ? "deg" : term_unit(unit_text, 1)),
         "#9467bd");
  if (!n.rate_ramp_R.is_bound)
    line(n.rate_ramp_R, 1, std::sqrt(2.0), "slope +1 (rate ramp)", n.rate_ramp_R.tau_hi_s,
         "R" + val(n.rate_ramp_R, n.rate_ramp_R.value * deg * (sheet ? 3600 * 3600 : 1),
                   sheet ? "deg/h^2" : term_unit(unit_text, -1)),
         "#8c564b");
  const NoiseTerm& b = n.bias_instability_B;
  if (std::isfinite(b.value)) {
    const double floor = b.value * std::sqrt(2 * std::numbers::ln2 / std::numbers::pi);
    plot::Series s{"bias instability floor", {t0, t1}, {floor, floor}, "#ff7f0e"};
    s.dotted = true;
    p.series.push_back(std::move(s));
    p.labels.push_back(
        {n.bias_instability_tau_s, floor,
         "B" +
             val(b, sheet ? bias_deg_per_h(b.value, unit) : b.value, sheet ? "deg/h" : unit_text) +
             " at " + fmt(n.bias_instability_tau_s, 3) + " s",
         "#ff7f0e"});
  }
  return p;
}

}  // namespace driftflow::allan_output
