// The file source: a CSV file with a header, one lane per chosen column, read in chunks.
#include "source_file/file_source.hpp"

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <filesystem>

#include <driftflow/error.hpp>
#include <driftflow/pipeline.hpp>

#include "engine/builtin.hpp"
#include "engine/text.hpp"
#include "engine/time_track.hpp"
#include "source_file/csv.hpp"

namespace driftflow {

namespace {

class FileSource final : public Source {
 public:
  FileSource(const ParamValues& v, const SourceContext& ctx)
      : ctx_(ctx),
        path_(resolve(v.text(file_params::path), ctx.base_dir)),
        reader_(path_.string(), reader_options(v, ctx.stop)),
        scale_(v.number(file_params::scale)),
        bad_rows_(0, v.choice_as<BadRows>(file_params::bad_rows)),
        max_rows_(static_cast<std::uint64_t>(v.number(file_params::max_rows))),
        guard_(0, v.number(max_excursion_param)),
        ns_(v.choice(file_params::unit) == 1) {
    device_ = v.given(file_params::device) ? v.text(file_params::device) : path_.stem().string();
    const std::string time = v.text(file_params::time);
    if (time == "none") {
      // no time column
    } else if (!time.empty()) {
      time_index_ = reader_.column(time);
      if (time_index_ < 0) throw missing(time, "time column");
    } else {
      time_index_ = reader_.column("t_s");
    }
    columns_ = v.list(file_params::columns);
    if (columns_.empty()) {
      for (int i = 0; i < static_cast<int>(reader_.header().size()); ++i) {
        if (i != time_index_) columns_.push_back(reader_.header()[static_cast<std::size_t>(i)]);
      }
    }
    for (const std::string& c : columns_) {
      const int k = reader_.column(c);
      if (k < 0) throw missing(c, "column");
      const auto& h = reader_.header();
      const auto twice = std::find(h.begin() + k + 1, h.end(), c);
      if (twice != h.end()) {
        throw Error(path_.string() + ":1: the header names column '" + c + "' twice (fields " +
                    std::to_string(k + 1) + " and " + std::to_string(twice - h.begin() + 1) + ")");
      }
      if (std::count(columns_.begin(), columns_.end(), c) > 1) {
        throw Error(path_.string() + ": column '" + c + "' is asked for more than once");
      }
      index_.push_back(k);
    }
    if (columns_.empty()) throw Error(path_.string() + ": there is no column to compensate");
    faults_.lanes.resize(columns_.size());
    bad_rows_ = BadRowPolicy(columns_.size(), bad_rows_.policy());
    guard_ = SampleGuard(columns_.size(), v.number(max_excursion_param));
    std::error_code ec;
    size_ = static_cast<double>(std::filesystem::file_size(path_, ec));
    if (v.number(file_params::rate) > 0) time_ = TimeTrack(1.0 / v.number(file_params::rate));
  }

  const std::string& device() const override { return device_; }
  const std::vector<std::string>& columns() const override { return columns_; }
  const std::string& header_text() const override { return reader_.header_text(); }
  std::string where() const override { return path_.string(); }
  double progress() const override {
    return size_ > 0 ? std::min(1.0, static_cast<double>(reader_.bytes_read()) / size_) : 1.0;
  }
  double sample_period() const override { return time_.period(); }
  SourceFaults faults() const override {
    SourceFaults f = faults_;
    std::sort(f.first_time_faults.begin(), f.first_time_faults.end());
    f.blank_lines = reader_.blank_lines();
    f.comment_lines = reader_.comment_lines();
    return f;
  }
  char delimiter() const override { return reader_.delimiter(); }
  double scale() const override { return scale_; }
  std::filesystem::path input_path() const override { return path_; }

  bool next(Chunk& chunk) override {
    if (pending_) {  // the row that stopped the chunk before this one
      Error e = std::move(*pending_);
      pending_.reset();
      throw e;
    }
    chunk.lanes.resize(columns_.size());
    csv::Row row;
    const std::size_t rows = ctx_.rows_per_chunk(columns_.size());
    std::chrono::steady_clock::time_point first_row;
    bool ended = false;  // no row will follow: the input ended, or max_rows
    while (chunk.rows() < rows) {
      if (ctx_.stop && ctx_.stop->load(std::memory_order_relaxed)) break;
      if (!reader_.regular() && chunk.rows() > 0) {
        // A pipe's rows go on at most 100 ms after the first of the chunk, or as soon as the
        // writer pauses, so that `... | driftflow filter - --output -` follows its input.
        using ms = std::chrono::milliseconds;
        const auto left =
            ms(100) - std::chrono::duration_cast<ms>(std::chrono::steady_clock::now() - first_row);
        if (left.count() <= 0 || !reader_.ready(static_cast<int>(left.count()))) break;
      }
      if (max_rows_ > 0 && rows_ >= max_rows_) {
        if (!checked_rest_) {  // is the file longer than what was read?
          checked_rest_ = true;
          faults_.truncated = reader_.next(row);
        }
        ended = true;
        break;
      }
      bool more = false;
      try {
        more = reader_.next(row);
      } catch (const Error&) {
        // A read cut short by Ctrl-C (a pipe that was waiting) is the end of the input.
        if (ctx_.stop && ctx_.stop->load()) break;
        throw;
      }
      if (!more) {
        ended = true;
        break;
      }
      if (chunk.rows() == 0) first_row = std::chrono::steady_clock::now();
      if (auto error = take(row, chunk)) {
        if (chunk.rows() == 0) throw *error;
        pending_ = std::move(*error);  // after the rows before it
        break;
      }
    }
    // The period from the steps there were, in the chunk that ends the input: a file of fewer
    // rows than TimeTrack::kNominalSteps once came with none, as if it had no time column.
    if (ended || chunk.rows() == 0) time_.finish(faults_);
    chunk.period = time_.period();
    return chunk.rows() > 0;
  }

 private:
  static std::filesystem::path resolve(const std::string& p, const std::filesystem::path& base) {
    if (p == "-") return "/dev/stdin";  // the usual spelling of standard input
    const std::filesystem::path path(p);
    return path.is_absolute() || base.empty() ? path : base / path;
  }

  static csv::ReaderOptions reader_options(const ParamValues& v, const std::atomic<bool>* stop) {
    csv::ReaderOptions o;
    const std::string d = v.text(file_params::delimiter);
    if (d == "tab" || d == "\\t") {
      o.delimiter = '\t';
    } else if (d.size() == 1 && d != "\"") {
      o.delimiter = d[0];
    } else {
      throw Error("delimiter '" + d + "' must be one character (not a quote), or tab");
    }
    o.comment = v.text(file_params::comment);
    o.stop = stop;
    o.strict = false;  // short and long rows are bad rows, handled below
    return o;
  }

  Error missing(const std::string& name, const char* what) const {
    std::string list;
    const auto& h = reader_.header();
    for (std::size_t i = 0; i < h.size(); ++i) {
      if (i == 20) {  // a header of thousands of columns is not listed whole
        list += ", ... (" + std::to_string(h.size()) + " columns)";
        break;
      }
      list += (i ? ", " : "") + excerpt(h[i]);
    }
    return Error(path_.string() + ":1: no " + what + " '" + excerpt(name) + "' (did you mean '" +
                 excerpt(reader_.nearest(name)) + "'?); the header has: " + list);
  }

  // One data row into the chunk.
  // One data row into the chunk; or, for a row that must stop the run (a bad cell inside the
  // prior window, or bad_rows: fail), the error, with the chunk left as it was, so that the
  // rows before it still go on.
  std::optional<Error> take(csv::Row& row, Chunk& chunk) {
    const std::uint64_t r = rows_;
    const bool in_prior = r < ctx_.n_min;
    const std::size_t want = reader_.header().size();
    std::vector<Sample>& samples = row_samples_;
    samples.assign(columns_.size(), Sample{});
    for (std::size_t k = 0; k < columns_.size(); ++k) {
      const auto idx = static_cast<std::size_t>(index_[k]);
      std::optional<double> v;
      std::string why;
      if (row.overlong > 0) {
        why = reader_.overlong_message(row.overlong);
      } else if (!row.malformed.empty()) {
        why = row.malformed;  // a quote the line cannot be split at
      } else if (row.fields.size() != want) {
        why = "the row has " + std::to_string(row.fields.size()) + " fields, the header has " +
              std::to_string(want);
      } else if (!(v = csv::parse_number(row.fields[idx].text))) {
        why = row.fields[idx].text.empty()
                  ? "the cell is empty"
                  : "'" + excerpt(row.fields[idx].text) + "' is not a number";
      } else if (!std::isfinite(*v)) {
        why = excerpt(row.fields[idx].text) + " is not a finite number";
      } else if (!guard_.takes(k, *v / scale_, !in_prior)) {
        why = guard_.why_not(k, *v / scale_, row.fields[idx].text, scale_);
      }
      Sample& s = samples[k];
      if (why.empty()) {
        s.raw = s.value = *v / scale_;
        if (in_prior) guard_.prior(k, s.raw);
        continue;
      }
      const std::string at =
          reader_.where(row.line, idx < row.fields.size() ? row.fields[idx].column : 0);
      if (in_prior) {
        return Error(at + ": column '" + columns_[k] + "': " + why +
                         " inside the prior window (the first " + std::to_string(ctx_.n_min) +
                         " rows), where every value must be a number",
                     r);
      }
      if (bad_rows_.policy() == BadRows::fail) {
        return Error(at + ": column '" + columns_[k] + "': " + why +
                         (ctx_.bad_row_note.empty() ? " (bad_rows: fail)" : ctx_.bad_row_note),
                     r);
      }
      // predict: no measurement, the filter advances on its prediction (output nan);
      // skip: the sample is left out of the lane altogether (output empty).
      bad_rows_.replace(k, s);
    }
    // The row is taken.
    ++rows_;
    bad_rows_.taken(samples, row.line, faults_);
    for (std::size_t k = 0; k < columns_.size(); ++k) chunk.lanes[k].push_back(samples[k]);
    std::string text = row.text;
    if (row.overlong > 0 || !row.malformed.empty()) {
      // Only the line's start was kept, or the line cannot be split (its quotes would break
      // the output's too): the output row is empty fields, its line is reported.
      text.assign(want - 1, reader_.delimiter());
    } else if (row.fields.size() < want) {
      // Keep the output rectangular: a short row gets empty fields up to the header's width.
      text.append(want - row.fields.size(), reader_.delimiter());
    } else if (row.fields.size() > want) {
      // A long row is cut at the header's width (it is a bad row, counted with its line): its
      // extra fields would otherwise stand where the <column>_comp columns are.
      std::size_t cut = row.fields[want].column - 1;  // where the first extra field starts
      while (cut > 0 && text[cut - 1] != reader_.delimiter()) --cut;
      text.resize(cut > 0 ? cut - 1 : 0);
    }
    chunk.lines.push_back(std::move(text));
    chunk.line_numbers.push_back(row.line);
    read_time(row, chunk);
    return std::nullopt;
  }

  void read_time(const csv::Row& row, Chunk& chunk) {
    if (time_index_ < 0) return;
    const auto idx = static_cast<std::size_t>(time_index_);
    double t = std::numeric_limits<double>::quiet_NaN();
    if (idx < row.fields.size()) {
      const std::string_view f = row.fields[idx].text;
      if (ns_) {
        // Integer nanoseconds keep full precision relative to the first stamp.
        long long ns = 0;
        const auto [end, ec] = std::from_chars(f.data(), f.data() + f.size(), ns);
        if (ec == std::errc() && end == f.data() + f.size()) {
          if (!first_ns_) first_ns_ = ns;
          t = static_cast<double>(ns - *first_ns_) * 1e-9;
        } else if (const auto d = csv::parse_number(f)) {
          if (!first_ns_) first_ns_ = static_cast<long long>(*d);
          t = (*d - static_cast<double>(*first_ns_)) * 1e-9;
        }
      } else if (const auto d = csv::parse_number(f)) {
        t = *d;
      }
    }
    chunk.time.push_back(t);
    time_.stamp(t, row.line, faults_);
  }

  SourceContext ctx_;
  std::filesystem::path path_;
  csv::Reader reader_;
  double scale_;
  BadRowPolicy bad_rows_;
  std::uint64_t max_rows_;
  SampleGuard guard_;  // which values the lanes' filters can take
  bool ns_;
  std::string device_;
  int time_index_ = -1;
  std::vector<std::string> columns_;
  std::vector<int> index_;
  std::vector<Sample> row_samples_;
  std::optional<Error> pending_;
  std::uint64_t rows_ = 0;
  double size_ = 0;
  SourceFaults faults_;
  bool checked_rest_ = false;
  std::optional<long long> first_ns_;
  TimeTrack time_;
};

}  // namespace

void builtin::register_source_file(Registry& r) {
  StageType t;
  t.name = "file";
  t.kind = StageKind::source;
  t.summary = "a CSV file with a header: one lane per chosen column, read in chunks";
  t.details =
      "Reads the file a chunk of rows at a time, never whole. Columns are chosen by header name; "
      "lanes are named <device>.<column>. Blank and comment lines are counted, not rows. A bad "
      "cell (empty, not a number, NaN or Inf, or a row with too few or too many fields) inside the "
      "prior window is an error; after it, bad_rows decides: hold repeats the lane's last good "
      "value (flagged in the report), skip leaves the sample out (its output is empty), predict "
      "lets the filter advance on its prediction (its output is nan), fail stops. Time stamps "
      "that do not increase or "
      "jump by more than 1.5 sample periods are counted and reported.";
  t.params.assign(std::begin(file_params::all), std::end(file_params::all));
  t.check = [](const ParamValues& v, const StageCheck&) {
    if (v.given(file_params::path) == v.given(file_params::manifest)) {
      throw ArgumentError(v.given(file_params::path)
                              ? "give path or manifest, not both"
                              : "missing: path, the CSV file (or manifest, a list of them)");
    }
    if (v.given(file_params::device))
      check_plain_name(v.text(file_params::device), "a device name");
  };
  t.make_source = [](const ParamValues& v, const SourceContext& ctx) -> std::unique_ptr<Source> {
    return std::make_unique<FileSource>(v, ctx);
  };
  r.add(std::move(t));
}

}  // namespace driftflow
