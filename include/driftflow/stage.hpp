// The stage interface: what one stage does for one lane. A lane is one scalar stream (one axis
// of one device); each lane has its own instance of every stage, so nothing is shared between
// lanes and lanes run in parallel.
//
// A lane's life has two phases. Its first n_min samples are the prior window: they pass through
// unchanged, and once the window is complete every stage is fitted on it in order (fit()),
// each transforming the window for the next and publishing what later stages need in the
// LaneModel. After that every sample goes through every stage in order (process()).
//
// The flow graph runs each stage of a lane as its own serial node, fed batches of that lane in
// order; LaneChain below runs the same stages in-process, one call after another (it is what
// driftflow::Compensator uses). Both call the stages in the same order on the same samples,
// so their outputs are the same bit for bit.
//
// Threading: a LaneStage is called by one thread at a time (its lane's node or chain), never
// concurrently; different instances are independent. fit() may use oneTBB tasks inside.
// Lifetime: stages are owned by their node or chain and live for the whole run; a LaneModel is
// shared along the chain of one lane and outlives the run's stages' use of it.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include <driftflow/attachments.hpp>
#include <driftflow/export.h>

DRIFTFLOW_API_BEGIN

namespace driftflow {

// One sample of a lane on its way through the stages.
struct Sample {
  enum Flag : std::uint8_t {
    prior = 1,    // inside the prior window: it passes through, the stages fit on it
    held = 2,     // a bad row after the prior window, replaced by the last good value
    skipped = 4,  // a bad row left out of the lane: no stage sees it, its output is empty
    missing = 8,  // a non-finite value after the prior window: the filter predicts only
  };
  double raw = 0;    // the value as read (divided by the source's scale)
  double value = 0;  // the working value, transformed in place by each stage
  std::uint8_t flags = 0;
  // The lane branch's output for this sample, in input units (the report's AR(1) baseline:
  // StageRunner::branch); NaN where the run has no branch, inside the prior window, and for a
  // missing or skipped sample.
  double baseline = std::numeric_limits<double>::quiet_NaN();
};

// What the stages of one lane learn on its prior window. Filled along the chain by fit(). What a
// stage publishes for later stages and the report is attached by type (attachments.hpp): the
// built-in stages attach OutlierClip, Normaliser, CcResult, PhaseSpace, AnyNeighbourModel
// (built by neighbours, taken by akf), and lend their AkfPsr or Ar1Kalman; a plugin attaches
// its own types the same way.
struct LaneModel : Attachments {
  std::string lane;  // "<device>.<column>"
  std::uint64_t n_min = 0;
  // The prior window in the units of the stage being fitted; each fit() may transform it in
  // place for the next stage.
  std::vector<double> prior;
  // Maps a working value after the last stage back to input units. A stage that changes units
  // (the normaliser) composes its inverse onto it.
  std::function<double(double)> to_input = [](double v) { return v; };
  // Figures for the report (name -> value), e.g. "q", "r", "tau_w".
  std::map<std::string, double> figures;
  std::vector<std::string> warnings;
  // Set when the run is asked to stop; a long fit may watch it and throw Interrupted.
  const std::atomic<bool>* stop = nullptr;
};

// What a lane branch attaches to its lane's model: the branch's own model, fitted on the raw
// prior window, with what its stage attached (the AR(1) baseline lends its Ar1Kalman).
struct LaneBranch {
  std::shared_ptr<const LaneModel> model;
};

class LaneStage {
 public:
  virtual ~LaneStage() = default;
  // The prior window is complete and `model.prior` holds it in this stage's input units. Fit,
  // transform `model.prior` for the next stage where this stage changes values, and publish what
  // later stages need. Throws driftflow::Error when the window cannot be used.
  virtual void fit(LaneModel& model) = 0;
  // Samples after the prior window, in order; transform each `value` in place. A sample flagged
  // Sample::missing carries no measurement (its value is NaN): a filter advances on its
  // prediction and leaves the value NaN. `first` is the lane's index of samples[0], for errors:
  // throw driftflow::Error(message, first + i) naming the sample.
  virtual void process(std::span<Sample> samples, std::uint64_t first) = 0;
};

// Runs one stage of a lane over batches: fits it when a batch brings the completed prior
// window, then processes the batch's samples after the window, leaving out skipped ones. The
// flow-graph node of a stage and LaneChain both call it, so the two cannot differ.
//
// A branch runner runs a stage beside the lane's own, on the raw values (the report's AR(1)
// baseline, asked for by a sink: StageType::lane_branch). It is fitted on a model of its own,
// a copy of the raw prior window attached to the lane's as LaneBranch; it works on a copy of
// each batch with value = raw and writes its output to Sample::baseline, touching nothing else.
// A branch that cannot be fitted (an AR(1) on a constant prior) leaves baseline NaN for the
// lane, which goes on. It must run before the lane's first stage, which may transform the
// prior window in place.
//
// Threading: as LaneStage. Lifetime: owns its stage; a branch forgets what its stage lent to
// the branch's model when the runner dies.
class StageRunner {
 public:
  StageRunner(std::string name, std::unique_ptr<LaneStage> stage);
  static StageRunner branch(std::string name, std::unique_ptr<LaneStage> stage);
  StageRunner(StageRunner&&) noexcept = default;
  StageRunner& operator=(StageRunner&&) noexcept = default;
  ~StageRunner();
  const std::string& name() const { return name_; }
  LaneStage& stage() { return *stage_; }
  // `first`: the lane's index of batch[0]. `model`: non-null on the batch in which the prior
  // window completes (set by the lane's PriorWindow).
  void run(std::span<Sample> batch, std::uint64_t first, LaneModel* model);

 private:
  void fit_branch(LaneModel& lane);
  void process(std::span<Sample> batch, std::uint64_t first);

  std::string name_;
  std::unique_ptr<LaneStage> stage_;
  bool fitted_ = false;
  bool is_branch_ = false;
  std::shared_ptr<LaneModel> branch_model_;  // a branch's; null until fitted, or when it failed
  std::vector<Sample> scratch_;              // a branch's copy of the batch
};

// The entry of a lane: marks the first n_min samples (skipped ones aside) as prior and, when
// the window is complete, makes the LaneModel that the stages are fitted on. Throws
// driftflow::Error, with the sample, for a non-finite or missing value inside the window.
class PriorWindow {
 public:
  PriorWindow(std::string lane, std::uint64_t n_min);
  // Marks `batch` (the lane's samples from index `first`); returns the model when the window
  // completed inside this batch, null otherwise.
  std::shared_ptr<LaneModel> mark(std::span<Sample> batch, std::uint64_t first);
  bool complete() const { return done_; }
  std::uint64_t n_min() const { return n_min_; }
  // Keep the window as read beside the model it makes (for a saved model, which holds it).
  void keep_raw() { keep_raw_ = true; }

 private:
  std::string lane_;
  std::uint64_t n_min_;
  std::vector<double> values_;
  bool done_ = false;
  bool keep_raw_ = false;
};

// The output of a sample in input units: the raw value inside the prior window, NaN for a
// missing or skipped sample, the last stage's value mapped back through model.to_input
// otherwise.
double output_of(const Sample& s, const LaneModel* model);
// Whether the lane's stages made the sample's output: after the prior window, and not skipped
// (a held or missing sample is predicted). A run none of whose samples is such compensated
// nothing.
inline bool compensated(const Sample& s) {
  return !(s.flags & (Sample::prior | Sample::skipped));
}

// The stages of one lane run in-process, in order, sample batch by sample batch.
class LaneChain {
 public:
  LaneChain(std::string lane, std::uint64_t n_min, std::vector<StageRunner> stages);
  // Processes a batch in place. Throws driftflow::Error naming the stage and the sample.
  void push(std::span<Sample> batch);
  bool fitted() const { return model_ != nullptr; }
  const LaneModel* model() const { return model_.get(); }
  // Fits the stages on a window of raw values, before the first push(), as if those values
  // had been pushed; the samples pushed after it are counted from 0. (A saved model's window.)
  void fit_on(const std::vector<double>& window);
  // Keep the prior window as read, for saving (PriorWindow::keep_raw).
  void keep_raw() { prior_.keep_raw(); }
  std::uint64_t samples() const { return count_; }

 private:
  PriorWindow prior_;
  std::vector<StageRunner> stages_;
  std::shared_ptr<LaneModel> model_;
  std::uint64_t count_ = 0;
};

}  // namespace driftflow

DRIFTFLOW_API_END
