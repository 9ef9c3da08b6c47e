// Outlier clip (paper eqs. 3-6; spec section 1): a k-sigma band fitted on the prior window.
//
// Threading: an OutlierClip is immutable after fit(); its const methods are safe from any number
// of threads. Lifetime: a small value type, copy it freely.
#pragma once

#include <cstddef>
#include <span>
#include <string_view>

#include <driftflow/export.h>
#include <driftflow/params.hpp>

DRIFTFLOW_API_BEGIN

namespace driftflow {

// Where the band is applied: `prior` clamps only the prior window (the paper's "single-step prior
// processing" feeding the C-C method); `stream` also clamps every later sample to the prior's
// band, which reproduces the paper but caps any real rotation at k sigma of the resting noise.
enum class ClipApply { prior, stream };

namespace outlier_clip_params {
inline constexpr std::string_view apply_choices[] = {"prior", "stream"};
inline constexpr ParamSpec k_sigma{
    .name = "k_sigma",
    .type = ParamType::real,
    .unit = "sigma",
    .min = 0.5,
    .max = 1000,
    .default_value = 3,
    .doc = "half-width of the clip band in prior standard deviations (eq. 6)"};
inline constexpr ParamSpec apply{
    .name = "apply",
    .type = ParamType::choice,
    .default_value = 0,
    .choices = apply_choices,
    .doc =
        "prior: clip the prior window only; stream: also clip later samples (paper reproduction)"};
inline constexpr const ParamSpec* all[] = {&k_sigma, &apply};
}  // namespace outlier_clip_params

struct OutlierClipOptions {
  double k_sigma = param_default<double>(outlier_clip_params::k_sigma);
  ClipApply apply = choice_default<ClipApply>(outlier_clip_params::apply);
};

// A prior cell further than this many interquartile ranges of the window from its median is no
// reading of the sensor: as the sources' max_excursion (1e6 half-ranges of the resting noise)
// says for a later sample, the full scale of a MEMS gyro is some 1e3 to 1e5 times its resting
// noise. The one-pass 3-sigma clip (eq. 6) cannot take such a cell: one garbled 1e10 among
// values near -430 widens the band to 1.3e9, the normalisation then maps the whole window near
// -1, and the filter's outputs are a constant far from the data.
inline constexpr double kPriorCellLimit = 1e6;

// Throws driftflow::Error naming the first prior sample beyond kPriorCellLimit interquartile
// ranges from the window's median (where over half the window is one value, the smallest step
// from it stands for the range; a constant window passes). A departure from the spec, which
// clips in one pass whatever the window holds (docs/ALGORITHM.md, "Departures from the
// specification").
void check_prior_cells(std::span<const double> prior);

class OutlierClip {
 public:
  // Fits the band on the prior window: mean (eq. 4) and sample standard deviation with N-1 in
  // the denominator (eq. 5); the band is [mean - k*s, mean + k*s] (eq. 6), one pass, not
  // iterated. Throws driftflow::Error for fewer than 2 samples, a non-finite sample or one that
  // check_prior_cells() refuses (its index is in Error::sample()), or a standard deviation that
  // overflows.
  static OutlierClip fit(std::span<const double> prior, const OutlierClipOptions& options = {});

  double mean() const { return mean_; }
  double std_dev() const { return std_; }
  double lower() const { return lower_; }
  double upper() const { return upper_; }
  ClipApply apply_to() const { return apply_; }

  // Clamps to the band (eq. 6).
  double clamp(double x) const { return x < lower_ ? lower_ : (x > upper_ ? upper_ : x); }
  // A sample after the prior window: clamped in `stream` mode, unchanged in `prior` mode.
  double stream(double x) const { return apply_ == ClipApply::stream ? clamp(x) : x; }
  // Clamps a prior window in place; returns how many samples were moved.
  std::size_t clamp_prior(std::span<double> prior) const;

 private:
  double mean_ = 0, std_ = 0, lower_ = 0, upper_ = 0;
  ClipApply apply_ = ClipApply::prior;
};

}  // namespace driftflow

DRIFTFLOW_API_END
