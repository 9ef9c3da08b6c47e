// One run of a pipeline: what the graph's node bodies share. Internal to the library
// (engine/run.cpp wires the graph over it).
//
// RunState is made before the graph exists, so that every error of the configuration (a source
// that cannot open, a lane named twice, an output that is also an input) costs nothing and
// leaves nothing behind; finish() turns what the graph did into the RunSummary.
//
// Threading: made and finished on the caller's thread. While the graph runs, a field is
// written by one node only (each says which), or is safe from any thread (Failure, the
// atomics). Lifetime: the state outlives the graph, which holds references into it.
#pragma once

#include <atomic>
#include <chrono>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <driftflow/error.hpp>
#include <driftflow/pipeline.hpp>

#include "engine/tsan_sync.hpp"

namespace driftflow::graph {

using Clock = std::chrono::steady_clock;
// The graph's messages (tsan::Message: their hand-offs inside oneTBB are told to
// ThreadSanitizer; nothing else changes).
using ChunkPtr = tsan::Message<std::shared_ptr<Chunk>>;

// One lane's samples of one chunk, on their way through the lane's stages to the writer.
struct LaneBatchData {
  ChunkPtr chunk;
  std::size_t lane = 0;              // global lane index
  std::size_t k = 0;                 // index among its source's lanes
  std::shared_ptr<LaneModel> model;  // on the batch in which the lane's prior completes
  bool failed = false;
};
using LaneBatch = tsan::Message<LaneBatchData>;

// The first failure of a run, and the flag that stops the sources.
class Failure {
 public:
  explicit Failure(std::atomic<bool>& stop) : stop_(stop) {}
  // The first failure wins. `input_error`: the data's fault (exit 2), not the environment's;
  // `kind`: what it is about, for the bindings' error classes.
  // `sample`: the sample it is about, when it is about one.
  void set(std::string message, bool input_error, ErrorKind kind,
           std::optional<std::uint64_t> sample = std::nullopt);
  bool failed() const;
  std::string message() const;
  bool input_error() const;
  ErrorKind kind() const;
  std::optional<std::uint64_t> sample() const;

 private:
  std::atomic<bool>& stop_;
  mutable std::mutex mu_;
  std::string message_;
  bool input_error_ = false;
  ErrorKind kind_ = ErrorKind::data;
  std::optional<std::uint64_t> sample_;
};

struct LaneState {
  LaneInfo info;
  std::string where;  // its source's file or port
  std::unique_ptr<PriorWindow> prior;
  std::vector<StageRunner> runners;
  std::vector<double> seconds;       // per stage; each written by its own node only
  std::shared_ptr<LaneModel> model;  // set by the writer node when the batch arrives
  bool compensated = false;          // a sample after the prior window written (writer node)
  // After its failure a lane passes its batches on unprocessed, marked failed. The other lanes
  // go on with what is in flight, so every chunk before the failing one is written, whatever
  // the timing of the threads.
  std::shared_ptr<std::atomic<bool>> failed = std::make_shared<std::atomic<bool>>(false);
};

// "data/mpu.csv: lane mpu0.gx: stage akf: ... (sample 5123, line 5125)"
std::string lane_message(const LaneState& lane, const Chunk& c, const Error& e);
// For a failure that does not name its sample: the samples of the batch it happened in.
std::string in_chunk(const Chunk& c);

struct RunState {
  // Makes the sources, the lanes (their prior windows and stages) and the sinks, checks every
  // output against the inputs and each other, and begins the sinks. Throws driftflow::Error
  // (with the YAML place of the part at fault) and leaves nothing behind.
  RunState(const PipelineSpec& spec, const RunOptions& options);
  RunState(const RunState&) = delete;
  RunState& operator=(const RunState&) = delete;

  // The summary of the run the graph made: its status, faults, per-lane models and times; the
  // sinks finished; the folders made for outputs kept, or removed after a failure.
  RunSummary finish();

  const PipelineSpec& spec;
  const RunOptions& options;
  const Clock::time_point start = Clock::now();
  std::atomic<bool> stop;  // the sources stop reading: the user's signal, or a failure
  Failure failure{stop};
  std::vector<std::unique_ptr<Source>> sources;
  std::vector<std::string> source_where;  // per source, the place of its YAML entry
  std::string model_options_text;         // what a saved model of this run's lanes holds
  std::vector<std::string> saved_models;  // the model files written (by the writer node)
  RunInfo info;
  std::vector<LaneState> lanes;
  std::vector<std::unique_ptr<Sink>> sinks;
  RunSummary summary;  // rows_written: by the writer node; rows_read: after the graph
  std::atomic<std::uint64_t> samples_written{0};
  bool interrupted = false;  // by the monitor (graph::Monitor), read after it ended

 private:
  struct Branch {
    const StageType* type;
    std::string where;  // the YAML place of the sink that asked for it
  };
  std::optional<Branch> lane_branch() const;
  void make_sources();
  void load_model_of(LaneState& lane);
  void make_lanes();
  void make_sinks();
};

}  // namespace driftflow::graph
