#include "array_io.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <optional>

#include <driftflow/error.hpp>

#include "engine/builtin.hpp"
#include "engine/time_track.hpp"
#include "source_file/csv.hpp"

namespace driftflow::python {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

class ArraySource final : public Source, public builtin::KnownRows {
 public:
  ArraySource(const ArrayInput& in, const ParamValues& v, const SourceContext& ctx)
      : in_(in),
        ctx_(ctx),
        bad_rows_(in.values.columns, v.choice_as<BadRows>(file_params::bad_rows)),
        guard_(in.values.columns, v.number(max_excursion_param)) {
    const auto max_rows = static_cast<std::uint64_t>(v.number(file_params::max_rows));
    rows_ = max_rows > 0 ? std::min<std::uint64_t>(max_rows, in.values.rows) : in.values.rows;
    faults_.truncated = rows_ < in.values.rows;
    faults_.lanes.resize(in.values.columns);
    if (v.number(file_params::rate) > 0) time_ = TimeTrack(1.0 / v.number(file_params::rate));
  }

  const std::string& device() const override { return in_.device; }
  const std::vector<std::string>& columns() const override { return in_.columns; }
  const std::string& header_text() const override { return header_; }
  std::string where() const override { return in_.device; }
  double progress() const override {
    return rows_ > 0 ? static_cast<double>(next_) / static_cast<double>(rows_) : 1.0;
  }
  double sample_period() const override { return time_.period(); }
  SourceFaults faults() const override {
    SourceFaults f = faults_;
    std::sort(f.first_time_faults.begin(), f.first_time_faults.end());
    return f;
  }
  std::uint64_t rows_upper_bound() const override { return rows_; }

  bool next(Chunk& chunk) override {
    if (pending_) {  // the row that stopped the chunk before this one
      Error e = std::move(*pending_);
      pending_.reset();
      throw e;
    }
    const std::size_t columns = in_.values.columns;
    chunk.lanes.resize(columns);
    const std::size_t want = ctx_.rows_per_chunk(columns);
    while (chunk.rows() < want && next_ < rows_) {
      if (ctx_.stop && ctx_.stop->load(std::memory_order_relaxed)) break;
      if (auto error = take(chunk)) {
        if (chunk.rows() == 0) throw *error;
        pending_ = std::move(*error);  // after the rows before it
        break;
      }
    }
    if (chunk.rows() == 0) time_.finish(faults_);
    chunk.period = time_.period();
    return chunk.rows() > 0;
  }

 private:
  // Row next_ into the chunk, or the error that must stop the run (a bad value inside the
  // prior window, or bad_rows: fail), with the chunk left as it was.
  std::optional<Error> take(Chunk& chunk) {
    const std::uint64_t r = next_;
    const bool in_prior = r < ctx_.n_min;
    const std::size_t columns = in_.values.columns;
    samples_.assign(columns, Sample{});
    for (std::size_t k = 0; k < columns; ++k) {
      const double v = in_.values.at(static_cast<std::size_t>(r), k);
      Sample& s = samples_[k];
      if (guard_.takes(k, v, !in_prior)) {
        s.raw = s.value = v;
        if (in_prior) guard_.prior(k, v);
        continue;
      }
      std::string cell;
      csv::append_number(cell, v);
      const std::string why =
          std::isfinite(v) ? guard_.why_not(k, v, cell, 1.0) : cell + " is not a finite number";
      const std::string at =
          in_.device + ": row " + std::to_string(r) + ", column '" + in_.columns[k] + "': " + why;
      if (in_prior) {
        return Error(at + " inside the prior window (the first " + std::to_string(ctx_.n_min) +
                         " rows), where every value must be a number",
                     r);
      }
      if (bad_rows_.policy() == BadRows::fail) return Error(at + " (bad_rows: fail)", r);
      bad_rows_.replace(k, s);
    }
    ++next_;
    bad_rows_.taken(samples_, r, faults_);
    for (std::size_t k = 0; k < columns; ++k) chunk.lanes[k].push_back(samples_[k]);
    chunk.lines.emplace_back();  // no text: the array sink writes numbers
    chunk.line_numbers.push_back(0);
    if (in_.time) {
      const double t = in_.time[static_cast<std::ptrdiff_t>(r) * in_.time_stride];
      chunk.time.push_back(t);
      time_.stamp(std::isfinite(t) ? t : kNaN, r, faults_);
    }
    return std::nullopt;
  }

  const ArrayInput& in_;
  SourceContext ctx_;
  BadRowPolicy bad_rows_;
  SampleGuard guard_;
  std::vector<Sample> samples_;
  std::optional<Error> pending_;
  std::uint64_t rows_ = 0, next_ = 0;
  SourceFaults faults_;
  TimeTrack time_;
  std::string header_;
};

class ArraySink final : public Sink {
 public:
  ArraySink(double* out, std::size_t columns) : out_(out), columns_(columns) {}
  std::vector<std::filesystem::path> outputs_for(const RunInfo&) const override { return {}; }
  void begin(const RunInfo&) override {}
  void write(const Chunk& chunk, std::span<const LaneModel* const> models) override {
    for (std::size_t k = 0; k < chunk.lanes.size() && k < columns_; ++k) {
      for (std::size_t i = 0; i < chunk.rows(); ++i) {
        const Sample& s = chunk.lanes[k][i];
        out_[(chunk.first_row + i) * columns_ + k] =
            s.flags & Sample::skipped ? kNaN : output_of(s, models[k]);
      }
    }
  }
  void finish(const RunSummary&) override {}

 private:
  double* out_;
  std::size_t columns_;
};

}  // namespace

StageType array_source_type(const ArrayInput& input) {
  StageType t;
  t.name = "array";
  t.kind = StageKind::source;
  t.summary = "a 2-D array in memory: one lane per column";
  t.origin = "the Python package";
  t.params.assign(std::begin(array_params::all), std::end(array_params::all));
  const ArrayInput* in = &input;
  t.make_source = [in](const ParamValues& v, const SourceContext& ctx) -> std::unique_ptr<Source> {
    return std::make_unique<ArraySource>(*in, v, ctx);
  };
  return t;
}

StageType array_sink_type(double* out, std::size_t columns) {
  StageType t;
  t.name = "array";
  t.kind = StageKind::sink;
  t.summary = "the lanes' outputs into a 2-D array in memory";
  t.origin = "the Python package";
  t.make_sink = [out, columns](const ParamValues&, const SinkContext&) -> std::unique_ptr<Sink> {
    return std::make_unique<ArraySink>(out, columns);
  };
  return t;
}

}  // namespace driftflow::python
