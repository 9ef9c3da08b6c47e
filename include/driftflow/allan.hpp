// Noise characterisation of a rate series: the exact overlapping Allan, modified Allan and
// overlapping Hadamard deviations in one streaming pass, their confidence intervals, and the
// noise parameters read from the slopes of the Allan deviation (IEEE Std 952-1997 annex C,
// IEEE Std 1554-2005; NIST SP 1065, Riley 2008). docs/ALLAN.md states every formula and rule.
//
// With N rates y_0..y_{N-1} sampled every tau0 = 1 / rate_hz, the phase (integrated rate) has
// Np = N + 1 points, x_0 = 0, x_k = tau0 sum_{j<k} y_j; at cluster size m (tau = m tau0):
//   AVAR(m) = sum_{i=0}^{Np-2m-1} (x_{i+2m} - 2 x_{i+m} + x_i)^2 / (2 tau^2 (Np - 2m))
//   MVAR(m) = sum_{j=0}^{Np-3m} (sum_{i=j}^{j+m-1} (x_{i+2m} - 2 x_{i+m} + x_i))^2
//             / (2 m^2 tau^2 (Np - 3m + 1))
//   HVAR(m) = sum_{i=0}^{Np-3m-1} (x_{i+3m} - 3 x_{i+2m} + 3 x_{i+m} - x_i)^2
//             / (6 tau^2 (Np - 3m))
// over every offset i (fully overlapping), the deviations their square roots.
//
// Threading: an AllanAnalysis is used by one thread at a time; the free functions are pure.
// Lifetime: plain values owning their memory.
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <driftflow/export.h>

DRIFTFLOW_API_BEGIN

namespace driftflow {

// The cluster sizes reported: powers of two (octave), `per_decade` a decade, or every m (all:
// its cost grows as N times the largest m, for short series).
enum class TauSpacing { octave, decade, all };

struct AllanOptions {
  double rate_hz = 0;  // samples per second, > 0
  TauSpacing spacing = TauSpacing::octave;
  int per_decade = 10;  // decade spacing only
  // The largest cluster size m has at least this many non-overlapping clusters, N / m >= it:
  // beyond, an estimate rests on too few independent clusters to read a slope from.
  double min_clusters = 9;
  // The series' length, or an upper bound (a file's line count), which sets the phase buffer:
  // 3 m_max + 1 values with m_max = expected_samples / min_clusters. Required unless max_tau_s
  // bounds m; a series longer than it is analysed up to that m_max.
  std::uint64_t expected_samples = 0;
  double max_tau_s = 0;        // 0: no bound but min_clusters
  double confidence = 0.6827;  // the two-sided confidence of adev_lo..adev_hi (1 sigma)
  // The Allan deviation only (mdev and hdev stay empty): half the buffer, a third of the work
  // (the report's figures).
  bool adev_only = false;
};

// One noise term read from the Allan deviation: its value in the rate's units (see each field
// of NoiseParameters), the cluster times it was read from, and whether it is only an upper
// bound (no part of the curve has the term's slope; every term adds variance, so the line of
// that slope through the lowest point the curve allows bounds it from above).
struct NoiseTerm {
  double value = std::numeric_limits<double>::quiet_NaN();
  double tau_lo_s = std::numeric_limits<double>::quiet_NaN();
  double tau_hi_s = std::numeric_limits<double>::quiet_NaN();
  bool is_bound = true;
  int points = 0;  // the points of the curve it was read from
};

struct NoiseParameters {
  NoiseTerm quantisation_Q;      // slope -1: adev = sqrt(3) Q / tau; U s (an angle)
  NoiseTerm arw_N;               // slope -1/2: adev = N / sqrt(tau), N = adev(1 s); U sqrt(s)
  NoiseTerm bias_instability_B;  // slope 0: B = min adev / sqrt(2 ln 2 / pi); U
  double bias_instability_tau_s = std::numeric_limits<double>::quiet_NaN();
  NoiseTerm rrw_K;        // slope +1/2: adev = K sqrt(tau / 3), K = adev(3 s); U / sqrt(s)
  NoiseTerm rate_ramp_R;  // slope +1: adev = R tau / sqrt(2); U / s
};

struct AllanResult {
  double rate_hz = 0;
  std::uint64_t n = 0;  // rates analysed
  std::vector<double> tau_s;
  std::vector<std::uint64_t> m;         // cluster sizes, tau = m / rate_hz
  std::vector<std::uint64_t> clusters;  // non-overlapping clusters, floor(N / m)
  std::vector<double> adev, adev_lo, adev_hi, mdev, hdev;
  std::vector<double> edf;  // equivalent degrees of freedom of each adev
  std::vector<int> alpha;   // the power-law noise type taken for it (2 white PM .. -2 RW FM)
  NoiseParameters noise;
};

// The streaming analysis. Memory: the phase buffer (the phase and its running sum, both as
// double-double pairs, 32 bytes a value, a power of two >= 3 m + 1 values plus a block of
// 4,096, m the largest cluster size; with adev_only the phase alone, 16 bytes, >= 2 m + 1 plus
// the block) and a few sums per cluster size; it does not grow with the series.
class AllanAnalysis {
 public:
  // Throws driftflow::Error for a rate that is not positive, neither expected_samples nor
  // max_tau_s given, min_clusters below 2, per_decade below 1 or a confidence outside (0, 1).
  explicit AllanAnalysis(const AllanOptions& options);
  ~AllanAnalysis();
  AllanAnalysis(AllanAnalysis&&) noexcept;
  AllanAnalysis& operator=(AllanAnalysis&&) noexcept;

  // One rate, or many; a non-finite rate, or one beyond 1e100 in magnitude, throws
  // driftflow::Error naming its index (in Error::sample() too). The rates
  // are taken in blocks of 4096 whatever the pieces they come in, so the figures are the same
  // bit for bit however a series is split between calls (one rate at a time, a file's chunks,
  // a whole array).
  void add(double rate);
  void add(std::span<const double> rates);
  std::uint64_t count() const;
  // The deviations at every cluster size with at least min_clusters clusters so far (and
  // within max_tau_s), their intervals and the noise parameters. May be called at any time; it
  // takes in the rates of the block begun (so adding after it goes on from there).
  AllanResult result() const;
  // The bytes the phase buffer takes (the bound documented above).
  std::size_t buffer_bytes() const;

  struct State;

 private:
  std::unique_ptr<State> s_;
};

// The cluster sizes of a spacing up to m_max, ascending.
std::vector<std::uint64_t> cluster_sizes(TauSpacing spacing, int per_decade, std::uint64_t m_max);

// Equivalent degrees of freedom of the overlapping Allan variance at cluster size m of Np phase
// points for power-law noise alpha (2 white PM, 1 flicker PM, 0 white FM, -1 flicker FM, -2
// random-walk FM): the simple approximations of NIST SP 1065, Table 5 (after Howe, Allan and
// Barnes 1981).
double allan_edf(double phase_points, double m, int alpha);
// The power-law noise alpha of a local log-log slope mu of the Allan variance (twice that of
// the deviation): alpha = -mu - 1 rounded, within [-2, 2]; mu near -2 (white and flicker PM
// have about the same slope) is taken as white PM.
int noise_alpha(double avar_slope);
// The chi-square distribution with k degrees of freedom (k > 0, not only integers): its CDF and
// its quantile (the x with cdf(x) = p, 0 < p < 1).
double chi_square_cdf(double x, double k);
double chi_square_quantile(double p, double k);
// The two-sided interval of a deviation estimated with `edf` degrees of freedom:
// [dev sqrt(edf / chi2(1 - a/2)), dev sqrt(edf / chi2(a/2))], a = 1 - confidence.
void deviation_interval(double dev, double edf, double confidence, double& lo, double& hi);

// The noise parameters of a curve (taus ascending, adev at each): see docs/ALLAN.md, "Reading
// the noise terms".
NoiseParameters identify_noise(std::span<const double> tau_s, std::span<const double> adev);

// Units. A rate in deg/s or rad/s converts to the units gyro data sheets and Kalibr use.
enum class RateUnit { deg_per_s, rad_per_s, other };
// "deg/s", "rad/s", or "native" for another unit.
std::string rate_unit_name(RateUnit unit);
// The unit a name says: "deg/s" or "dps", "rad/s" or "rads", or a column name ending in _dps or
// _rads; RateUnit::other for any other name.
RateUnit rate_unit_named(std::string_view name);
// The factor from the rate unit to deg/s (1, 180/pi; NaN for another unit).
double to_deg_per_s(RateUnit unit);
// N (U sqrt(s)) in deg/sqrt(h): N_deg * 60, as sqrt(1 h) = 60 sqrt(s).
double arw_deg_per_sqrt_h(double n, RateUnit unit);
// N in rad/s/sqrt(Hz) (Kalibr's gyroscope_noise_density): N_rad.
double arw_rad_per_s_sqrt_hz(double n, RateUnit unit);
// B (U) in deg/h: B_deg * 3600.
double bias_deg_per_h(double b, RateUnit unit);
// K (U / sqrt(s)) in deg/h/sqrt(h): K_deg * 3600 * 60.
double rrw_deg_per_h_sqrt_h(double k, RateUnit unit);
// K in rad/s^2/sqrt(Hz) (Kalibr's gyroscope_random_walk): K_rad.
double rrw_rad_per_s2_sqrt_hz(double k, RateUnit unit);

}  // namespace driftflow

DRIFTFLOW_API_END
