// Pipelines: sources that make lanes, the lane stages every lane runs, and sinks that take the
// outputs, declared in YAML, validated before anything runs, and executed as one oneTBB flow
// graph per run.
//
// The graph: each source feeds chunks of rows (at most `in_flight` per source at a time, so
// memory does not grow with the input) to a node that marks each lane's prior window; each
// lane then runs its stages as a chain of serial nodes, one per stage, so a lane's samples stay
// in order while lanes run in parallel; a serial writer node collects the lanes of each chunk
// and hands complete chunks to the sinks in order. Outputs are therefore the same bit for bit
// whatever the number of threads and whatever the order in which lanes finish.
//
// Threading: load_pipeline() and run_pipeline() are called from one thread; run_pipeline()
// uses oneTBB's threads (and one thread per live device source) inside and returns when the
// run is over. A Source is called from one thread at a time; a Sink's begin(), write() and
// finish() are called from one thread at a time, in that order. Lifetime: a PipelineSpec keeps
// pointers to the stage types of the Registry it was validated against, which must outlive it.
#pragma once

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <driftflow/error.hpp>
#include <driftflow/export.h>
#include <driftflow/params.hpp>
#include <driftflow/plugin.hpp>
#include <driftflow/registry.hpp>
#include <driftflow/stage.hpp>

DRIFTFLOW_API_BEGIN

namespace driftflow {

// A block of consecutive rows of one source.
struct Chunk {
  std::size_t source = 0;                   // the source's index in the pipeline
  std::uint64_t seq = 0;                    // dense per source from 0
  std::uint64_t first_row = 0;              // the source's index of the chunk's first row
  std::vector<std::string> lines;           // each row's text as read (for the csv sink)
  std::vector<std::uint64_t> line_numbers;  // each row's line in its file (0 for a device)
  // The time column in seconds as written (for `unit: ns`, seconds from the first stamp), NaN
  // where it could not be read; empty when the source has no time.
  std::vector<double> time;
  // The source's sample period in seconds as known when the chunk was read (from the time
  // column, or a given rate); NaN while unknown.
  double period = std::numeric_limits<double>::quiet_NaN();
  // [k][i]: the i-th row's sample of the source's k-th lane; the lane stages transform them in
  // place, so after the last stage they hold the lane's outputs.
  std::vector<std::vector<Sample>> lanes;
  std::size_t rows() const { return lines.size(); }
};

// Faults a source counts, per lane and for the source as a whole.
struct LaneFaults {
  std::uint64_t bad_rows = 0;            // empty, non-numeric, non-finite or missing cells
  std::vector<std::uint64_t> first_bad;  // their lines (up to 10)
};
struct SourceFaults {
  std::uint64_t blank_lines = 0;  // lines with nothing on them (not rows)
  std::uint64_t comment_lines = 0;
  std::uint64_t time_backwards = 0;  // time stamps not after the one before
  std::uint64_t time_jumps = 0;      // steps longer than 1.5 times the median step
  std::uint64_t time_unreadable = 0;
  std::vector<std::uint64_t> first_time_faults;  // their lines (up to 10)
  std::uint64_t garbage_lines = 0;               // a device's lines that did not parse
  std::uint64_t reopens = 0;                     // a device that went away and came back
  bool truncated = false;                        // max_rows stopped it with rows left
  std::vector<LaneFaults> lanes;
  // A device's lines dropped whole: cut by opening or losing the device (their start or their
  // end never came), or read and not yet parsed when the run was stopped. (Last, so that the
  // members before it keep their places for plugins built earlier.)
  std::uint64_t dropped_lines = 0;
  // How long a device was away in all, in seconds: from each loss to its reopening.
  double away_s = 0;
  // A bus (the mqtt source): connections to the broker after the first, one per loss.
  std::uint64_t reconnects = 0;
  // Samples missing by the time stamps: a step of k sample periods (k >= 2) counts k - 1.
  // Without time stamps in the data, each time away divided by the sample period.
  std::uint64_t lost_samples = 0;
  // Messages dropped because the source's queue was full (a run slower than its data).
  std::uint64_t overflow = 0;
  // Messages on topics that match the subscription but name no device of the run.
  std::uint64_t other_topics = 0;
};

// Where a source or sink runs: the pipeline's name and folder, the prior window, the stop flag.
struct SourceContext {
  std::string pipeline;
  std::filesystem::path base_dir;  // relative input paths resolve against it
  std::uint64_t n_min = 0;         // bad rows inside the prior window are errors
  std::size_t chunk_rows = 4096;
  const std::atomic<bool>* stop = nullptr;  // set when the run must end (Ctrl-C, a failure)
  // Samples per chunk at most (rows x the source's columns): a wide source sends fewer rows
  // per chunk, so that reading, compensating and writing overlap instead of taking turns.
  // (Last, so that the members before it keep their places for plugins built earlier.)
  std::size_t chunk_samples = 16384;
  // What a bad row's error ends with under bad_rows: fail, after the row's place and why:
  // empty for " (bad_rows: fail)", the pipeline's option. A command that sets the option
  // itself says what it needs instead (`driftflow allan`: every row must be a number).
  std::string bad_row_note;
  // Rows per chunk for a source of `columns` lanes: chunk_rows, or fewer so that a chunk
  // holds at most chunk_samples samples, but at least 64 rows (or chunk_rows if smaller): a
  // chunk costs a message per lane, which 1,024 lanes of 16 rows spend more time on than on
  // the samples (BM_Lanes, docs/PERFORMANCE.md).
  std::size_t rows_per_chunk(std::size_t columns) const {
    const std::size_t by_samples = chunk_samples / (columns > 0 ? columns : 1);
    return std::min(chunk_rows, std::max<std::size_t>(64, by_samples));
  }
};
struct SinkContext {
  std::string pipeline;
  std::filesystem::path base_dir;  // relative output paths resolve against it
};

class Source {
 public:
  virtual ~Source() = default;
  virtual const std::string& device() const = 0;
  virtual const std::vector<std::string>& columns() const = 0;  // one lane each, in order
  virtual const std::string& header_text() const = 0;           // the header line for the csv sink
  virtual std::string where() const = 0;                        // its path or port, for messages
  // Fills `chunk` (cleared by the caller) with the next rows, at most chunk_rows; false when
  // there are none left or the stop flag is set. Throws driftflow::Error naming file and line
  // for a row it cannot accept (a bad row inside the prior window, or bad_rows: fail).
  virtual bool next(Chunk& chunk) = 0;
  // True for a device: next() waits for data, so the source runs on a thread of its own.
  virtual bool live() const { return false; }
  // The fraction of the input read so far (files), NaN when unknown (devices).
  virtual double progress() const { return std::numeric_limits<double>::quiet_NaN(); }
  // The sample period in seconds from the time column or a given rate; NaN when unknown. It
  // may become known while reading; each chunk carries the value of its time (Chunk::period).
  virtual double sample_period() const = 0;
  // The field delimiter of its rows, for the csv sink.
  virtual char delimiter() const { return ','; }
  // Input units per lane unit: the lanes' values are the input divided by it. The csv sink
  // multiplies the compensated values back, so that <column>_comp stands in the input's unit
  // beside its column.
  virtual double scale() const { return 1.0; }
  // The file it reads, so that no output may replace it; empty for none.
  virtual std::filesystem::path input_path() const { return {}; }
  virtual SourceFaults faults() const = 0;
};

// The lanes of a run, for the sinks.
struct LaneInfo {
  std::string name;    // "<device>.<column>"
  std::string device;  // of its source
  std::string column;
  std::size_t source = 0;  // index of its source
  std::size_t index = 0;   // its index among the lanes of its source
};
struct RunInfo {
  std::string pipeline;
  std::uint64_t n_min = 0;
  std::vector<LaneInfo> lanes;
  std::vector<const Source*> sources;
  std::vector<std::vector<std::size_t>> lanes_of_source;  // global lane indices per source
  std::vector<std::string> stages;                        // the lane stages, by type
  std::vector<std::string> plugins;  // the plugins named, as "plugin NAME VERSION, PATH"
  // Set when the run must end (Ctrl-C, a failure): a sink that waits (for a broker) watches
  // it. (Last, so that the members before it keep their places for plugins built earlier.)
  const std::atomic<bool>* stop = nullptr;
};

// How a run ended.
struct RunSummary {
  enum class Status { complete, interrupted, failed };
  Status status = Status::complete;
  std::string error;         // for failed: lane, stage and sample, or the I/O error
  bool input_error = false;  // the failure came from the data (exit 2), not the environment
  // No lane output a sample after its prior window (the input ended, or a signal came, before
  // any did): a failed run then, or an interrupted one; either way no output is committed.
  bool prior_incomplete = false;
  std::vector<std::uint64_t> rows_written;  // per source
  // Per source, the rows it gave to the stages. More than rows_written only when the run stopped
  // or failed with rows still in the stages: those were read and not written, and say so.
  std::vector<std::uint64_t> rows_read;
  std::vector<SourceFaults> faults;  // per source
  // Per lane, null when its prior window never completed. Their `akf` and `ar1` pointers are
  // valid only inside Sink::finish(); run_pipeline() clears them before it returns.
  std::vector<std::shared_ptr<const LaneModel>> models;
  std::vector<double> lane_seconds;  // per lane, time in its stages
  std::vector<std::string> lanes;    // per lane, its name
  double seconds = 0;
  std::vector<std::string> outputs;  // the files the sinks wrote
  std::vector<std::string> texts;    // the sinks' summaries for a terminal
  // (Last, so that the members before it keep their places for plugins built earlier.)
  // For failed: what the error is about, as error_kind() tells it of an exception.
  ErrorKind error_kind = ErrorKind::data;
  // The report sink's report.json as text, also when it writes no file: what an embedder (the
  // Python package) reads; empty without a report sink.
  std::string report_json;
  // Per lane, whether it output a sample after its prior window (a lane whose input ended at
  // its n_min-th sample has a model but compensated nothing).
  std::vector<bool> compensated;
  // For failed: the sample (its row in its source, from 0) the error is about, when it is
  // about one (a bad cell inside the prior window, a stage's failure at a sample).
  std::optional<std::uint64_t> error_sample;
};

// Progress of a running pipeline, reported about five times a second.
struct RunProgress {
  std::uint64_t samples = 0;  // samples written, all lanes
  std::uint64_t lanes = 0;
  double fraction = std::numeric_limits<double>::quiet_NaN();  // of the inputs read; NaN: unknown
  double seconds = 0;
};

class Sink {
 public:
  virtual ~Sink() = default;
  // The files it will write for this run, before begin(): the run refuses outputs that name
  // an input or each other.
  virtual std::vector<std::filesystem::path> outputs_for(const RunInfo& run) const = 0;
  // Before the first chunk. Throws driftflow::Error for an output it cannot open.
  virtual void begin(const RunInfo& run) = 0;
  // A chunk whose lanes have passed every stage, in order for each source. `models[k]` is the
  // model of the source's k-th lane once its prior window completed (null before).
  virtual void write(const Chunk& chunk, std::span<const LaneModel* const> models) = 0;
  // After the last chunk, also when the run was interrupted or failed: complete the outputs
  // with what was written.
  virtual void finish(const RunSummary& summary) = 0;
  // After finish(): the files it wrote, and a few lines for a terminal ("" for none).
  virtual std::vector<std::string> outputs() const { return {}; }
  virtual std::string summary() const { return {}; }
};

// A validated stage, source or sink of a pipeline: its type, its values, and where it was
// declared ("pipelines/x.yaml:12:5 stages[2]") for messages while running.
struct StageConfig {
  const StageType* type = nullptr;
  ParamValues values;
  std::string where;
};

struct PipelineSpec {
  std::string name;
  std::filesystem::path file;      // the YAML file ("" when built in code)
  std::filesystem::path base_dir;  // relative input paths resolve against it
  std::filesystem::path out_dir;   // relative output paths resolve against it
  std::uint64_t n_min = 5000;
  std::size_t chunk_rows = 4096;      // rows per chunk at most
  std::size_t chunk_samples = 16384;  // samples per chunk at most (SourceContext)
  std::size_t in_flight = 4;          // chunks per source in the graph at a time
  std::vector<StageConfig> sources, stages, sinks;
  // The plugins the YAML named, and the registry they were loaded into (the caller's plus
  // theirs), which the StageConfig types point into; null when the YAML names no plugin.
  std::vector<PluginInfo> plugins;
  std::shared_ptr<const Registry> registry;
  // Saved models (YAML `model: {load, save}`, the tool's --load-model and --save-model): each
  // lane's model is read from `model_load` and fitted on its saved window before the first
  // sample, and written to `model_save` once its prior window completes; empty for none.
  std::filesystem::path model_load, model_save;
};

// A pipeline that failed validation: every problem found, one per line, each as
// "FILE:LINE:COLUMN: PATH: message" (control bytes in it escaped, at most about 2,000
// characters).
class PipelineError : public ArgumentError {
 public:
  explicit PipelineError(std::vector<std::string> problems);
  const std::vector<std::string>& problems() const { return problems_; }

 private:
  PipelineError(std::vector<std::string> problems, int);  // made one line each already

  std::vector<std::string> problems_;
};

// Reads and validates a YAML pipeline. `overrides` are "key.path=value" settings applied to the
// YAML before validation (`prior=2000`, `stages[2].t_max=100`, `sources[0].path=x.csv`). Throws
// PipelineError listing every problem: an unknown key or stage type (with the nearest names), a
// wrong type, a missing required value, an out-of-range value, stages in an order that cannot
// work. `out_dir`: where relative output paths resolve ("" = the YAML file's folder).
PipelineSpec load_pipeline(const std::filesystem::path& file, const Registry& registry,
                           const std::vector<std::string>& overrides = {},
                           const std::filesystem::path& out_dir = {});
// The same from YAML text; `name` stands for the file in messages and `base_dir` for its folder.
PipelineSpec load_pipeline_text(const std::string& text, const std::string& name,
                                const std::filesystem::path& base_dir, const Registry& registry,
                                const std::vector<std::string>& overrides = {},
                                const std::filesystem::path& out_dir = {});

namespace run_params {
inline constexpr ParamSpec threads{.name = "threads",
                                   .type = ParamType::integer,
                                   .min = 0,
                                   .max = 1024,
                                   .default_value = 0,
                                   .doc = "worker threads (0 = one per core)"};
}  // namespace run_params

struct RunOptions {
  int threads = param_default<int>(run_params::threads);  // 0: one per core
  // Set from outside (a signal handler) to end the run early: sources stop, what is in flight
  // is finished and written, sinks complete their outputs.
  std::atomic<bool>* stop = nullptr;
  // Called from a thread of its own while the run goes on; empty for none.
  std::function<void(const RunProgress&)> progress_callback;
};

// Runs a pipeline. Sources, stages and sinks are made from the spec first (errors: Error).
// Returns how the run ended; a failure inside a stage names lane, stage and sample and stops
// the run with everything before it written.
RunSummary run_pipeline(const PipelineSpec& spec, const RunOptions& options = {});

}  // namespace driftflow

DRIFTFLOW_API_END
