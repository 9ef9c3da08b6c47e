// The lane machinery shared by the flow graph and the in-process chain.
#include <cmath>
#include <limits>
#include <string>

#include <driftflow/error.hpp>
#include <driftflow/stage.hpp>

#include "engine/saved_model.hpp"

namespace driftflow {

StageRunner::StageRunner(std::string name, std::unique_ptr<LaneStage> stage)
    : name_(std::move(name)), stage_(std::move(stage)) {}

StageRunner StageRunner::branch(std::string name, std::unique_ptr<LaneStage> stage) {
  StageRunner r(std::move(name), std::move(stage));
  r.is_branch_ = true;
  return r;
}

StageRunner::~StageRunner() {
  // The branch's model outlives this runner (the lane's model holds it); what the stage lent
  // to it dies here.
  if (branch_model_) branch_model_->drop_lent();
}

void StageRunner::run(std::span<Sample> batch, std::uint64_t first, LaneModel* model) {
  try {
    if (model && !fitted_) {
      if (is_branch_) {
        fit_branch(*model);
      } else {
        stage_->fit(*model);
      }
      fitted_ = true;
    }
    if (!fitted_) return;  // the whole batch is prior
    if (!is_branch_) {
      process(batch, first);
      return;
    }
    if (!branch_model_) return;  // the branch could not be fitted on this lane
    scratch_.assign(batch.begin(), batch.end());
    for (Sample& s : scratch_) s.value = s.raw;
    process(scratch_, first);
    for (std::size_t i = 0; i < batch.size(); ++i) {
      if (!(batch[i].flags & (Sample::prior | Sample::skipped))) {
        batch[i].baseline = branch_model_->to_input(scratch_[i].value);
      }
    }
  } catch (const Interrupted&) {
    throw;
  } catch (const Error& e) {
    throw_like(e, "stage " + name_ + ": " + e.what());
  }
}

void StageRunner::fit_branch(LaneModel& lane) {
  auto own = std::make_shared<LaneModel>();
  own->lane = lane.lane;
  own->n_min = lane.n_min;
  own->prior = lane.prior;  // still raw: the branch runs before the lane's first stage
  own->stop = lane.stop;
  try {
    stage_->fit(*own);
  } catch (const Interrupted&) {
    throw;
  } catch (const Error&) {
    return;  // a prior the branch cannot fit (an AR(1) on a constant one): no branch here
  }
  branch_model_ = own;
  lane.put(LaneBranch{std::move(own)});
}

// The samples after the window, in runs without skipped ones.
void StageRunner::process(std::span<Sample> batch, std::uint64_t first) {
  std::size_t i = 0;
  while (i < batch.size()) {
    while (i < batch.size() && (batch[i].flags & (Sample::prior | Sample::skipped))) ++i;
    std::size_t j = i;
    while (j < batch.size() && !(batch[j].flags & (Sample::prior | Sample::skipped))) ++j;
    if (j > i) stage_->process(batch.subspan(i, j - i), first + i);
    i = j;
  }
}

PriorWindow::PriorWindow(std::string lane, std::uint64_t n_min)
    : lane_(std::move(lane)), n_min_(n_min) {
  values_.reserve(static_cast<std::size_t>(n_min));
}

std::shared_ptr<LaneModel> PriorWindow::mark(std::span<Sample> batch, std::uint64_t first) {
  if (done_) return nullptr;
  std::shared_ptr<LaneModel> model;
  for (std::size_t i = 0; i < batch.size() && !done_; ++i) {
    Sample& s = batch[i];
    if (s.flags & Sample::skipped) continue;
    if ((s.flags & Sample::missing) || !std::isfinite(s.value)) {
      throw Error("sample " + std::to_string(first + i) + " inside the prior window (n_min = " +
                      std::to_string(n_min_) + ") is not a finite number",
                  first + i);
    }
    s.flags |= Sample::prior;
    values_.push_back(s.value);
    if (values_.size() == n_min_) {
      done_ = true;
      model = std::make_shared<LaneModel>();
      model->lane = lane_;
      model->n_min = n_min_;
      if (keep_raw_) model->put(PriorRaw{values_});
      model->prior = std::move(values_);
      values_ = {};
    }
  }
  return model;
}

double output_of(const Sample& s, const LaneModel* model) {
  if (s.flags & Sample::prior) return s.raw;
  if ((s.flags & (Sample::missing | Sample::skipped)) || !model) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  return model->to_input(s.value);
}

LaneChain::LaneChain(std::string lane, std::uint64_t n_min, std::vector<StageRunner> stages)
    : prior_(std::move(lane), n_min), stages_(std::move(stages)) {}

void LaneChain::fit_on(const std::vector<double>& window) {
  if (count_ > 0 || model_) throw Error("a saved model is loaded before the first sample");
  model_ = fit_saved(prior_, stages_, window);
}

void LaneChain::push(std::span<Sample> batch) {
  const std::uint64_t first = count_;
  count_ += batch.size();
  std::shared_ptr<LaneModel> completed = prior_.mark(batch, first);
  for (StageRunner& s : stages_) s.run(batch, first, completed.get());
  if (completed) model_ = completed;  // fitted: every stage took it without an error
}

}  // namespace driftflow
