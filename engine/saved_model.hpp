// Saved models: a lane's fitted model in a file, so that a device that restarts compensates from
// its first sample instead of collecting a new prior window (5,000 samples, 42 s at 120 Hz).
//
// The format (docs/MODELS.md) is JSON, version 1: driftflow's version, the lane, the options
// (n_min and every lane stage with every parameter's value), the raw prior window (base64 of
// little-endian float64), and what the stages fitted on it: the report's figures (tau, m, l,
// q, r, ...), the clip band, the normaliser, the series the phase-space store is built from,
// and the AR(1) fit. A model is loaded by fitting the lane's stages again on the saved window,
// which is what makes the loaded lane the same bit for bit as a run that fitted that window
// itself and went on; every fitted value is then checked against the saved one, so a model
// saved by a build that computes differently is refused rather than used.
//
// Threading: plain functions; a LaneModel is read by one thread. Lifetime: plain values.
#pragma once

#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include <driftflow/export.h>
#include <driftflow/pipeline.hpp>

DRIFTFLOW_INTERNAL_BEGIN

namespace driftflow {

// What PriorWindow attaches to the model it makes when asked to (keep_raw()): the window as read.
struct PriorRaw {
  std::vector<double> values;
};

// The options a model belongs to, as text: n_min and each stage with every parameter.
std::string model_options(const std::vector<StageConfig>& stages, std::uint64_t n_min);

// The file of a lane's model in a folder.
std::filesystem::path model_file(const std::filesystem::path& dir, const std::string& lane);

// Writes the model of a fitted lane (it must hold PriorRaw) to `file`, atomically: under a
// temporary name, renamed when complete. Throws OutputError.
void save_model(const std::filesystem::path& file, const LaneModel& model, const std::string& lane,
                const std::string& options);

struct SavedModel {
  std::string lane;
  std::vector<double> prior;  // the raw window
  std::string fitted;         // the fitted values as JSON, checked after the refit
};

// Reads a model for `lane` with `options`. Throws Error saying why it is refused: no such
// file, not a model, another format version, another driftflow version, another lane, other
// options (naming the first that differs).
SavedModel load_model(const std::filesystem::path& file, const std::string& lane,
                      const std::string& options);

// Checks the refitted model against the saved values; throws Error naming the first that
// differs.
void check_refit(const SavedModel& saved, const LaneModel& refit,
                 const std::filesystem::path& file);

// Fits a lane's stages on a saved window, as when the window completes in a run: marks it in
// `prior` and runs every stage on it. Returns the fitted model.
std::shared_ptr<LaneModel> fit_saved(PriorWindow& prior, std::span<StageRunner> runners,
                                     const std::vector<double>& window);

}  // namespace driftflow

DRIFTFLOW_INTERNAL_END
