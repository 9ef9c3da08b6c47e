#include "engine/run_state.hpp"

#include <algorithm>
#include <condition_variable>
#include <filesystem>
#include <map>
#include <set>
#include <thread>

#include "engine/builtin.hpp"
#include "engine/output_file.hpp"
#include "engine/saved_model.hpp"

namespace driftflow::graph {

void Failure::set(std::string message, bool input_error, ErrorKind kind,
                  std::optional<std::uint64_t> sample) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (!message_.empty()) return;
    message_ = std::move(message);
    input_error_ = input_error;
    kind_ = kind;
    sample_ = sample;
  }
  stop_.store(true);
}

std::optional<std::uint64_t> Failure::sample() const {
  std::lock_guard<std::mutex> lock(mu_);
  return sample_;
}

bool Failure::failed() const {
  std::lock_guard<std::mutex> lock(mu_);
  return !message_.empty();
}

std::string Failure::message() const {
  std::lock_guard<std::mutex> lock(mu_);
  return message_;
}

bool Failure::input_error() const {
  std::lock_guard<std::mutex> lock(mu_);
  return input_error_;
}

ErrorKind Failure::kind() const {
  std::lock_guard<std::mutex> lock(mu_);
  return kind_;
}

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

std::string in_chunk(const Chunk& c) {
  return " (in samples " + std::to_string(c.first_row) + " to " +
         std::to_string(c.first_row + c.rows() - 1) + ")";
}

namespace {

// Copies the caller's stop flag into the run's while the sources are made, before the monitor
// exists: opening a FIFO that waits for its writer, or a header that has not come yet, must
// see a Ctrl-C at once.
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
  ~StopRelay() {
    if (!thread_.joinable()) return;
    {
      std::lock_guard<std::mutex> lock(mu_);
      done_ = true;
    }
    cv_.notify_all();
    thread_.join();
  }
  StopRelay(const StopRelay&) = delete;
  StopRelay& operator=(const StopRelay&) = delete;

 private:
  std::mutex mu_;
  std::condition_variable cv_;
  bool done_ = false;
  std::thread thread_;
};

// An absolute path (output_identity) as the user would rather read it: from the current folder.
std::string shown(const std::filesystem::path& p) {
  std::error_code ec;
  const std::filesystem::path r = std::filesystem::proximate(p, ec);
  return ec ? p.string() : r.string();
}

// A stage that could not be made: its place in the pipeline added to the message.
[[noreturn]] void throw_in_context(const StageConfig& c, const Error& e) {
  throw_like(e, c.where.empty() ? std::string(e.what()) : c.where + ": " + e.what());
}

}  // namespace

RunState::RunState(const PipelineSpec& spec_, const RunOptions& options_)
    : spec(spec_), options(options_), stop(options_.stop && options_.stop->load()) {
  const StopRelay relay(options.stop, stop);  // until the monitor takes over
  make_sources();
  make_lanes();
  make_sinks();
  summary.rows_written.assign(sources.size(), 0);
}

void RunState::make_sources() {
  SourceContext context;
  context.pipeline = spec.name;
  context.base_dir = spec.base_dir;
  context.n_min = spec.n_min;
  context.chunk_rows = spec.chunk_rows;
  context.chunk_samples = spec.chunk_samples;
  context.stop = &stop;
  for (const StageConfig& c : spec.sources) {
    try {
      std::unique_ptr<Source> made = c.type->make_source(c.values, context);
      // A source that stands for several devices (the mqtt source's topics) gives them in its
      // place, each a source of the run.
      if (auto* set = dynamic_cast<builtin::SourceSet*>(made.get())) {
        for (std::unique_ptr<Source>& d : set->take_devices()) {
          sources.push_back(std::move(d));
          source_where.push_back(c.where);
        }
        continue;
      }
      sources.push_back(std::move(made));
      source_where.push_back(c.where);
    } catch (const Interrupted&) {
      throw;  // stopped before a row was read: not a fault of the source
    } catch (const Error& e) {
      throw_in_context(c, e);
    }
  }
}

// The lane branch the sinks ask for (StageType::lane_branch): at most one stage type, found in
// the pipeline's registry or the built-in one.
std::optional<RunState::Branch> RunState::lane_branch() const {
  std::optional<Branch> out;
  const Registry& registry = spec.registry ? *spec.registry : builtin_stages();
  for (const StageConfig& c : spec.sinks) {
    const std::string name = c.type->lane_branch ? c.type->lane_branch(c.values) : "";
    if (name.empty()) continue;
    const StageType* t = registry.find(StageKind::lane, name);
    if (!t || !t->make_lane) {
      throw Error(c.where + ": sink " + c.type->name + " asks for lane stage " + name +
                  " as a branch, which is not a known lane stage");
    }
    if (out && out->type != t) {
      throw Error(c.where + ": sink " + c.type->name + " asks for lane branch " + name + ", " +
                  out->where + " for " + out->type->name + ": a run has one branch at most");
    }
    out = Branch{t, c.where};
  }
  return out;
}

void RunState::make_lanes() {
  info.pipeline = spec.name;
  info.n_min = spec.n_min;
  info.stop = &stop;
  for (const StageConfig& c : spec.stages) info.stages.push_back(c.type->name);
  for (const PluginInfo& p : spec.plugins) info.plugins.push_back(p.origin());
  const std::optional<Branch> branch = lane_branch();
  model_options_text = model_options(spec.stages, spec.n_min);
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
        // One column twice in a source is the column's fault, not the device name's.
        if (std::count(cols.begin(), cols.begin() + static_cast<std::ptrdiff_t>(k), cols[k]) > 0)
          throw ArgumentError((source_where[s].empty() ? "" : source_where[s] + ": ") + "column " +
                              cols[k] + " is read twice: name it once");
        throw ArgumentError(source_where[s] + ": lane " + lane.info.name +
                            " exists twice: give each source its own device name");
      }
      lane.prior = std::make_unique<PriorWindow>(lane.info.name, spec.n_min);
      if (branch) {
        std::unique_ptr<LaneStage> stage =
            branch->type->make_lane(ParamValues(branch->type->params));
        if (!stage)
          throw Error(branch->where + ": lane branch " + branch->type->name +
                      ": its factory made nothing");
        lane.runners.push_back(
            StageRunner::branch(branch->type->name + " (branch)", std::move(stage)));
      }
      for (const StageConfig& c : spec.stages) {
        // A stage from a plugin is named with its plugin, so a failure points at the library.
        std::string name = c.type->name;
        if (c.type->origin != "built-in") name += " (" + c.type->origin + ")";
        std::unique_ptr<LaneStage> stage = c.type->make_lane(c.values);
        if (!stage) throw Error(c.where + ": stage " + name + ": its factory made nothing");
        lane.runners.emplace_back(std::move(name), std::move(stage));
      }
      if (!spec.model_save.empty()) lane.prior->keep_raw();
      if (!spec.model_load.empty()) load_model_of(lane);
      lane.seconds.assign(lane.runners.size(), 0.0);
      info.lanes_of_source[s].push_back(lanes.size());
      info.lanes.push_back(lane.info);
      lanes.push_back(std::move(lane));
    }
  }
}

// The lane's saved model: its stages fitted on the saved window before the graph exists, so
// that its first sample is compensated (engine/saved_model.hpp).
void RunState::load_model_of(LaneState& lane) {
  const std::filesystem::path file = model_file(spec.model_load, lane.info.name);
  const SavedModel saved = load_model(file, lane.info.name, model_options_text);
  lane.model = fit_saved(*lane.prior, lane.runners, saved.prior);
  lane.model->stop = options.stop;
  check_refit(saved, *lane.model, file);
}

void RunState::make_sinks() {
  const SinkContext context{spec.name, spec.out_dir};
  // The saved models' folder, before any work: found at the first model, after the prior
  // window, a file there once failed the run with its outputs already replaced.
  if (std::error_code ec; !spec.model_save.empty() &&
                          std::filesystem::exists(spec.model_save, ec) &&
                          !std::filesystem::is_directory(spec.model_save, ec)) {
    throw Error("model save: " + spec.model_save.string() +
                " is not a folder (the saved models go into one, a file per lane)");
  }
  // Every output of every sink, checked before any is opened: none may be an input, none may
  // be named twice. Two spellings of one file (o.csv, ./o.csv, $PWD/o.csv) are one output, also
  // when nothing of it exists yet; a path that cannot be resolved (an input given as
  // /dev/stdin, a link to "pipe:[N]") stands for itself, made absolute (output_identity).
  std::map<std::filesystem::path, std::string> claimed;
  for (const auto& source : sources) {
    const std::filesystem::path in = source->input_path();
    if (!in.empty()) claimed[output_identity(in)] = "the input of " + source->device();
  }
  for (const StageConfig& c : spec.sinks) {
    try {
      sinks.push_back(c.type->make_sink(c.values, context));
      for (const std::filesystem::path& p : sinks.back()->outputs_for(info)) {
        if (const std::string t = p.string(); !t.empty() && t.back() == '/') {
          throw Error("output " + t + " ends in '/': give a file name");
        }
        if (std::error_code ec; std::filesystem::is_directory(p, ec))
          throw Error("output " + p.string() + " is a folder: give a file name");
        const std::filesystem::path id = output_identity(p);
        const auto [it, fresh] = claimed.emplace(id, "an output of " + c.type->name);
        if (!fresh) throw Error("output " + p.string() + " is also " + it->second);
        // Nor a file where another output needs a folder: a report folder named as a CSV.
        for (std::filesystem::path up = id.parent_path(); up != up.parent_path();
             up = up.parent_path()) {
          if (const auto a = claimed.find(up); a != claimed.end()) {
            throw Error("output " + p.string() + " lies in " + shown(up) + ", which is " +
                        a->second);
          }
        }
        // (Paths order element by element, so what lies in id follows it at once.)
        if (const auto next = std::next(it); next != claimed.end()) {
          const auto& below = next->first;
          if (std::mismatch(id.begin(), id.end(), below.begin(), below.end()).first == id.end())
            throw Error("output " + p.string() + " would be the folder of " + shown(below) +
                        ", which is " + next->second);
        }
      }
    } catch (const Error& e) {
      throw_in_context(c, e);
    }
  }
  for (std::size_t k = 0; k < sinks.size(); ++k) {
    try {
      sinks[k]->begin(info);
    } catch (const std::exception& e) {
      // Nothing is left of a run that could not start: the sinks begun finish a run that
      // failed with nothing compensated, so that a file a live source's csv sink writes in
      // place goes too (a header-only file was once left when a later sink's broker was
      // away); the others' temporaries go with them, then the folders made for them.
      const auto* input = dynamic_cast<const Error*>(&e);
      RunSummary none;
      none.status = RunSummary::Status::failed;
      none.prior_incomplete = true;
      none.error = e.what();
      for (std::size_t j = 0; j < k; ++j) {
        try {
          sinks[j]->finish(none);
        } catch (const std::exception&) {
          // the first failure is the one to report
        }
      }
      sinks.clear();
      remove_created_folders();
      if (input) throw_in_context(spec.sinks[k], *input);
      throw;
    }
  }
}

RunSummary RunState::finish() {
  if (options.stop && options.stop->load() && !failure.failed()) interrupted = true;
  if (failure.failed()) {
    summary.status = RunSummary::Status::failed;
    summary.error = failure.message();
    summary.input_error = failure.input_error();
    summary.error_kind = failure.kind();
    summary.error_sample = failure.sample();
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
  // copied, the report would say "complete"). Past it means a sample output after the window:
  // a lane whose input ends at its n_min-th sample has a model and no result. An interrupted
  // run that compensated nothing commits nothing either (earlier outputs of those names stay).
  for (const LaneState& lane : lanes) summary.compensated.push_back(lane.compensated);
  const bool compensated =
      std::any_of(lanes.begin(), lanes.end(), [](const LaneState& l) { return l.compensated; });
  if (summary.status == RunSummary::Status::interrupted && !lanes.empty() && !compensated)
    summary.prior_incomplete = true;
  if (summary.status == RunSummary::Status::complete && !lanes.empty() && !compensated) {
    summary.status = RunSummary::Status::failed;
    summary.input_error = true;
    summary.prior_incomplete = true;
    std::string counts;
    for (std::size_t s = 0; s < sources.size(); ++s) {
      counts += (s ? ", " : "") + sources[s]->where() + ": " +
                std::to_string(summary.rows_read[s]) + " rows";
      // What it turned away, so that a source of rows that all failed to parse (a field too
      // many, a line end the device uses) does not read as one that was silent.
      const SourceFaults& f = summary.faults[s];
      std::uint64_t bad = 0;
      for (const LaneFaults& l : f.lanes) bad = std::max(bad, l.bad_rows);
      if (f.garbage_lines > 0)
        counts += ", " + std::to_string(f.garbage_lines) + " lines that did not parse";
      if (bad > 0) counts += ", " + std::to_string(bad) + " bad rows";
    }
    summary.error = "no lane got past its prior window of " + std::to_string(spec.n_min) +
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
        summary.error_kind = error_kind(e);
      }
    }
  }
  // The folders made for the outputs go again with a run that wrote none (only when empty).
  if (summary.status == RunSummary::Status::failed) {
    remove_created_folders();
  } else {
    keep_created_folders();
  }
  for (const std::string& m : saved_models) summary.outputs.push_back(m);
  for (auto& sink : sinks) {
    for (std::string& o : sink->outputs()) summary.outputs.push_back(std::move(o));
    if (std::string t = sink->summary(); !t.empty()) summary.texts.push_back(std::move(t));
    if (const auto* r = dynamic_cast<const builtin::JsonReport*>(sink.get());
        r && summary.report_json.empty()) {
      summary.report_json = r->report_json();
    }
  }
  // The stages die with this state; their filters must not be reached through the models.
  for (LaneState& lane : lanes) {
    if (lane.model) lane.model->drop_lent();
  }
  return summary;
}

}  // namespace driftflow::graph
