// Running a pipeline as one oneTBB flow graph.
//
//   file source:   input_node -> limiter_node (in_flight chunks) -> [seq] split
//   device source: a thread of its own, bounded by a semaphore    -> [seq] split
//   split (serial, per source): marks each lane's prior window, sends each lane its batch
//   lane: [seq] stage 1 -> [seq] stage 2 -> ... (serial function_nodes)
//   write (serial, one for the run): collects the lanes of each chunk, hands complete chunks to
//          the sinks in order per source, then releases the source's limiter or semaphore
//
// [seq] is a sequencer_node that lets chunks through in the order of their number. It is needed:
// a serial function_node hands its next queued message to another worker *before* it passes on
// the output of the current one (oneTBB's function_input::apply_body_impl_bypass), so two nodes
// in a chain can see messages in different orders, and a filter fed chunk 8 before chunk 7
// computes something else. The writer puts the lanes of a chunk back together by number too.
//
// The graph's queues are unbounded, but nothing enters the graph unless the limiter lets it, so
// at most in_flight chunks per source exist at a time, whatever the input's length.
#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <map>
#include <mutex>
#include <semaphore>
#include <set>
#include <thread>

#include <tbb/flow_graph.h>
#include <tbb/task_arena.h>

#include <driftflow/error.hpp>
#include <driftflow/pipeline.hpp>

#include "core/output_file.hpp"
#include "core/tsan_sync.hpp"

namespace driftflow {

namespace {

using Clock = std::chrono::steady_clock;
// The graph's messages (tsan::Message: their hand-offs inside oneTBB are told to
// ThreadSanitizer; nothing else changes).
using ChunkPtr = tsan::Message<std::shared_ptr<Chunk>>;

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
  void set(std::string message, bool input_error) {
    {
      std::lock_guard<std::mutex> lock(mu_);
      if (!message_.empty()) return;
      message_ = std::move(message);
      input_error_ = input_error;
    }
    stop_.store(true);
  }
  bool failed() const {
    std::lock_guard<std::mutex> lock(mu_);
    return !message_.empty();
  }
  std::string message() const {
    std::lock_guard<std::mutex> lock(mu_);
    return message_;
  }
  bool input_error() const {
    std::lock_guard<std::mutex> lock(mu_);
    return input_error_;
  }

 private:
  std::atomic<bool>& stop_;
  mutable std::mutex mu_;
  std::string message_;
  bool input_error_ = false;
};

struct LaneState {
  LaneInfo info;
  std::string where;  // its source's file or port
  std::unique_ptr<PriorWindow> prior;
  std::vector<StageRunner> runners;
  std::vector<double> seconds;       // per stage; each written by its own node only
  std::shared_ptr<LaneModel> model;  // set by the writer node when the batch arrives
  // After its failure a lane passes its batches on unprocessed, marked failed. The other lanes
  // go on with what is in flight, so every chunk before the failing one is written, whatever
  // the timing of the threads.
  std::shared_ptr<std::atomic<bool>> failed = std::make_shared<std::atomic<bool>>(false);
};

// "data/mpu.csv: lane mpu0.gx: stage akf: ... (sample 5123, line 5125)"
std::string lane_message(const LaneState& lane, const Chunk& c, const Error& e) {
  std::string s = lane.where + ": lane " + lane.info.name + ": " + e.what();
  if (e.sample()) {
    const std::uint64_t r = *e.sample();
    s += " (sample " + std::to_string(r);
    if (r >= c.first_row && r - c.first_row < c.line_numbers.size() &&
        c.line_numbers[r - c.first_row] > 0) {
      s += ", line " + std::to_string(c.line_numbers[r - c.first_row]);
    }
    s += ")";
  }
  return s;
}

// For a failure that does not name its sample: the samples of the batch it happened in.
std::string in_chunk(const Chunk& c) {
  return " (in samples " + std::to_string(c.first_row) + " to " +
         std::to_string(c.first_row + c.rows() - 1) + ")";
}

}  // namespace

// Copies the caller's stop flag into the run's while the sources are made, before the monitor
// below exists: opening a FIFO that waits for its writer, or a header that has not come yet,
// must see a Ctrl-C at once.
class StopRelay {
 public:
  StopRelay(const std::atomic<bool>* from, std::atomic<bool>& to) {
    if (!from) return;
    thread_ = std::thread([this, from, &to] {
      std::unique_lock<std::mutex> lock(mu_);
      while (!cv_.wait_for(lock, std::chrono::milliseconds(20), [this] { return done_; })) {
        if (from->load()) to.store(true);
      }
    });
  }
  ~StopRelay() { end(); }
  StopRelay(const StopRelay&) = delete;
  StopRelay& operator=(const StopRelay&) = delete;
  void end() {
    if (!thread_.joinable()) return;
    {
      std::lock_guard<std::mutex> lock(mu_);
      done_ = true;
    }
    cv_.notify_all();
    thread_.join();
  }

 private:
  std::mutex mu_;
  std::condition_variable cv_;
  bool done_ = false;
  std::thread thread_;
};

RunSummary run_pipeline(const PipelineSpec& spec, const RunOptions& options) {
  const auto start = Clock::now();
  std::atomic<bool> stop{options.stop && options.stop->load()};
  Failure failure(stop);
  StopRelay relay(options.stop, stop);

  // Everything is made before the graph exists, so that errors here cost nothing.
  SourceContext sctx;
  sctx.pipeline = spec.name;
  sctx.base_dir = spec.base_dir;
  sctx.n_min = spec.n_min;
  sctx.chunk_rows = spec.chunk_rows;
  sctx.chunk_samples = spec.chunk_samples;
  sctx.stop = &stop;
  std::vector<std::unique_ptr<Source>> sources;
  for (const StageConfig& c : spec.sources) {
    try {
      sources.push_back(c.type->make_source(c.values, sctx));
    } catch (const Interrupted&) {
      throw;  // stopped before a row was read: not a fault of the source
    } catch (const Error& e) {
      throw Error(c.where.empty() ? std::string(e.what()) : c.where + ": " + e.what());
    }
  }
  RunInfo info;
  info.pipeline = spec.name;
  info.n_min = spec.n_min;
  for (const StageConfig& c : spec.stages) info.stages.push_back(c.type->name);
  for (const PluginInfo& p : spec.plugins) info.plugins.push_back(p.origin());
  std::vector<LaneState> lanes;
  std::set<std::string> names;
  info.lanes_of_source.resize(sources.size());
  for (std::size_t s = 0; s < sources.size(); ++s) {
    info.sources.push_back(sources[s].get());
    const auto& cols = sources[s]->columns();
    for (std::size_t k = 0; k < cols.size(); ++k) {
      LaneState lane;
      lane.info = {sources[s]->device() + "." + cols[k], sources[s]->device(), cols[k], s, k};
      lane.where = sources[s]->where();
      if (!names.insert(lane.info.name).second) {
        throw Error(spec.sources[s].where + ": lane " + lane.info.name +
                    " exists twice: give each source its own device name");
      }
      lane.prior = std::make_unique<PriorWindow>(lane.info.name, spec.n_min);
      for (const StageConfig& c : spec.stages) {
        // A stage from a plugin is named with its plugin, so a failure points at the library.
        std::string name = c.type->name;
        if (c.type->origin != "built-in") name += " (" + c.type->origin + ")";
        std::unique_ptr<LaneStage> stage = c.type->make_lane(c.values);
        if (!stage) throw Error(c.where + ": stage " + name + ": its factory made nothing");
        lane.runners.emplace_back(std::move(name), std::move(stage));
      }
      lane.seconds.assign(spec.stages.size(), 0.0);
      info.lanes_of_source[s].push_back(lanes.size());
      info.lanes.push_back(lane.info);
      lanes.push_back(std::move(lane));
    }
  }
  SinkContext kctx{spec.name, spec.out_dir};
  std::vector<std::unique_ptr<Sink>> sinks;
  auto in_context = [](const StageConfig& c, const std::exception& e) {
    return Error(c.where.empty() ? std::string(e.what()) : c.where + ": " + e.what());
  };
  // Every output of every sink, checked before any is opened: none may be an input, none may
  // be named twice.
  std::map<std::filesystem::path, std::string> claimed;
  // Two spellings of one file (o.csv, ./o.csv, $PWD/o.csv) are one output, also when nothing
  // of it exists yet; a path that cannot be resolved (an input given as /dev/stdin, a link to
  // "pipe:[N]") stands for itself, made absolute.
  const auto identity = [](const std::filesystem::path& p) { return output_identity(p); };
  for (std::size_t s = 0; s < sources.size(); ++s) {
    const std::filesystem::path in = sources[s]->input_path();
    if (!in.empty()) claimed[identity(in)] = "the input of " + sources[s]->device();
  }
  for (const StageConfig& c : spec.sinks) {
    try {
      sinks.push_back(c.type->make_sink(c.values, kctx));
      for (const std::filesystem::path& p : sinks.back()->outputs_for(info)) {
        if (const std::string t = p.string(); !t.empty() && t.back() == '/') {
          throw Error("output " + t + " ends in '/': give a file name");
        }
        const std::filesystem::path key = identity(p);
        const auto [it, fresh] = claimed.emplace(key, "an output of " + c.type->name);
        if (!fresh) throw Error("output " + p.string() + " is also " + it->second);
      }
    } catch (const Error& e) {
      throw in_context(c, e);
    }
  }
  for (std::size_t k = 0; k < sinks.size(); ++k) {
    try {
      sinks[k]->begin(info);
    } catch (const std::exception& e) {
      // Nothing is left of a run that could not start: the sinks' temporaries go with them,
      // then the folders made for them.
      const bool input = dynamic_cast<const Error*>(&e) != nullptr;
      sinks.clear();
      remove_created_folders();
      if (input) throw in_context(spec.sinks[k], e);
      throw;
    }
  }

  relay.end();  // the monitor takes over
  RunSummary summary;
  summary.rows_written.assign(sources.size(), 0);
  std::atomic<std::uint64_t> samples_written{0};

  // The monitor: the outside stop flag, and progress reports.
  std::mutex monitor_mu;
  std::condition_variable monitor_cv;
  bool monitor_done = false;
  bool interrupted = false;
  std::thread monitor([&] {
    std::unique_lock<std::mutex> lock(monitor_mu);
    auto last = Clock::now();
    while (
        !monitor_cv.wait_for(lock, std::chrono::milliseconds(50), [&] { return monitor_done; })) {
      if (options.stop && options.stop->load() && !stop.load()) {
        interrupted = true;
        stop.store(true);
      }
      if (options.progress_callback && Clock::now() - last >= std::chrono::milliseconds(200)) {
        last = Clock::now();
        RunProgress p;
        p.samples = samples_written.load();
        p.lanes = lanes.size();
        double sum = 0;
        bool known = true;
        for (const auto& src : sources) {
          const double f = src->progress();
          known = known && std::isfinite(f);
          sum += f;
        }
        if (known && !sources.empty()) p.fraction = sum / static_cast<double>(sources.size());
        p.seconds = std::chrono::duration<double>(Clock::now() - start).count();
        options.progress_callback(p);
      }
    }
  });

  std::optional<tbb::task_arena> arena;
  if (options.threads > 0) {
    arena.emplace(options.threads);
  } else {
    // The default arena is automatic. Not emplace(task_arena::automatic): emplace binds a
    // reference to that static member, which oneTBB declares but never defines, so the link
    // fails whenever the compiler keeps the reference (it did under the sanitizers).
    arena.emplace();
  }
  arena->execute([&] {
    namespace flow = tbb::flow;
    flow::graph g;
    const std::size_t n_sources = sources.size();
    // For ThreadSanitizer only (core/tsan_sync.hpp): every body runs after the graph's setup
    // and before the end of the run, and runs after its serial node's previous body.
    const char setup = 0, done = 0;
    struct Body {
      Body(const char& setup, const char& done, const void* node) : done_(done), node_(node) {
        tsan::acquire(&setup);
        tsan::acquire(node_);
      }
      ~Body() {
        tsan::release(node_);
        tsan::release(&done_);
      }
      const char& done_;
      const void* node_;
    };
    // A lane's samples in a chunk: released by the node that sent them, and released again
    // for the next when this body ends.
    struct LaneData {
      explicit LaneData(const void* p) : p_(p) { tsan::acquire(p_); }
      ~LaneData() { tsan::release(p_); }
      const void* p_;
    };

    // The writer: complete chunks to the sinks, in order per source.
    struct Pending {
      ChunkPtr chunk;
      std::size_t arrived = 0;
      bool failed = false;
    };
    std::vector<std::map<std::uint64_t, Pending>> pending(n_sources);
    std::vector<std::uint64_t> next_seq(n_sources, 0);
    std::vector<bool> source_stopped(n_sources, false);
    std::vector<std::unique_ptr<flow::limiter_node<ChunkPtr>>> limiters(n_sources);
    std::vector<std::unique_ptr<std::counting_semaphore<1024>>> slots(n_sources);
    std::vector<const LaneModel*> models_view;
    auto release = [&](std::size_t s) {
      if (limiters[s]) {
        limiters[s]->decrementer().try_put(flow::continue_msg());
      } else {
        slots[s]->release();
      }
    };
    auto write_chunk = [&](Chunk& c) {
      const auto& ids = info.lanes_of_source[c.source];
      models_view.assign(ids.size(), nullptr);
      for (std::size_t k = 0; k < ids.size(); ++k) models_view[k] = lanes[ids[k]].model.get();
      for (auto& sink : sinks) sink->write(c, models_view);
      summary.rows_written[c.source] += c.rows();
      samples_written.fetch_add(c.rows() * ids.size());
    };
    const char writer_node = 0;
    flow::function_node<LaneBatch, flow::continue_msg> writer(
        g, flow::serial, [&](const LaneBatch& b) {
          const Body body(setup, done, &writer_node);
          const LaneData lane_data(&b.chunk->lanes[b.k]);
          const std::size_t s = b.chunk->source;
          if (b.model) lanes[b.lane].model = b.model;
          Pending& p = pending[s][b.chunk->seq];
          p.chunk = b.chunk;
          p.failed = p.failed || b.failed;
          ++p.arrived;
          const std::size_t want = info.lanes_of_source[s].size();
          while (!pending[s].empty() && pending[s].begin()->first == next_seq[s] &&
                 pending[s].begin()->second.arrived == want) {
            Pending done = std::move(pending[s].begin()->second);
            pending[s].erase(pending[s].begin());
            ++next_seq[s];
            // From the first failed chunk on nothing more of this source is written, so what
            // was written is a prefix of the rows.
            source_stopped[s] = source_stopped[s] || done.failed;
            if (!source_stopped[s]) {
              try {
                write_chunk(*done.chunk);
              } catch (const Error& e) {
                failure.set(e.what(), false);
                source_stopped[s] = true;
              } catch (const std::exception& e) {
                failure.set(std::string("writing the outputs failed: ") + e.what(), false);
                source_stopped[s] = true;
              }
            }
            release(s);
          }
        });

    // The lanes: a chain of serial nodes per lane, one per stage.
    using StageNode = flow::function_node<LaneBatch, LaneBatch>;
    using LaneOrder = flow::sequencer_node<LaneBatch>;
    const auto batch_seq = [](const LaneBatch& b) -> std::size_t { return b.chunk->seq; };
    std::vector<std::vector<std::unique_ptr<StageNode>>> lane_nodes(lanes.size());
    std::vector<std::vector<std::unique_ptr<LaneOrder>>> lane_order(lanes.size());
    for (std::size_t L = 0; L < lanes.size(); ++L) {
      LaneState& lane = lanes[L];
      for (std::size_t i = 0; i < lane.runners.size(); ++i) {
        lane_order[L].push_back(std::make_unique<LaneOrder>(g, batch_seq));
        lane_nodes[L].push_back(std::make_unique<StageNode>(g, flow::serial, [&, i](LaneBatch b) {
          const Body body(setup, done, &lane.runners[i]);
          const LaneData lane_data(&b.chunk->lanes[b.k]);
          if (b.failed || lane.failed->load()) {
            b.failed = true;
            return b;
          }
          const auto t0 = Clock::now();
          try {
            lane.runners[i].run(b.chunk->lanes[b.k], b.chunk->first_row, b.model.get());
          } catch (const Interrupted&) {
            b.failed = true;  // the run was asked to stop: not a failure of the lane
          } catch (const Error& e) {
            failure.set(lane_message(lane, *b.chunk, e), true);
            b.failed = true;
          } catch (const std::exception& e) {
            failure.set(lane.where + ": lane " + lane.info.name + ": stage " +
                            lane.runners[i].name() + ": " + e.what() + in_chunk(*b.chunk),
                        false);
            b.failed = true;
          } catch (...) {
            failure.set(lane.where + ": lane " + lane.info.name + ": stage " +
                            lane.runners[i].name() +
                            ": threw something that is not a std::exception" + in_chunk(*b.chunk),
                        false);
            b.failed = true;
          }
          if (b.failed) lane.failed->store(true);
          lane.seconds[i] += std::chrono::duration<double>(Clock::now() - t0).count();
          return b;
        }));
        flow::make_edge(*lane_order[L][i], *lane_nodes[L][i]);
        if (i > 0) flow::make_edge(*lane_nodes[L][i - 1], *lane_order[L][i]);
      }
      if (!lane_nodes[L].empty()) flow::make_edge(*lane_nodes[L].back(), writer);
    }

    // The split of each source: prior windows, then one batch per lane.
    using SplitNode = flow::function_node<ChunkPtr, flow::continue_msg>;
    using ChunkOrder = flow::sequencer_node<ChunkPtr>;
    std::vector<std::unique_ptr<SplitNode>> splits;
    std::vector<std::unique_ptr<ChunkOrder>> split_order;
    for (std::size_t s = 0; s < n_sources; ++s) {
      split_order.push_back(
          std::make_unique<ChunkOrder>(g, [](const ChunkPtr& c) -> std::size_t { return c->seq; }));
      splits.push_back(std::make_unique<SplitNode>(g, flow::serial, [&, s](const ChunkPtr& c) {
        const Body body(setup, done, &info.lanes_of_source[s]);
        tsan::acquire(c.get());  // from the source that read it
        for (const std::size_t L : info.lanes_of_source[s]) {
          LaneState& lane = lanes[L];
          LaneBatch b(LaneBatchData{c, L, lane.info.index, nullptr, false});
          if (lane.failed->load()) {
            b.failed = true;
          } else {
            try {
              b.model = lane.prior->mark(c->lanes[b.k], c->first_row);
              // A long fit stops for the user's signal only: a failure elsewhere (a bad row
              // read after this chunk, another lane) stops the reading, and the rows already
              // read are still computed and written.
              if (b.model) b.model->stop = options.stop;
            } catch (const Error& e) {
              failure.set(lane_message(lane, *c, e), true);
              b.failed = true;
              lane.failed->store(true);
            }
          }
          tsan::release(&c->lanes[b.k]);
          if (lane_nodes[L].empty()) {
            writer.try_put(b);
          } else {
            lane_order[L].front()->try_put(b);
          }
        }
      }));
      flow::make_edge(*split_order[s], *splits[s]);
    }

    // The sources.
    std::vector<std::unique_ptr<flow::input_node<ChunkPtr>>> inputs(n_sources);
    std::vector<std::thread> devices;
    auto read_chunk = [&](std::size_t s, std::uint64_t seq, std::uint64_t first) -> ChunkPtr {
      auto c = std::make_shared<Chunk>();
      c->source = s;
      c->seq = seq;
      c->first_row = first;
      try {
        if (stop.load() || !sources[s]->next(*c)) return nullptr;
      } catch (const Error& e) {
        failure.set(e.what(), true);
        return nullptr;
      } catch (const std::exception& e) {
        failure.set(sources[s]->where() + ": " + e.what(), false);
        return nullptr;
      }
      return c;
    };
    std::vector<std::uint64_t> seqs(n_sources, 0), rows(n_sources, 0);
    for (std::size_t s = 0; s < n_sources; ++s) {
      if (sources[s]->live()) {
        slots[s] = std::make_unique<std::counting_semaphore<1024>>(
            static_cast<std::ptrdiff_t>(spec.in_flight));
        continue;
      }
      inputs[s] = std::make_unique<flow::input_node<ChunkPtr>>(
          g, [&, s](tbb::flow_control& fc) -> ChunkPtr {
            const Body body(setup, done, &seqs[s]);
            ChunkPtr c = read_chunk(s, seqs[s], rows[s]);
            if (!c) {
              fc.stop();
              return nullptr;
            }
            tsan::release(c.get());
            ++seqs[s];
            rows[s] += c->rows();
            return c;
          });
      limiters[s] = std::make_unique<flow::limiter_node<ChunkPtr>>(g, spec.in_flight);
      flow::make_edge(*inputs[s], *limiters[s]);
      flow::make_edge(*limiters[s], *split_order[s]);
    }
    tsan::release(&setup);
    for (std::size_t s = 0; s < n_sources; ++s) {
      if (inputs[s]) inputs[s]->activate();
    }
    for (std::size_t s = 0; s < n_sources; ++s) {
      if (!sources[s]->live()) continue;
      g.reserve_wait();
      devices.emplace_back([&, s] {
        while (true) {
          // A slot in the graph, waiting in short steps so a stop is seen.
          while (!slots[s]->try_acquire_for(std::chrono::milliseconds(50))) {
            if (stop.load()) break;
          }
          if (stop.load()) break;
          ChunkPtr c = read_chunk(s, seqs[s], rows[s]);
          if (!c) {
            slots[s]->release();
            break;
          }
          ++seqs[s];
          rows[s] += c->rows();
          tsan::release(c.get());
          split_order[s]->try_put(c);
        }
        g.release_wait();
      });
    }
    g.wait_for_all();
    for (std::thread& t : devices) t.join();
    g.wait_for_all();
    tsan::acquire(&done);
    summary.rows_read = rows;
  });

  {
    std::lock_guard<std::mutex> lock(monitor_mu);
    monitor_done = true;
  }
  monitor_cv.notify_all();
  monitor.join();
  if (options.stop && options.stop->load() && !failure.failed()) interrupted = true;

  if (failure.failed()) {
    summary.status = RunSummary::Status::failed;
    summary.error = failure.message();
    summary.input_error = failure.input_error();
  } else if (interrupted) {
    summary.status = RunSummary::Status::interrupted;
  }
  for (const auto& src : sources) summary.faults.push_back(src->faults());
  for (LaneState& lane : lanes) {
    summary.lanes.push_back(lane.info.name);
    summary.models.push_back(lane.model);
    double t = 0;
    for (double s : lane.seconds) t += s;
    summary.lane_seconds.push_back(t);
  }
  summary.seconds = std::chrono::duration<double>(Clock::now() - start).count();
  // A run that ended with no lane past its prior window compensated nothing: it failed, so
  // that no sink commits an output that looks like a result (the csv would be the input
  // copied, the report would say "complete").
  const bool fitted = std::any_of(lanes.begin(), lanes.end(),
                                  [](const LaneState& l) { return l.model != nullptr; });
  if (summary.status == RunSummary::Status::complete && !lanes.empty() && !fitted) {
    summary.status = RunSummary::Status::failed;
    summary.input_error = true;
    summary.prior_incomplete = true;
    std::string counts;
    for (std::size_t s = 0; s < sources.size(); ++s) {
      counts += (s ? ", " : "") + sources[s]->where() + ": " +
                std::to_string(summary.rows_read[s]) + " rows";
    }
    summary.error = "no lane completed its prior window of " + std::to_string(spec.n_min) +
                    " samples (" + counts + "): nothing was compensated";
  }
  for (auto& sink : sinks) {
    try {
      sink->finish(summary);
    } catch (const std::exception& e) {
      if (summary.status != RunSummary::Status::failed) {
        summary.status = RunSummary::Status::failed;
        summary.error = e.what();
        summary.input_error = false;
      }
    }
  }
  // The folders made for the outputs go again with a run that wrote none (only when empty).
  if (summary.status == RunSummary::Status::failed) {
    remove_created_folders();
  } else {
    keep_created_folders();
  }
  for (auto& sink : sinks) {
    for (std::string& o : sink->outputs()) summary.outputs.push_back(std::move(o));
    if (std::string t = sink->summary(); !t.empty()) summary.texts.push_back(std::move(t));
  }
  // The stages die with this function; their filters must not be reached through the models.
  for (LaneState& lane : lanes) {
    if (lane.model) {
      lane.model->akf = nullptr;
      lane.model->ar1 = nullptr;
    }
  }
  return summary;
}

}  // namespace driftflow
