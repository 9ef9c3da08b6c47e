// The package's functions over whole series and pipelines: filter(), estimate(), allan(), run()
// and stages(). Each does what the command of the same name does, through the same library
// code, so that the figures are the same and keyed the same; the Python wrappers in
// driftflow/__init__.py turn the JSON texts returned here into dicts.
#include <chrono>
#include <future>
#include <optional>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <set>

#include <driftflow/allan.hpp>
#include <driftflow/compensator.hpp>
#include <driftflow/neighbour_model.hpp>
#include <driftflow/pipeline.hpp>
#include <driftflow/plugin.hpp>
#include <driftflow/registry.hpp>

#include "analysis/allan_output.hpp"
#include "analysis/prior_estimate.hpp"
#include "array_io.hpp"
#include "engine/stage_docs.hpp"
#include "engine/text.hpp"
#include "py_errors.hpp"
#include "py_modules.hpp"
#include "py_options.hpp"
#include "report/report_merge.hpp"
#include "report/report_params.hpp"

namespace py = pybind11;

namespace driftflow::python {

namespace {

using Array2D = py::array_t<double, py::array::forcecast>;

// The array as rows x columns, read in place whatever its strides.
ArrayView view_of(const Array2D& a, const char* what) {
  if (a.ndim() != 2) {
    raise_argument(std::string(what) + ": expected a 1-D or 2-D array, got " +
                   std::to_string(a.ndim()) + " dimensions");
  }
  ArrayView v;
  v.data = a.data();
  v.rows = static_cast<std::size_t>(a.shape(0));
  v.columns = static_cast<std::size_t>(a.shape(1));
  v.row_stride = a.strides(0) / static_cast<py::ssize_t>(sizeof(double));
  v.column_stride = a.strides(1) / static_cast<py::ssize_t>(sizeof(double));
  return v;
}

// An ArgumentError for the first keyword left, with the nearest of `specs`.
void refuse_unknown(const py::dict& kwargs, std::span<const ParamSpec* const> specs,
                    const char* function) {
  for (const auto& [key, value] : kwargs) {
    const std::string name = py::str(key).cast<std::string>();
    std::string nearest;
    std::size_t best = std::string::npos;
    for (const ParamSpec* p : specs) {
      const std::size_t d = edit_distance(name, p->name);
      if (d < best) best = d, nearest = p->name;
    }
    raise_argument(std::string(function) + ": unknown option '" + name + "'; the nearest is " +
                   nearest);
  }
}

// Runs the pipeline with the GIL released, on a thread of its own, while this thread watches
// for Ctrl-C: a KeyboardInterrupt stops the run cleanly (what was computed is written) and is
// raised when it is over, as the tool stops on SIGINT.
RunSummary run_watched(const PipelineSpec& spec, RunOptions options) {
  std::atomic<bool> stop{false};
  options.stop = &stop;
  std::optional<py::error_already_set> signal;
  std::future<RunSummary> done;
  {
    py::gil_scoped_release release;
    done = std::async(std::launch::async, [&] { return run_pipeline(spec, options); });
    while (done.wait_for(std::chrono::milliseconds(100)) != std::future_status::ready) {
      py::gil_scoped_acquire acquire;
      if (!signal && PyErr_CheckSignals() != 0) {
        signal.emplace();  // takes the pending exception
        stop.store(true);
      }
    }
  }
  RunSummary summary = done.get();
  if (signal) {
    signal->restore();
    throw py::error_already_set();
  }
  return summary;
}

py::object report_or_none(const RunSummary& r) {
  if (r.report_json.empty()) return py::none();
  return py::module_::import("json").attr("loads")(r.report_json);
}

// filter(): the pipeline of `driftflow filter` with the array for the file.
py::tuple filter_core(const Array2D& values, const std::vector<std::string>& columns,
                      const std::optional<py::array_t<double, py::array::forcecast>>& time,
                      const std::string& device, const std::string& plot, py::dict kwargs) {
  ArrayInput in;
  in.values = view_of(values, "filter");
  in.device = device;
  in.columns = columns;
  if (in.columns.size() != in.values.columns) {
    raise_argument("filter: " + std::to_string(in.values.columns) + " columns and " +
                   std::to_string(in.columns.size()) + " names");
  }
  if (time) {
    if (time->ndim() != 1 || static_cast<std::size_t>(time->shape(0)) != in.values.rows) {
      raise_argument("filter: time must be a 1-D array of " + std::to_string(in.values.rows) +
                     " stamps, one per row");
    }
    in.time = time->data();
    in.time_stride = time->strides(0) / static_cast<py::ssize_t>(sizeof(double));
  }
  const StageType source_type = array_source_type(in);
  StageConfig source;
  source.type = &source_type;
  source.values = ParamValues(source_type.params);
  take_params(kwargs, source_type.params, source.values);
  const ParamSpec* run_specs[] = {&run_params::threads};
  ParamValues run_values(run_specs);
  take_params(kwargs, run_specs, run_values);
  const CompensatorOptions options = compensator_options(kwargs);

  py::array_t<double> out(
      {static_cast<py::ssize_t>(in.values.rows), static_cast<py::ssize_t>(in.values.columns)});
  const StageType sink_type = array_sink_type(out.mutable_data(), in.values.columns);
  PipelineSpec spec;
  spec.name = "filter";
  spec.n_min = static_cast<std::uint64_t>(options.n_min);
  spec.sources.push_back(std::move(source));
  spec.stages = compensator_stages(options);
  StageConfig sink;
  sink.type = &sink_type;
  spec.sinks.push_back(std::move(sink));
  spec.sinks.push_back(filter_report(options.method, "", plot));
  RunOptions run;
  run.threads = run_values.integer(run_params::threads);
  const RunSummary r = run_watched(spec, run);

  const std::uint64_t rows = r.rows_written.empty() ? 0 : r.rows_written[0];
  if (r.status == RunSummary::Status::failed && r.prior_incomplete) {
    const std::uint64_t read = r.rows_read.empty() ? 0 : r.rows_read[0];
    const auto min_prior = static_cast<std::uint64_t>(compensator_params::n_min.min);
    raise_error(ErrorKind::data,
                read <= min_prior
                    ? "filter: " + std::to_string(read) + " rows; the method needs more than " +
                          std::to_string(min_prior) + " (a prior window of at least " +
                          std::to_string(min_prior) + " rows, and rows to compensate)"
                    : "filter: " + std::to_string(read) + " rows, not more than n_min " +
                          std::to_string(options.n_min) +
                          ": nothing would be compensated; lower n_min below " +
                          std::to_string(read));
  }
  if (r.status == RunSummary::Status::failed) {
    raise_error(r.error_kind, r.error, r.error_sample, report_or_none(r));
  }
  py::object result = out;
  if (rows < in.values.rows) {  // max_rows, or an interrupted run
    result = out[py::slice(0, static_cast<py::ssize_t>(rows), 1)];
  }
  return py::make_tuple(result, r.report_json);
}

// estimate(): the C-C estimate of `driftflow estimate` on the first n_min values.
std::string estimate_core(const py::array_t<double, py::array::c_style | py::array::forcecast>& x,
                          const std::string& name, py::dict kwargs) {
  if (x.ndim() != 1) raise_argument("estimate: expected a 1-D array of one column's samples");
  std::vector<const ParamSpec*> specs = {&compensator_params::n_min, &outlier_clip_params::k_sigma,
                                         &run_params::threads};
  specs.insert(specs.end(), std::begin(cc_params::all), std::end(cc_params::all));
  ParamValues v(specs);
  take_params(kwargs, specs, v);
  refuse_unknown(kwargs, specs, "estimate");
  const int n_min = v.integer(compensator_params::n_min);
  CcOptions cc;
  cc.tau_rule = v.choice_as<TauRule>(cc_params::tau_rule);
  cc.m_rule = v.choice_as<MRule>(cc_params::m_rule);
  cc.m_max = v.integer(cc_params::m_max);
  std::string note;
  cc.t_max = t_max_for(
      n_min,
      v.given(cc_params::t_max) ? std::optional<int>(v.integer(cc_params::t_max)) : std::nullopt,
      Spelling::keywords, note);
  if (!note.empty()) {
    if (PyErr_WarnEx(PyExc_UserWarning, ("driftflow.estimate: " + note).c_str(), 1) != 0)
      throw py::error_already_set();
  }
  const auto n = static_cast<std::size_t>(x.shape(0));
  if (n < static_cast<std::size_t>(n_min)) {
    raise_error(ErrorKind::data, "estimate: " + std::to_string(n) + " samples, fewer than n_min " +
                                     std::to_string(n_min) + "; lower n_min (at least " +
                                     std::to_string(CcEstimate::kMinSamples) + ")");
  }
  std::vector<double> prior(x.data(), x.data() + n_min);
  for (std::size_t i = 0; i < prior.size(); ++i) {
    if (!std::isfinite(prior[i])) {
      raise_error(ErrorKind::data,
                  "estimate: " + name + ": sample " + std::to_string(i) +
                      " is not a finite number; the prior window must be",
                  i);
    }
  }
  PriorEstimate e;
  {
    py::gil_scoped_release release;
    e = estimate_prior(std::move(prior), cc, v.number(outlier_clip_params::k_sigma),
                       v.integer(run_params::threads), "estimate: " + name);
  }
  nlohmann::json j = to_json(e);
  j["column"] = name;
  return j.dump();
}

// allan(): the analysis of `driftflow allan`, each column of the array one series of rates.
std::string allan_core(const Array2D& values, const std::vector<std::string>& columns,
                       double rate_hz, const std::string& taus, double min_clusters, double max_tau,
                       const std::string& unit, double scale) {
  const ArrayView v = view_of(values, "allan");
  if (columns.size() != v.columns) {
    raise_argument("allan: " + std::to_string(v.columns) + " columns and " +
                   std::to_string(columns.size()) + " names");
  }
  if (!(scale > 0) || !std::isfinite(scale)) raise_argument("allan: scale must be positive");
  if (!(rate_hz > 0) || !std::isfinite(rate_hz)) {
    raise_argument("allan: rate_hz must be a positive number of Hz");
  }
  if (max_tau < 0) raise_argument("allan: max_tau must be positive");
  AllanOptions o;
  int per_decade = 10;
  o.spacing = allan_output::tau_spacing(taus, per_decade, "allan: taus");
  o.per_decade = per_decade;
  o.min_clusters = min_clusters;
  o.max_tau_s = max_tau;
  o.rate_hz = rate_hz;
  o.expected_samples = v.rows;
  nlohmann::json j = nlohmann::json::object();
  std::vector<allan_output::Column> out(v.columns);
  {
    py::gil_scoped_release release;
    std::vector<double> rates(v.rows);
    for (std::size_t k = 0; k < v.columns; ++k) {
      for (std::size_t i = 0; i < v.rows; ++i) rates[i] = v.at(i, k) / scale;
      allan_output::Column& c = out[k];
      c.name = columns[k];
      c.unit = allan_output::unit_of(unit, columns[k], scale != 1, c.unit_text);
      AllanAnalysis a(o);
      a.add(rates);
      c.result = a.result();
    }
  }
  if (!out.empty() && out[0].result.tau_s.empty()) {
    raise_error(ErrorKind::data, "allan: " + std::to_string(v.rows) + " samples are too few for " +
                                     std::to_string(static_cast<int>(min_clusters)) +
                                     " clusters of one sample (min_clusters)");
  }
  for (const allan_output::Column& c : out) j[c.name] = allan_output::to_json(c);
  return j.dump();
}

PipelineSpec load(const std::string& pipeline, bool is_text, const std::vector<std::string>& sets,
                  const std::string& out_dir) {
  return is_text ? load_pipeline_text(pipeline, "<yaml>", ".", builtin_stages(), sets, out_dir)
                 : load_pipeline(pipeline, builtin_stages(), sets, out_dir);
}

// run(): `driftflow run` on a YAML file (or YAML text); `source` >= 0 runs that source alone
// (a task of driftflow.dask.run).
py::tuple run_core(const std::string& pipeline, bool is_text, const std::vector<std::string>& sets,
                   const std::string& out_dir, int threads, int source) {
  if (threads < 0 || threads > run_params::threads.max) {
    raise_argument("run: threads = " + std::to_string(threads) + ": " +
                   range_text(run_params::threads) + " expected");
  }
  PipelineSpec spec = load(pipeline, is_text, sets, out_dir);
  if (source >= 0) {
    if (static_cast<std::size_t>(source) >= spec.sources.size()) {
      raise_argument("run: source " + std::to_string(source) + ": the pipeline has " +
                     std::to_string(spec.sources.size()));
    }
    spec.sources = {spec.sources[static_cast<std::size_t>(source)]};
  }
  RunOptions run;
  run.threads = threads;
  const RunSummary r = run_watched(spec, run);
  if (r.status == RunSummary::Status::failed) {
    raise_error(r.error_kind, r.error, r.error_sample, report_or_none(r));
  }
  py::dict summary;
  summary["pipeline"] = spec.name;
  summary["status"] = r.status == RunSummary::Status::complete ? "complete" : "interrupted";
  summary["seconds"] = r.seconds;
  summary["outputs"] = r.outputs;
  summary["rows_written"] = r.rows_written;
  summary["lanes"] = r.lanes;
  return py::make_tuple(summary, r.report_json);
}

// What driftflow.dask.run needs to split a pipeline into one task per source: each source's
// place and device, and the report sink's index, outputs and plot names.
py::dict plan_core(const std::string& pipeline, bool is_text, const std::vector<std::string>& sets,
                   const std::string& out_dir) {
  const PipelineSpec spec = load(pipeline, is_text, sets, out_dir);
  py::list sources;
  std::vector<std::string> devices;
  std::set<std::string> lanes;
  SourceContext context;
  context.pipeline = spec.name;
  context.base_dir = spec.base_dir;
  context.n_min = spec.n_min;
  for (const StageConfig& c : spec.sources) {
    if (c.type->name != "file") {
      raise_argument(c.where + ": a " + c.type->name +
                     " source is a live device: run it where it is attached, with run()");
    }
    // Each file opened for its header, as run() opens it before any task: a file missing or a
    // lane twice fails here, before a task runs (not after every other file was written).
    try {
      const std::unique_ptr<Source> s = c.type->make_source(c.values, context);
      devices.push_back(s->device());
      for (const std::string& col : s->columns()) {
        if (!lanes.insert(s->device() + "." + col).second) {
          throw ArgumentError("lane " + s->device() + "." + col +
                              " exists twice: give each source its own device name");
        }
      }
    } catch (const Error& e) {
      throw_like(e, c.where + ": " + e.what());
    }
    sources.append(py::dict(py::arg("where") = c.where,
                            py::arg("path") = c.values.text(file_params::path),
                            py::arg("device") = devices.back()));
  }
  py::dict plan;
  plan["pipeline"] = spec.name;
  plan["sources"] = sources;
  plan["report"] = py::none();
  for (std::size_t k = 0; k < spec.sinks.size(); ++k) {
    const StageConfig& c = spec.sinks[k];
    if (c.type->name != "report") continue;
    const std::unique_ptr<Sink> sink = c.type->make_sink(c.values, {spec.name, spec.out_dir});
    std::vector<std::string> files;
    for (const auto& f : sink->outputs_for(RunInfo{})) files.push_back(f.string());
    std::vector<std::string> svg;
    const std::string pattern = c.values.text(report_params::svg);
    for (const std::string& d : devices) {
      svg.push_back(
          pattern.empty()
              ? ""
              : std::filesystem::path(expand_path_part(pattern, "device", d)).filename().string());
    }
    const bool json = !c.values.text(report_params::json).empty();
    const bool md = !c.values.text(report_params::markdown).empty();
    // outputs_for() lists report.json, then report.md, each when it is written.
    const std::string json_path = json ? files.at(0) : std::string();
    const std::string md_path = md ? files.at(json ? 1 : 0) : std::string();
    plan["report"] = py::dict(py::arg("sink") = k, py::arg("json") = json_path,
                              py::arg("markdown") = md_path, py::arg("svg") = svg);
    break;
  }
  return plan;
}

py::tuple merge_core(const std::vector<std::string>& parts, const std::vector<std::string>& errors,
                     const std::vector<std::string>& svg, double seconds) {
  const MergedReport m = merge_reports(parts, errors, svg, seconds);
  return py::make_tuple(m.json, m.markdown);
}

std::string stages_core(const std::vector<std::string>& plugins) {
  Registry r = builtin_stages();
  for (const std::string& p : plugins) load_plugin(r, p, ".");
  load_installed_plugins(r);
  return stages_json(r).dump();
}

}  // namespace

void register_functions(py::module_& m) {
  m.def("_filter", &filter_core, py::arg("values"), py::arg("columns"), py::arg("time"),
        py::arg("device"), py::arg("plot"), py::arg("options"));
  m.def("_estimate", &estimate_core, py::arg("values"), py::arg("name"), py::arg("options"));
  m.def("_allan", &allan_core, py::arg("values"), py::arg("columns"), py::arg("rate_hz"),
        py::arg("taus"), py::arg("min_clusters"), py::arg("max_tau"), py::arg("unit"),
        py::arg("scale"));
  m.def("_run", &run_core, py::arg("pipeline"), py::arg("is_text"), py::arg("sets"), py::arg("out"),
        py::arg("threads"), py::arg("source") = -1);
  m.def("_plan", &plan_core, py::arg("pipeline"), py::arg("is_text"), py::arg("sets"),
        py::arg("out"));
  m.def("_merge_reports", &merge_core, py::arg("parts"), py::arg("errors"), py::arg("svg"),
        py::arg("seconds"));
  m.def("_stages", &stages_core, py::arg("plugins"));
  m.def("_scan_kernel", [] { return std::string(scan_kernel()); });
}

}  // namespace driftflow::python
