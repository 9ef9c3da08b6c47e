// The C-C method (paper eqs. 8-17; Kim, Eykholt & Salas, Physica D 127, 1999; spec section 3):
// estimates the delay `tau`, the delay window `tau_w` and the embedding dimension `m` of a
// clipped, normalised prior window.
//
// Threading: a CcEstimate holds only its options and is immutable; operator() and statistics()
// may run concurrently from several threads. statistics() itself runs its lags as oneTBB tasks
// in the calling thread's task arena, so a caller limits its threads with tbb::task_arena.
// Results do not depend on the number of threads: the pair counts are integers, combined in a
// fixed order.
// Lifetime: results are plain values that own their memory.
#pragma once

#include <atomic>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <driftflow/export.h>
#include <driftflow/params.hpp>

DRIFTFLOW_API_BEGIN

namespace driftflow {

// How `tau` is chosen from the curves: the first local minimum of dS_bar(t) (the paper's
// reading), or the first t where S_bar(t) is zero or changes sign (the original C-C paper's
// alternative). If the chosen rule finds nothing the other is tried.
enum class TauRule { ds_bar_min, s_bar_zero };
// m = round(tau_w / tau) + 1 with halves rounded up, or floor(tau_w / tau) + 1.
enum class MRule { round, floor };

namespace cc_params {
inline constexpr std::string_view tau_rule_choices[] = {"ds_bar_min", "s_bar_zero"};
inline constexpr std::string_view m_rule_choices[] = {"round", "floor"};
inline constexpr ParamSpec t_max{
    .name = "t_max",
    .type = ParamType::integer,
    .unit = "samples",
    .min = 2,
    .max = 100000,
    .default_value = 200,
    .doc = "largest lag t of the C-C statistics S(m, r, t) (eqs. 13-17)"};
inline constexpr ParamSpec tau_rule{
    .name = "tau_rule",
    .type = ParamType::choice,
    .default_value = 0,
    .choices = tau_rule_choices,
    .doc = "rule for tau: first local minimum of dS_bar, or first zero crossing of S_bar"};
inline constexpr ParamSpec m_rule{
    .name = "m_rule",
    .type = ParamType::choice,
    .default_value = 0,
    .choices = m_rule_choices,
    .doc = "m = round(tau_w / tau) + 1 (halves up), or floor(...) + 1"};
inline constexpr ParamSpec m_max{
    .name = "m_max",
    .type = ParamType::integer,
    .min = 2,
    .max = 5,
    .default_value = 5,
    .doc = "largest embedding dimension m (the paper's 2 <= m <= 5, eq. 12)"};
inline constexpr const ParamSpec* all[] = {&t_max, &tau_rule, &m_rule, &m_max};
}  // namespace cc_params

struct CcOptions {
  int t_max = param_default<int>(cc_params::t_max);
  TauRule tau_rule = choice_default<TauRule>(cc_params::tau_rule);
  MRule m_rule = choice_default<MRule>(cc_params::m_rule);
  int m_max = param_default<int>(cc_params::m_max);
  // When set while the statistics are computed, they stop early and throw
  // driftflow::Interrupted (a run asked to stop does not wait for a long estimate).
  const std::atomic<bool>* cancel = nullptr;
};

// The statistics over t = 1..t_max; element t-1 belongs to lag t.
struct CcCurves {
  std::vector<double> s_bar;   // S_bar(t): mean of S(m, r_j, t) over m = 2..5, j = 1..4 (eq. 14)
  std::vector<double> ds_bar;  // dS_bar(t): mean over m of max_j S - min_j S (eqs. 15-16)
  std::vector<double> s_cor;   // S_cor(t) = dS_bar(t) + |S_bar(t)| (eq. 17)
};

struct CcResult {
  CcCurves curves;
  double sigma = 0;         // sample standard deviation (N-1) of the input; radii are j*sigma/2
  int n = 0;                // samples used
  int tau = 0;              // chosen lag
  int tau_w = 0;            // delay window: global minimum of S_cor
  int m = 0;                // chosen dimension, clamped to [2, m_max]
  int m_unclamped = 0;      // before the clamp
  int tau_localmin_ds = 0;  // first local minimum of dS_bar; 0 when there is none
  int tau_zero_s = 0;       // first zero or sign change of S_bar; 0 when there is none
  std::vector<std::string> warnings;  // fallbacks, clamps, a minimum at the end of the range
  CcOptions options;                  // the options of the estimate
};

class CcEstimate {
 public:
  // The statistics use m = 2..5, so each subseries needs at least this many points at t_max.
  static constexpr int kMinSubseriesPoints = 7;
  // The method needs at least this many samples (spec section 3).
  static constexpr int kMinSamples = 500;

  explicit CcEstimate(const CcOptions& options = {});

  // Statistics and choice. Throws driftflow::Error for fewer than kMinSamples samples, a
  // non-finite or constant input, or a t_max that leaves fewer than kMinSubseriesPoints points
  // per subseries (the message says which t_max would fit).
  CcResult operator()(std::span<const double> y) const;

  // The curves alone, for t = 1..t_max (eqs. 8-17): subseries s = 1..t of the input taken every
  // t samples and cut to floor(N/t) points, embedded with lag 1 inside each subseries; max-norm
  // correlation integrals C_s(m, r) over pairs i < j with distance <= r; then
  // S(m, r, t) = (1/t) sum_s [C_s(m, r) - C_s(1, r)^m]. Each pair's distance is carried from
  // m-1 to m along its diagonal and tested against all four radii in the same pass.
  // Same checks as operator().
  static CcCurves statistics(std::span<const double> y, int t_max,
                             const std::atomic<bool>* cancel = nullptr);

  // The choice rules of spec section 3 applied to given curves.
  CcResult choose(CcCurves curves) const;

  // m = tau_w / tau + 1, rounded by the m_rule (halves up, or floor), before the clamp.
  int dimension_unclamped(int tau_w, int tau) const;
  // The same clamped to [2, m_max].
  int dimension(int tau_w, int tau) const;

  const CcOptions& options() const { return options_; }

 private:
  CcOptions options_;
};

}  // namespace driftflow

DRIFTFLOW_API_END
