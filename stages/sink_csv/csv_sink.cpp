// The csv sink: one output file per source, every input row with its columns unchanged and a
// <column>_comp column per lane.
#include "sink_csv/csv_sink.hpp"

#include <algorithm>
#include <filesystem>
#include <memory>
#include <optional>
#include <stdexcept>

#include <driftflow/error.hpp>
#include <driftflow/pipeline.hpp>

#include "engine/builtin.hpp"
#include "engine/output_file.hpp"
#include "engine/text.hpp"
#include "source_file/csv.hpp"

namespace driftflow {

namespace {

std::string expand(const std::string& s, const std::string& pipeline, const std::string& device) {
  return expand_path_part(expand_path_part(s, "pipeline", pipeline), "device", device);
}

class CsvSink final : public Sink {
 public:
  CsvSink(const ParamValues& v, const SinkContext& ctx)
      : pattern_(v.text(csv_params::path)), ctx_(ctx) {}

  std::vector<std::filesystem::path> outputs_for(const RunInfo& run) const override {
    std::vector<std::filesystem::path> out;
    for (const Source* src : run.sources) out.push_back(path_of(run, *src));
    return out;
  }

  void begin(const RunInfo& run) override {
    files_.resize(run.sources.size());
    for (std::size_t s = 0; s < run.sources.size(); ++s) {
      const Source& src = *run.sources[s];
      const std::filesystem::path p = path_of(run, src);
      for (const std::string& c : src.columns()) {
        // The output column must not clash with an input column of the same name.
        for (const std::string& h : split_header(src)) {
          if (h == c + "_comp") {
            throw Error(src.where() + ":1: the input already has a column '" + h +
                        "', the name of the output column for '" + c + "'");
          }
        }
      }
      make_parent_dirs(p.string());
      File& f = files_[s];
      f.path = p;
      f.delimiter = src.delimiter();
      f.scale = src.scale();
      // A device's output is followed while it runs: written under its name as it comes.
      f.out = std::make_unique<AtomicFile>(p.string(), src.live());
      std::string header = src.header_text();
      for (const std::string& c : src.columns()) {
        header += f.delimiter;
        header += csv::quote(c + "_comp", f.delimiter);
      }
      f.out->write(header + "\n");
    }
  }

  void write(const Chunk& chunk, std::span<const LaneModel* const> models) override {
    File& f = files_[chunk.source];
    std::string& buf = f.buffer;
    buf.clear();
    for (std::size_t i = 0; i < chunk.rows(); ++i) {
      buf += chunk.lines[i];
      for (std::size_t k = 0; k < chunk.lanes.size(); ++k) {
        buf += f.delimiter;
        const Sample& s = chunk.lanes[k][i];
        if (!(s.flags & Sample::skipped)) {
          // In the input's unit, beside its column. Multiplying back is exact to 15
          // significant digits (x / 131 * 131 may miss x by an ulp), and so it is written.
          const double v = output_of(s, models[k]);
          if (f.scale == 1.0) {
            csv::append_number(buf, v);
          } else {
            csv::append_number(buf, v * f.scale, 15);
          }
        }
        if (compensated(s)) f.compensated = true;
      }
      buf += '\n';
    }
    try {
      f.out->write(buf);
    } catch (...) {
      f.broken = true;
      throw;
    }
  }

  std::vector<std::string> outputs() const override {
    std::vector<std::string> out;
    for (const File& f : files_) {
      if (f.committed) out.push_back(f.path.string());
    }
    return out;
  }

  void finish(const RunSummary& summary) override {
    // What was written is a complete prefix of the rows, also after a failure or an interrupt:
    // it goes under its name. A file whose writing failed does not, nor one of a failed run
    // that compensated nothing (a fault in the prior window), nor one of a run interrupted before
    // it compensated anything: it would hold no result. Every
    // file is completed before an error is passed on, so one bad output costs no other.
    std::string error;
    for (File& f : files_) {
      if (!f.out) continue;
      try {
        if (f.broken) {
          f.out->abandon();
        } else if ((summary.status == RunSummary::Status::failed || summary.prior_incomplete) &&
                   !f.compensated) {
          f.out->discard();
        } else {
          f.out->commit();
          f.committed = true;
        }
      } catch (const std::exception& e) {
        if (error.empty()) error = e.what();
      }
    }
    if (!error.empty()) throw std::runtime_error(error);
  }

 private:
  struct File {
    std::filesystem::path path;
    char delimiter = ',';
    double scale = 1;  // the source's: <column>_comp is written in the input's unit
    std::unique_ptr<AtomicFile> out;
    std::string buffer;
    bool broken = false, committed = false;
    bool compensated = false;  // a row after the prior window was written
  };

  static std::vector<std::string> split_header(const Source& src) {
    csv::Row row;
    row.text = src.header_text();
    std::string error;
    std::vector<std::string> out;
    if (csv::split(row, error, src.delimiter())) {
      for (const csv::Field& f : row.fields) out.emplace_back(f.text);
    }
    return out;
  }
  std::filesystem::path path_of(const RunInfo& run, const Source& src) const {
    std::filesystem::path p(expand(pattern_, run.pipeline, src.device()));
    if (p.is_relative() && !ctx_.base_dir.empty()) p = ctx_.base_dir / p;
    return p;
  }

  std::string pattern_;
  SinkContext ctx_;
  std::vector<File> files_;
};

}  // namespace

void builtin::register_sink_csv(Registry& r) {
  StageType t;
  t.name = "csv";
  t.kind = StageKind::sink;
  t.summary =
      "one CSV per source: every input row unchanged, plus <column>_comp per lane in the input's "
      "unit (the source's scale multiplied back)";
  t.details =
      "The output holds every input row in order with all its columns as read, then one column "
      "<column>_comp per lane, in the column's own unit (the lane's values multiplied back by the "
      "source's scale, to 15 significant digits when the scale is not 1): the raw value inside "
      "the prior window, the compensated value after it, nan for a missing sample, empty for a "
      "skipped one. The report's figures are in the lanes' unit (the input divided by scale). It "
      "is written under a temporary name and renamed when the run ends, "
      "with every row written so far also after a failure or Ctrl-C; a device's output is "
      "written under its name as it comes.";
  t.params.assign(std::begin(csv_params::all), std::end(csv_params::all));
  t.make_sink = [](const ParamValues& v, const SinkContext& ctx) -> std::unique_ptr<Sink> {
    return std::make_unique<CsvSink>(v, ctx);
  };
  r.add(std::move(t));
}

}  // namespace driftflow
