#include "report/lane_accumulator.hpp"

#include <cmath>

namespace driftflow::report {

void LaneAccumulator::add(const Sample& s, std::uint64_t row, double stamp, double period,
                          const LaneModel* model, double zoom_seconds) {
  ++rows;
  // The row's time; where a stamp could not be read, one sample period after the last.
  double t;
  if (std::isfinite(stamp)) {
    t = stamp;
  } else if (std::isfinite(last_t) && std::isfinite(period)) {
    t = last_t + period;
  } else {
    t = std::isfinite(period) ? static_cast<double>(row) * period : static_cast<double>(row);
  }
  last_t = t;
  if (s.flags & Sample::skipped) {
    ++skipped;
    return;
  }
  if (s.flags & Sample::prior) {
    ++prior;
    prior_stats.add(s.raw);
    return;
  }
  if (evaluated == 0 && missing == 0 && !std::isfinite(dt)) {
    // The first sample after the prior window: the sample period is known by now (the source
    // settles it on the first steps), so the figures that need it start here.
    dt = period;
    if (std::isfinite(dt) && dt > 0) {
      AllanOptions o;
      o.rate_hz = 1 / dt;
      o.adev_only = true;
      o.expected_samples = expected_rows;
      o.max_tau_s = allan_max_tau_s > 0 ? allan_max_tau_s : kMaxClusterSamples * dt;
      allan_raw.emplace(o);
      allan_comp.emplace(o);
      zoom_samples = static_cast<std::size_t>(std::llround(zoom_seconds / dt));
    }
  }
  if (s.flags & Sample::held) ++held;
  if (s.flags & Sample::missing) {
    ++missing;
    return;
  }
  const double out = output_of(s, model);
  const double b = s.baseline;  // NaN without the lane branch
  ++evaluated;
  raw.add(s.raw);
  comp.add(out);
  if (!std::isnan(b)) base.add(b);
  if (allan_raw) {
    allan_raw->add(s.raw);
    allan_comp->add(out);
    const double bias = prior_stats.mean();
    if (std::isfinite(last_raw)) {
      angle_raw += 0.5 * (s.raw + last_raw - 2 * bias) * dt;
      angle_comp += 0.5 * (out + last_comp - 2 * bias) * dt;
    }
    last_raw = s.raw;
    last_comp = out;
  }
  env_raw.add(t, s.raw);
  env_comp.add(t, out);
  if (zt.size() < zoom_samples) {
    zt.push_back(t);
    zraw.push_back(s.raw);
    zcomp.push_back(out);
    zbase.push_back(b);
  }
}

}  // namespace driftflow::report
