// The built-in adaptive rules and the table of rule types (include/driftflow/adaptive_rule.hpp).
#include <algorithm>
#include <deque>
#include <mutex>

#include <Eigen/Eigenvalues>

#include <driftflow/adaptive_rule.hpp>
#include <driftflow/akf_psr.hpp>
#include <driftflow/error.hpp>
#include <driftflow/registry.hpp>
#include <driftflow/rest_level.hpp>

namespace driftflow {

namespace {

// Sage-Husa fading-memory estimate of R: R = (1 - d) R + d (nu nu^T - P-), with
// d_k = (1 - b) / (1 - b^(k+1)) and k = 1, 2, ... counting the updates. Counting from 1 (not
// 0, where d = 1 would discard R) keeps weight b / (1 + b) on the prior's r in the first step.
// nu nu^T has rank one, so the estimate is often indefinite; and an R that grows without bound
// lowers the gain until the filter runs on its own stored outputs, which can diverge. So R is
// made symmetric and its eigenvalues are clamped to [r / r_bound, r * r_bound].
class SageHusa final : public AdaptiveRule {
 public:
  explicit SageHusa(const AkfPsrOptions& o)
      : b_(o.fading_factor),
        b_pow_(o.fading_factor),
        r_lo_(o.r / o.r_bound),
        r_hi_(o.r * o.r_bound) {}

  void adapt(MatrixRef R, ConstVectorRef nu, ConstMatrixRef P_pred) override {
    b_pow_ *= b_;
    const double d = (1.0 - b_) / (1.0 - b_pow_);
    // In fixed-size matrices, as the filter's own: the eigen-solver then runs the same code.
    switch (R.rows()) {
      case 2:
        return fade<2>(R, nu, P_pred, d);
      case 3:
        return fade<3>(R, nu, P_pred, d);
      case 4:
        return fade<4>(R, nu, P_pred, d);
      case 5:
        return fade<5>(R, nu, P_pred, d);
      default:
        throw Error("sage_husa: no embedding dimension " + std::to_string(R.rows()));
    }
  }

 private:
  template <int M>
  void fade(MatrixRef R_ref, ConstVectorRef nu_ref, ConstMatrixRef P_ref, double d) const {
    using Mat = Eigen::Matrix<double, M, M>;
    using Vec = Eigen::Matrix<double, M, 1>;
    const Mat R_old = R_ref;
    const Vec nu = nu_ref;
    const Mat P_pred = P_ref;
    Mat cand = (1.0 - d) * R_old + d * (nu * nu.transpose() - P_pred);
    cand = 0.5 * (cand + cand.transpose()).eval();
    const Eigen::SelfAdjointEigenSolver<Mat> eig(cand);
    const Vec lambda = eig.eigenvalues().cwiseMax(r_lo_).cwiseMin(r_hi_);
    // Assigned, not constructed: Eigen evaluates an assigned product through a temporary, in
    // another order of operations than one built in place, and this keeps 0.1.0's outputs.
    Mat R = R_old;
    R = eig.eigenvectors() * lambda.asDiagonal() * eig.eigenvectors().transpose();
    R = 0.5 * (R + R.transpose()).eval();
    R_ref = R;
  }

  double b_, b_pow_;  // b, and b^(k+1) for the weight of update k
  double r_lo_, r_hi_;
};

// adaptive: motion (docs/MOTION.md). The rest model only knows rest, so each new measurement is
// tested against it before it is used:
//   nu = z_{k+1} - X-_m,  s = P-_mm + R_mm: motion if nu^2 > motion_gate s   (the innovation)
//   motion if (z_{k+1} - level)^2 > motion_gate r                        (the rest level)
// with level the mean of the normalised prior, then followed by the outputs at rest
// (level += (out - level) / n_max). While moving the output is the measurement itself, nothing
// enters the store (the library keeps only the dynamics of rest), and P is left as it was; a
// missing sample changes nothing either. The lane rests again once max(rest_hold, span + 1)
// measurements in a row are at the rest level, so that no phase vector holds motion; then
// P = P_0. A window of max(50, n_prior / 10) inputs that is steady (variance <= 2 r) but off the
// level makes that the new rest level (a bias that moved, or a constant rotation, which a gyro
// cannot tell from one): the filter then works in coordinates y = z - offset, until z is back at
// the level of offset 0.
class Motion final : public AdaptiveRule {
 public:
  Motion(std::span<const double> prior, const AkfPsrOptions& o)
      : gate_(o.motion_gate),
        r_(o.r),
        n_max_(o.n_max),
        hold_(std::max(o.rest_hold, (o.m - 1) * o.tau + 1)) {
    double sum = 0;
    for (double y : prior) sum += y;
    level_ = sum / static_cast<double>(prior.size());
    last_z_ = prior.back();
    // A tenth of the prior: longer than the steady part of any turn of the harness, short
    // enough that a lane whose bias moved during a motion rests again within seconds.
    window_.assign(std::max<std::size_t>(50, prior.size() / 10), 0.0);
  }

  Verdict measure(double z, const Prediction& p) override {
    last_z_ = z - offset_;
    push_window(z);
    // Is y at the rest level at all (a gyro at rest measures its bias plus noise)?
    auto off_level = [&](double y) { return (y - level_) * (y - level_) > gate_ * r_; };
    bool restart = false;
    if (!moving_) {
      // ... and can the rest model explain it (its innovation)?
      const double nu_m = last_z_ - p.x;
      if (nu_m * nu_m > gate_ * p.s || off_level(last_z_)) {
        moving_ = true;
        ++episodes_;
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
        if (var <= kSteady * r_ && off_level(mean - offset_)) {
          offset_ = mean - level_;
          last_z_ = z - offset_;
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
      if (rest_run_ >= hold_) {
        moving_ = false;
        restart = true;  // the state estimate is stale: start afresh
      }
    }
    if (moving_) {
      // Motion passes. Nothing enters the store: the library keeps the dynamics of rest, so
      // compensation resumes from it as soon as the lane rests; P waits too.
      ++samples_;
      return {.y = last_z_, .pass = true, .out = z};
    }
    return {.y = last_z_, .restart = restart};
  }

  Verdict missing() override {
    if (!moving_) return {};
    // No measurement while moving: the motion goes on as far as anyone knows. The history
    // repeats the last measurement; the store and P wait for rest, as for a measured one.
    ++samples_;
    return {.y = last_z_, .pass = true, .out = last_z_ + offset_};
  }

  double output(double x, bool measured) override {
    // The rest level follows slow bias changes, with the memory of the store.
    if (measured) level_ += (x - level_) / static_cast<double>(n_max_);
    return x + offset_;
  }

  std::uint64_t motion_samples() const override { return samples_; }
  std::uint64_t motion_episodes() const override { return episodes_; }
  bool moving() const override { return moving_; }

 private:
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

  // The variance of a steady window, in units of r: a window of 50 or more samples of rest
  // noise exceeds 2 r with probability below 1e-4 (chi-square, 49 dof).
  static constexpr double kSteady = 2.0;
  double gate_, r_;
  int n_max_, hold_;
  bool moving_ = false;
  int rest_run_ = 0;            // measurements in a row at the rest level while moving
  double level_ = 0;            // the rest level (bias), in filter coordinates
  double offset_ = 0;           // normalised input minus filter coordinates
  double last_z_ = 0;           // the last measurement, in filter coordinates
  std::vector<double> window_;  // the last max(50, n_prior / 10) inputs, a ring
  std::size_t window_n_ = 0, window_next_ = 0;
  double window_sum_ = 0, window_sq_ = 0;
  std::uint64_t samples_ = 0, episodes_ = 0;
};

// adaptive: rest_level (include/driftflow/rest_level.hpp): every output is its own.
class RestLevelRule final : public AdaptiveRule {
 public:
  RestLevelRule(std::span<const double> prior, const AkfPsrOptions& o, double phi)
      : rest_(prior,
              RestLevelOptions{
                  .noise_var = o.r, .phi = phi, .min_shift = o.min_rate, .gate = o.motion_gate}) {
    if (!(o.min_rate >= 0))
      throw ArgumentError("min_rate must be 0 (half the prior's long-run std) or positive");
  }
  Verdict measure(double z, const Prediction&) override {
    return {.pass = true, .out = rest_.update(z)};
  }
  Verdict missing() override { return {.pass = true, .out = rest_.missing()}; }
  std::uint64_t motion_samples() const override { return rest_.motion_samples(); }
  std::uint64_t motion_episodes() const override { return rest_.motion_episodes(); }
  bool moving() const override { return rest_.moving(); }

 private:
  RestLevel rest_;
};

RuleType builtin(std::string name, std::string summary, bool lets_motion_through, bool uses_model,
                 decltype(RuleType::make) make) {
  RuleType t;
  t.name = std::move(name);
  t.summary = std::move(summary);
  t.lets_motion_through = lets_motion_through;
  t.uses_model = uses_model;
  t.make = std::move(make);
  return t;
}

std::deque<RuleType> builtin_rules() {
  using Made = std::unique_ptr<AdaptiveRule>;
  std::deque<RuleType> t;
  t.push_back(builtin("none", "fixed Q and R: the paper's filter", false, true,
                      [](const RuleContext&) { return std::make_unique<AdaptiveRule>(); }));
  t.push_back(builtin(
      "sage_husa", "a fading-memory estimate of R from the innovations (fading_factor, r_bound)",
      false, true,
      [](const RuleContext& c) -> Made { return std::make_unique<SageHusa>(c.options); }));
  t.push_back(builtin("motion",
                      "the paper's filter at rest; a sample the rest model cannot explain "
                      "passes as motion (motion_gate, rest_hold)",
                      true, true, [](const RuleContext& c) -> Made {
                        return std::make_unique<Motion>(c.prior, c.options);
                      }));
  t.push_back(builtin("rest_level",
                      "the rest level at rest, the in-run bias tracked; every rotation it "
                      "detects passes with that drift removed (min_rate, motion_gate)",
                      true, false, [](const RuleContext& c) -> Made {
                        return std::make_unique<RestLevelRule>(c.prior, c.options, c.phi);
                      }));
  return t;
}

struct RuleTable {
  std::mutex mutex;
  std::deque<RuleType> types = builtin_rules();  // a deque: pointers stay valid as it grows
};

RuleTable& table() {
  static RuleTable t;
  return t;
}

}  // namespace

const RuleType* find_rule(std::string_view name) {
  RuleTable& t = table();
  const std::lock_guard lock(t.mutex);
  for (const RuleType& r : t.types)
    if (r.name == name) return &r;
  return nullptr;
}

std::vector<const RuleType*> rule_types() {
  RuleTable& t = table();
  const std::lock_guard lock(t.mutex);
  std::vector<const RuleType*> out;
  for (const RuleType& r : t.types) out.push_back(&r);
  std::sort(out.begin(), out.end(),
            [](const RuleType* a, const RuleType* b) { return a->name < b->name; });
  return out;
}

const RuleType& rule_type(std::string_view name) {
  if (const RuleType* r = find_rule(name)) return *r;
  std::string known, nearest;
  std::size_t best = 3;  // suggest only a name within two edits
  for (const RuleType* r : rule_types()) {
    known += (known.empty() ? "" : ", ") + r->name;
    const std::size_t d = edit_distance(name, r->name);
    if (d < best) {
      best = d;
      nearest = r->name;
    }
  }
  std::string msg = "unknown adaptive rule '" + std::string(name) + "'";
  if (!nearest.empty()) msg += " (did you mean " + nearest + "?)";
  throw ArgumentError(
      msg + "; the rules are " + known +
      " (a plugin's rule is known where its plugin is loaded: a pipeline's plugins:)");
}

const RuleType* rule_declaring(const ParamSpec& p) {
  RuleTable& t = table();
  const std::lock_guard lock(t.mutex);
  for (const RuleType& r : t.types)
    if (std::find(r.params.begin(), r.params.end(), &p) != r.params.end()) return &r;
  return nullptr;
}

void add_rule(RuleType type) {
  check_plain_name(type.name, "an adaptive rule's name");
  if (!type.make) throw Error("adaptive rule '" + type.name + "' has no factory (make is empty)");
  RuleTable& t = table();
  const std::lock_guard lock(t.mutex);
  for (const RuleType& r : t.types) {
    if (r.name != type.name) continue;
    if (r.origin == type.origin) return;  // the same plugin loaded again
    throw Error("adaptive rule '" + type.name + "' of " + type.origin +
                " is already registered by " + r.origin);
  }
  t.types.push_back(std::move(type));
}

RuleName::RuleName(Adaptive a) {
  constexpr const char* names[] = {"none", "sage_husa", "motion", "rest_level"};
  name_ = names[static_cast<int>(a)];
}

bool lets_motion_through(const RuleName& rule) {
  return rule_type(rule.str()).lets_motion_through;
}

void check_builtin_rule_params(const ParamValues& v, std::string_view chosen) {
  if (chosen.empty()) return;
  // Each parameter with the built-in rules that read it (the classes above): given for another,
  // it was ignored in silence.
  struct Owned {
    const ParamSpec* p;
    std::string_view by[2];  // the second "" for one rule
  };
  static const Owned owned[] = {{&akf_params::fading_factor, {"sage_husa", ""}},
                                {&akf_params::r_bound, {"sage_husa", ""}},
                                {&akf_params::motion_gate, {"motion", "rest_level"}},
                                {&akf_params::rest_hold, {"motion", ""}},
                                {&akf_params::min_rate, {"rest_level", ""}}};
  for (const Owned& o : owned) {
    if (o.by[0] == chosen || o.by[1] == chosen || !v.has(*o.p) || !v.given(*o.p)) continue;
    // (Appended: GCC 12's -Wrestrict misfires on a chain of + here.)
    std::string why(o.p->name);
    why.append(" is a parameter of adaptive ").append(o.by[0]);
    if (!o.by[1].empty()) why.append(" and ").append(o.by[1]);
    why.append(", not of ").append(chosen);
    throw ArgumentError(why);
  }
}

void check_rule_behind_clip(const RuleName& rule, bool stream_clip, bool in_yaml) {
  if (!stream_clip || !lets_motion_through(rule)) return;
  const std::string is = in_yaml ? ": " : " = ";
  throw ArgumentError("adaptive" + is + rule.str() + " lets motion through, but " +
                      (in_yaml ? "outlier_clip with apply: stream" : "clip_apply = stream") +
                      " caps every sample at k_sigma of the resting prior; use " +
                      (in_yaml ? "apply: prior" : "clip_apply = prior") + " (or adaptive" + is +
                      "none for the paper's experiment)");
}

}  // namespace driftflow
