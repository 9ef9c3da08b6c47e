// Pipelines in-process: the same outputs as the Compensator, determinism across threads,
// failures that name lane, stage and sample, and the file source's edge cases.
#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <doctest/doctest.h>
#include <nlohmann/json.hpp>

#include <driftflow/ar1_kalman.hpp>
#include <driftflow/compensator.hpp>
#include <driftflow/error.hpp>
#include <driftflow/metrics.hpp>
#include <driftflow/pipeline.hpp>
#include <driftflow/registry.hpp>

#include "engine/time_track.hpp"
#include "source_file/file_source.hpp"
#include "support.hpp"

using namespace driftflow;
namespace fs = std::filesystem;

namespace {

RunSummary run_text(const std::string& yaml, const std::string& dir, int threads = 0,
                    const Registry& registry = builtin_stages()) {
  const PipelineSpec spec = load_pipeline_text(yaml, dir + "/p.yaml", dir, registry);
  RunOptions o;
  o.threads = threads;
  return run_pipeline(spec, o);
}

// A CSV of `columns` lanes of AR(1) noise, `rows` rows, with a time column.
void write_noise(const std::string& path, int columns, int rows, std::uint64_t seed) {
  test::Noise noise(seed);
  std::vector<double> state(static_cast<std::size_t>(columns), 0.0);
  std::string s = "t_s";
  for (int c = 0; c < columns; ++c) s += ",c" + std::to_string(c);
  s += "\n";
  char buf[64];
  for (int r = 0; r < rows; ++r) {
    std::snprintf(buf, sizeof buf, "%.2f", r * 0.01);
    s += buf;
    for (int c = 0; c < columns; ++c) {
      double& a = state[static_cast<std::size_t>(c)];
      a = 0.5 * a + noise.normal();
      std::snprintf(buf, sizeof buf, ",%.6f", a + 0.01 * c);
      s += buf;
    }
    s += "\n";
  }
  test::write_file(path, s);
}

}  // namespace

TEST_CASE("pipeline: outputs equal the Compensator's bit for bit") {
  const std::string dir = test::temp_dir("pipe-compensator");
  const std::string data = test::repo("tests/data/synthetic_ar1.csv");
  const RunSummary r = run_text(R"(
pipeline: same
prior: 2000
sources:
  - {type: file, path: )" + data + R"(, device: syn}
stages:
  - {type: outlier_clip}
  - {type: normalise}
  - {type: cc_estimate, t_max: 200}
  - {type: neighbours}
  - {type: akf, transition: local_linear, adaptive: sage_husa}
sinks:
  - {type: csv, path: out.csv}
)",
                                dir);
  REQUIRE(r.status == RunSummary::Status::complete);
  CompensatorOptions o;
  o.n_min = 2000;
  o.transition = Transition::local_linear;
  o.adaptive = Adaptive::sage_husa;
  Compensator c(o);
  const auto x = test::read_column(data, "x");
  const auto out = test::read_column(dir + "/out.csv", "x_comp");
  REQUIRE(out.size() == x.size());
  for (std::size_t i = 0; i < x.size(); ++i) REQUIRE(out[i] == c.push(x[i]));
}

TEST_CASE("pipeline: 64 lanes, the same with 1 thread and with all (100,000 samples each)") {
  const std::string dir = test::temp_dir("pipe-determinism");
#ifdef DRIFTFLOW_SANITIZED
  // The same chunks, threads and code under the sanitizers, on a fifth of the samples: the
  // full size took 7 minutes there, a quarter of the suite.
  constexpr int rows = 20000;
#else
  constexpr int rows = 100000;
#endif
  write_noise(dir + "/a.csv", 32, rows, 1);
  write_noise(dir + "/b.csv", 32, rows, 2);
  auto yaml = [&](const std::string& out) {
    return R"(
pipeline: many
prior: 1000
chunk_rows: 2048
sources:
  - {type: file, path: a.csv, device: a}
  - {type: file, path: b.csv, device: b}
stages:
  - {type: outlier_clip}
  - {type: normalise}
  - {type: neighbours, tau: 2, m: 2, n_max: 1000}
  - {type: akf}
sinks:
  - {type: csv, path: ")" +
           out + R"(/{device}.csv"}
  - {type: report, path: ")" +
           out + R"(", svg: "", markdown: ""}
)";
  };
  const RunSummary one = run_text(yaml("one"), dir, 1);
  const RunSummary all = run_text(yaml("all"), dir, 0);
  REQUIRE(one.status == RunSummary::Status::complete);
  REQUIRE(all.status == RunSummary::Status::complete);
  CHECK(one.models.size() == 64);
  CHECK(one.rows_written == std::vector<std::uint64_t>(2, rows));
  for (const char* d : {"a", "b"}) {
    const std::string a = test::read_file(dir + "/one/" + d + ".csv");
    const std::string b = test::read_file(dir + "/all/" + d + ".csv");
    CHECK(a.size() > static_cast<std::size_t>(rows) * 32 * 8);
    CHECK(a == b);
  }
  // The reports agree on every figure but the times.
  std::ifstream f1(dir + "/one/report.json"), f2(dir + "/all/report.json");
  nlohmann::json j1 = nlohmann::json::parse(f1), j2 = nlohmann::json::parse(f2);
  for (auto* j : {&j1, &j2}) {
    (*j).erase("seconds");
    for (auto& [name, lane] : (*j)["lanes"].items()) lane.erase("seconds");
  }
  CHECK(j1 == j2);
}

namespace {

// A stage that fails at one sample of one lane, to see how a run reports a failure while
// running.
class FailAt final : public LaneStage {
 public:
  FailAt(std::string lane, std::uint64_t at) : lane_(std::move(lane)), at_(at) {}
  void fit(LaneModel& m) override { mine_ = m.lane == lane_; }
  void process(std::span<Sample> samples, std::uint64_t first) override {
    for (std::size_t i = 0; i < samples.size(); ++i) {
      if (mine_ && first + i == at_) throw Error("cannot go on", first + i);
    }
  }

 private:
  std::string lane_;
  std::uint64_t at_;
  bool mine_ = false;
};

}  // namespace

TEST_CASE("pipeline: a failure inside a running stage names lane, stage and sample") {
  Registry r = builtin_registry();
  StageType t;
  t.name = "fail_at";
  t.summary = "fails at sample 3000 of lane dev.c0";
  t.make_lane = [](const ParamValues&) { return std::make_unique<FailAt>("dev.c0", 3000); };
  r.add(t);
  const std::string dir = test::temp_dir("pipe-failure");
  write_noise(dir + "/d.csv", 2, 6000, 3);
  const RunSummary s = run_text(R"(
pipeline: fails
prior: 600
chunk_rows: 500
sources: [{type: file, path: d.csv, device: dev}]
stages: [{type: fail_at}]
sinks: [{type: csv, path: out.csv}, {type: report, path: ".", svg: "", markdown: ""}]
)",
                                dir, 0, r);
  CHECK(s.status == RunSummary::Status::failed);
  CHECK(s.input_error);
  CHECK(s.error.find("lane dev.c0: stage fail_at: cannot go on (sample 3000, line 3002)") !=
        std::string::npos);
  // What was written is kept: the rows before the chunk that failed, complete and in order.
  const auto out = test::lines_of(test::read_file(dir + "/out.csv"));
  const auto in = test::lines_of(test::read_file(dir + "/d.csv"));
  REQUIRE(out.size() == 3001);  // the header and the six chunks before row 3000
  for (std::size_t i = 1; i < out.size(); ++i) REQUIRE(out[i].rfind(in[i] + ",", 0) == 0);
  std::ifstream f(dir + "/report.json");
  const nlohmann::json j = nlohmann::json::parse(f);
  CHECK(j["status"] == "failed");
  CHECK(j["sources"][0]["rows"] == 3000);
}

TEST_CASE("pipeline: an outside stop ends the run cleanly with what was computed") {
  const std::string dir = test::temp_dir("pipe-stop");
  write_noise(dir + "/d.csv", 1, 20000, 4);
  const PipelineSpec spec = load_pipeline_text(R"(
pipeline: stop
prior: 600
chunk_rows: 100
in_flight: 1
sources: [{type: file, path: d.csv}]
stages: [{type: ar1_kf}]
sinks: [{type: csv, path: out.csv}]
)",
                                               dir + "/p.yaml", dir, builtin_stages());
  std::atomic<bool> stop{true};  // asked to stop before it starts: no row is read
  RunOptions o;
  o.stop = &stop;
  const RunSummary s = run_pipeline(spec, o);
  CHECK(s.status == RunSummary::Status::interrupted);
  CHECK(s.rows_written[0] == 0);
  // Nothing was compensated, so nothing is committed: a header alone would replace an earlier
  // result with no result.
  CHECK(s.prior_incomplete);
  CHECK_FALSE(fs::exists(dir + "/out.csv"));
}

TEST_CASE("file source: CRLF, no final newline, comments, blank lines, a delimiter") {
  const std::string dir = test::temp_dir("pipe-file-edges");
  std::string text = "# a comment before the header\r\nt_s;x\r\n";
  test::Noise noise(5);
  for (int i = 0; i < 700; ++i) {
    text += std::to_string(i) + ";" + std::to_string(noise.normal()) + "\r\n";
    if (i == 100) text += "# a comment\r\n\r\n";
  }
  text += "700;0.5";  // no final newline
  test::write_file(dir + "/d.csv", text);
  const RunSummary s = run_text(R"(
pipeline: edges
prior: 600
sources: [{type: file, path: d.csv, delimiter: ";", comment: "#", time: none, columns: [x], rate: 100}]
stages: [{type: ar1_kf}]
sinks: [{type: csv, path: out.csv}, {type: report, path: ".", svg: "", markdown: ""}]
)",
                                dir);
  REQUIRE(s.status == RunSummary::Status::complete);
  CHECK(s.rows_written[0] == 701);
  CHECK(s.faults[0].comment_lines == 2);
  CHECK(s.faults[0].blank_lines == 1);
  const auto out = test::lines_of(test::read_file(dir + "/out.csv"));
  REQUIRE(out.size() == 702);
  CHECK(out[0] == "t_s;x;x_comp");  // the delimiter of the input, no CR
  CHECK(out.back().rfind("700;0.5;", 0) == 0);
}

TEST_CASE("file source: a header only, and an empty file") {
  const std::string dir = test::temp_dir("pipe-file-empty");
  test::write_file(dir + "/header.csv", "t_s,x\n");
  test::write_file(dir + "/empty.csv", "");
  const std::string yaml = R"(
pipeline: e
prior: 600
sources: [{type: file, path: FILE}]
stages: [{type: ar1_kf}]
sinks: [{type: csv, path: out.csv}]
)";
  auto with = [&](const std::string& f) {
    std::string y = yaml;
    y.replace(y.find("FILE"), 4, f);
    return y;
  };
  // No lane completed its prior window: the run failed, and committed nothing.
  const RunSummary s = run_text(with("header.csv"), dir);
  CHECK(s.status == RunSummary::Status::failed);
  CHECK(s.prior_incomplete);
  CHECK(s.input_error);
  CHECK(s.rows_written[0] == 0);
  CHECK(s.models[0] == nullptr);
  CHECK(s.error.find("no lane got past its prior window of 600 samples") != std::string::npos);
  CHECK_FALSE(fs::exists(dir + "/out.csv"));
  CHECK_THROWS_WITH_AS(run_text(with("empty.csv"), dir),
                       doctest::Contains("empty.csv: the file is empty"), Error);
}

TEST_CASE("file source: NaN inside the prior window is an error naming file, line and column") {
  const std::string dir = test::temp_dir("pipe-file-nan");
  std::string text = "t_s,x\n";
  for (int i = 0; i < 700; ++i) text += std::to_string(i) + "," + (i == 42 ? "nan" : "1.5") + "\n";
  test::write_file(dir + "/d.csv", text);
  const RunSummary s = run_text(R"(
pipeline: n
prior: 600
sources: [{type: file, path: d.csv}]
stages: [{type: ar1_kf}]
sinks: [{type: csv, path: out.csv}]
)",
                                dir);
  CHECK(s.status == RunSummary::Status::failed);
  CHECK(s.error.find("d.csv:44:4: column 'x': nan is not a finite number inside the prior "
                     "window") != std::string::npos);
}

namespace {

// `n` stamps 0.01 s apart, line i + 2 for stamp i (a header first), with `edit` applied to the
// stamp's value; the faults and the period they give, after finish().
struct Stamped {
  SourceFaults faults;
  double period;
  std::uint64_t lost;
};
template <class Edit>
Stamped stamps(int n, Edit edit) {
  Stamped out;
  TimeTrack track;
  for (int i = 0; i < n; ++i)
    track.stamp(edit(i, 0.01 * i), static_cast<std::uint64_t>(i) + 2, out.faults);
  track.finish(out.faults);
  out.period = track.period();
  out.lost = track.lost();
  return out;
}

}  // namespace

TEST_CASE("time stamps: one stamp far ahead is one stamp out of order, not every later one") {
  // A garbled digit (1049.99 among 49.9x) once made each of the 5,000 stamps after it "not
  // increasing": a stamp is measured against the last good one, which that stamp had become.
  for (const int at : {20, 3000}) {  // before the period is known (in 60 rows), and after
    CAPTURE(at);
    const Stamped s =
        stamps(at < 100 ? 60 : 5000, [&](int i, double t) { return i == at ? t + 1000 : t; });
    CHECK(s.faults.time_backwards == 1);
    CHECK(s.faults.time_jumps == 0);
    CHECK(s.faults.first_time_faults == std::vector<std::uint64_t>{std::uint64_t(at) + 2});
    CHECK(s.period == doctest::Approx(0.01));
    CHECK(s.lost == 0);  // no jump, so no sample lost (the mqtt source once counted 100,000)
  }
  // 1e30 s ahead: once INT64_MAX samples lost; now the same one stamp out of order.
  const Stamped far = stamps(5000, [](int i, double t) { return i == 3000 ? 1e30 : t; });
  CHECK(far.faults.time_backwards == 1);
  CHECK(far.lost == 0);
}

TEST_CASE("time stamps: a jump of k periods loses k - 1 samples, a clock's jump at most 1e15") {
  const Stamped s = stamps(5000, [](int i, double t) {
    // A step of 3 periods among the first steps (2 lost), then one of 4 (3 lost).
    return i >= 4000 ? t + 0.05 : (i >= 50 ? t + 0.02 : t);
  });
  CHECK(s.faults.time_jumps == 2);
  CHECK(s.lost == 5);
  // A clock that jumps by 1e30 s and goes on from there.
  const Stamped far = stamps(300, [](int i, double t) { return i >= 200 ? t + 1e30 : t; });
  CHECK(far.faults.time_jumps == 1);
  CHECK(far.lost == 1'000'000'000'000'000);
}

TEST_CASE("time stamps: a clock that restarts is one fault, and the new clock is measured") {
  // A device reset: from stamp 3,000 the clock starts again at 0; a sample is missing later.
  const Stamped s = stamps(5000, [](int i, double t) {
    if (i >= 3000) t -= 30;
    return i >= 4500 ? t + 0.01 : t;
  });
  CHECK(s.faults.time_backwards == 1);
  CHECK(s.faults.time_jumps == 1);
  CHECK(s.faults.first_time_faults == std::vector<std::uint64_t>{3002, 4502});
  CHECK(s.period == doctest::Approx(0.01));
  // Stamps going down stay faults, each of them: they give no steady run.
  const Stamped down = stamps(300, [](int i, double t) { return i < 200 ? t : 2 - t; });
  CHECK(down.faults.time_backwards == 100);
}

TEST_CASE("file source: nanosecond time stamps, and time faults counted") {
  const std::string dir = test::temp_dir("pipe-file-ns");
  std::string text = "ts_ns,x\n";
  long long t = 1403636579758560000LL;
  test::Noise noise(6);
  for (int i = 0; i < 800; ++i) {
    t += i == 700 ? 20000000 : (i == 710 ? 0 : 5000000);  // a 20 ms gap, a repeated stamp
    text += std::to_string(t) + "," + std::to_string(noise.normal()) + "\n";
  }
  test::write_file(dir + "/d.csv", text);
  const RunSummary s = run_text(R"(
pipeline: ns
prior: 600
sources: [{type: file, path: d.csv, time: ts_ns, unit: ns}]
stages: [{type: ar1_kf}]
sinks: [{type: report, path: ".", svg: "", markdown: ""}]
)",
                                dir);
  REQUIRE(s.status == RunSummary::Status::complete);
  CHECK(s.faults[0].time_jumps == 1);
  CHECK(s.faults[0].time_backwards == 1);
  CHECK(s.faults[0].first_time_faults == std::vector<std::uint64_t>{702, 712});
  std::ifstream f(dir + "/report.json");
  const nlohmann::json j = nlohmann::json::parse(f);
  CHECK(j["lanes"]["d.x"]["allan"]["dt_s"].get<double>() == doctest::Approx(0.005));
}

// The report's AR(1) baseline is the lane's branch, run by the engine on the raw values: it is
// Ar1Kalman (tested against the golden values in test_ar1_kalman.cpp) fitted on the raw prior
// window and fed every raw value after it, predicting only over a missing one, whatever the
// lane's own stages do to the prior window (the clip and the normaliser change it in place).
TEST_CASE("report: the AR(1) baseline is Ar1Kalman on the raw lane, missing and held rows too") {
  const auto lines = test::lines_of(test::read_file(test::kMpu));
  for (const char* bad_rows : {"predict", "hold"}) {
    const std::string dir = test::temp_dir(std::string("pipe-baseline-") + bad_rows);
    // gx_lsb with three bad cells after the prior window.
    std::string csv = "t_s,gx\n";
    std::vector<double> x;
    std::vector<bool> bad;
    for (std::size_t i = 1; i < lines.size(); ++i) {
      const std::string t = lines[i].substr(0, lines[i].find(','));
      const std::string rest = lines[i].substr(t.size() + 1);
      const std::string v = rest.substr(0, rest.find(','));
      const bool broken = i == 2500 || i == 2501 || i == 7000;
      csv += t + "," + (broken ? std::string("oops") : v) + "\n";
      x.push_back(broken ? 0 : std::stod(v));
      bad.push_back(broken);
    }
    test::write_file(dir + "/d.csv", csv);
    const RunSummary s = run_text(std::string(R"(
pipeline: baseline
prior: 2000
sources: [{type: file, path: d.csv, device: mpu, bad_rows: )") +
                                      bad_rows + R"(}]
stages: [{type: outlier_clip}, {type: normalise}]
sinks: [{type: report, path: ".", svg: "", markdown: ""}]
)",
                                  dir);
    REQUIRE(s.status == RunSummary::Status::complete);
    const std::size_t n_min = 2000;
    Ar1Kalman kf = Ar1Kalman::from_prior(std::span<const double>(x).subspan(0, n_min));
    std::vector<double> out;
    double last_good = x[n_min - 1];
    for (std::size_t i = n_min; i < x.size(); ++i) {
      if (!bad[i]) {
        last_good = x[i];
        out.push_back(kf.update(x[i]));
      } else if (std::string(bad_rows) == "hold") {
        out.push_back(kf.update(last_good));
      } else {
        kf.predict_only();
      }
    }
    double mean = 0, ss = 0;
    for (double v : out) mean += v;
    mean /= static_cast<double>(out.size());
    for (double v : out) ss += (v - mean) * (v - mean);
    const double expected_std = std::sqrt(ss / static_cast<double>(out.size() - 1));
    std::ifstream f(dir + "/report.json");
    const nlohmann::json lane = nlohmann::json::parse(f)["lanes"]["mpu.gx"];
    CAPTURE(bad_rows);
    CHECK(lane["ar1_phi"].get<double>() == kf.fit().phi);
    CHECK(lane["ar1_w"].get<double>() == kf.fit().w);
    CHECK(lane["ar1_std"].get<double>() == doctest::Approx(expected_std).epsilon(1e-12));
    CHECK(out.size() == x.size() - n_min - (std::string(bad_rows) == "hold" ? 0 : 3));
  }
}

// The report's Allan deviation is the exact fully overlapping one (AllanAnalysis), at every
// octave cluster size with at least 9 clusters: here against its definition computed on the
// whole series at once (the phase in long double, every offset).
TEST_CASE("report: the Allan deviation is the exact overlapping one at every octave") {
  const std::string dir = test::temp_dir("pipe-allan");
  write_noise(dir + "/d.csv", 1, 30000, 7);
  const RunSummary s = run_text(R"(
pipeline: allan
prior: 600
sources: [{type: file, path: d.csv}]
stages: []
sinks: [{type: report, path: ".", svg: "", markdown: "", baseline: none}]
)",
                                dir);
  REQUIRE(s.status == RunSummary::Status::complete);
  std::ifstream f(dir + "/report.json");
  const nlohmann::json j = nlohmann::json::parse(f);
  const auto& al = j["lanes"]["d.c0"]["allan"];
  const auto x = test::read_column(dir + "/d.csv", "c0");
  std::vector<long double> phase(1, 0.0L);  // after the prior window, in units of dt
  for (std::size_t k = 600; k < x.size(); ++k) phase.push_back(phase.back() + x[k]);
  const std::size_t np = phase.size();
  const auto tau = al["tau_s"].get<std::vector<double>>();
  const auto adev = al["raw_adev"].get<std::vector<double>>();
  REQUIRE(tau.size() == 12);  // 1 .. 2048 samples: 29,400 / 2048 >= 9
  for (std::size_t i = 0; i < tau.size(); ++i) {
    const std::size_t m = std::size_t{1} << i;
    CAPTURE(m);
    long double sum = 0;
    for (std::size_t k = 0; k + 2 * m < np; ++k) {
      const long double d = phase[k + 2 * m] - 2 * phase[k + m] + phase[k];
      sum += d * d;
    }
    const double want =
        static_cast<double>(std::sqrt(sum / (2.0L * m * m * static_cast<long double>(np - 2 * m))));
    CHECK(tau[i] == doctest::Approx(0.01 * static_cast<double>(m)));
    CHECK(adev[i] == doctest::Approx(want).scale(0).epsilon(1e-9));
  }
  CHECK(al["raw_adev_lo"].size() == tau.size());
  CHECK(al["raw_noise"]["arw_N"].contains("tau_range_s"));
}

TEST_CASE("file source: a long row is cut at the header's width and counted") {
  const std::string dir = test::temp_dir("pipe-long-row");
  std::string text = "t_s,x\n";
  for (int i = 0; i < 700; ++i)
    text += std::to_string(i) + (i == 650 ? ",1.5,99,\"x,y\"" : ",1.5") + "\n";
  test::write_file(dir + "/d.csv", text);
  const RunSummary s = run_text(R"(
pipeline: long
prior: 600
sources: [{type: file, path: d.csv, time: none, columns: [x]}]
stages: []
sinks: [{type: csv, path: out.csv}]
)",
                                dir);
  REQUIRE(s.status == RunSummary::Status::complete);
  const auto out = test::lines_of(test::read_file(dir + "/out.csv"));
  CHECK(out[651] == "650,1.5,1.5");  // held at the last good value, the extra fields cut
  CHECK(s.faults[0].lanes[0].bad_rows == 1);
  CHECK(s.faults[0].lanes[0].first_bad == std::vector<std::uint64_t>{652});
}

TEST_CASE("file source: bad_rows fail keeps the rows before the bad one") {
  const std::string dir = test::temp_dir("pipe-fail-rows");
  std::string text = "t_s,x\n";
  for (int i = 0; i < 700; ++i)
    text += std::to_string(i) + "," + (i == 650 ? "oops" : "1.5") + "\n";
  test::write_file(dir + "/d.csv", text);
  const RunSummary s = run_text(R"(
pipeline: fail
prior: 600
sources: [{type: file, path: d.csv, bad_rows: fail}]
stages: []
sinks: [{type: csv, path: out.csv}]
)",
                                dir);
  CHECK(s.status == RunSummary::Status::failed);
  CHECK(s.error.find("d.csv:652:5: column 'x': 'oops' is not a number (bad_rows: fail)") !=
        std::string::npos);
  CHECK(test::lines_of(test::read_file(dir + "/out.csv")).size() == 651);  // header and rows 0..649
}

TEST_CASE("file source: a bad cell in the prior window leaves no output, whatever the chunks") {
  const std::string dir = test::temp_dir("pipe-prior-chunks");
  std::string text = "t_s,x\n";
  for (int i = 0; i < 700; ++i) text += std::to_string(i) + "," + (i == 400 ? "nan" : "1.5") + "\n";
  test::write_file(dir + "/d.csv", text);
  const RunSummary s = run_text(R"(
pipeline: prior
prior: 600
chunk_rows: 16
sources: [{type: file, path: d.csv}]
stages: []
sinks: [{type: csv, path: out.csv}, {type: report, path: ".", svg: ""}]
)",
                                dir);
  CHECK(s.status == RunSummary::Status::failed);
  CHECK_FALSE(fs::exists(dir + "/out.csv"));
  CHECK_FALSE(fs::exists(dir + "/report.json"));
}

TEST_CASE("file source: every time-stamp fault is counted once") {
  const std::string dir = test::temp_dir("pipe-time-faults");
  std::string text = "t_s,x\n";
  test::Noise noise(8);
  for (int i = 0; i < 800; ++i) {
    std::string t = std::to_string(i * 0.01);
    if (i == 300) t = std::to_string(2.5);  // goes back
    // Unreadable. Not `t = "x"`: in a unity source g++ 12 at -O3 then reports a false
    // -Wstringop-overflow in the assignment it inlines.
    if (i == 400) t = std::string(1, 'x');
    if (i == 500) continue;  // a sample missing: a jump
    text += t + "," + std::to_string(noise.normal()) + "\n";
  }
  test::write_file(dir + "/d.csv", text);
  const RunSummary s = run_text(R"(
pipeline: t
prior: 600
sources: [{type: file, path: d.csv}]
stages: []
sinks: [{type: csv, path: out.csv}]
)",
                                dir);
  REQUIRE(s.status == RunSummary::Status::complete);
  CHECK(s.faults[0].time_backwards == 1);
  CHECK(s.faults[0].time_unreadable == 1);
  CHECK(s.faults[0].time_jumps == 1);
  CHECK(s.faults[0].first_time_faults == std::vector<std::uint64_t>{302, 402, 502});
}

namespace {

// A stage that takes a varying time per batch and fails if a batch reaches it out of order:
// with several stages per lane and several threads, any reordering between two nodes of a lane
// shows up here, where a filter would only compute something slightly different.
class OrderCheck final : public LaneStage {
 public:
  explicit OrderCheck(std::uint64_t seed) : state_(seed * 2654435761u + 1) {}
  void fit(LaneModel&) override {}
  void process(std::span<Sample> samples, std::uint64_t first) override {
    if (samples.empty()) return;
    if (seen_ && first <= last_) throw Error("batch out of order", first);
    seen_ = true;
    last_ = first;
    state_ = state_ * 6364136223846793005u + 1442695040888963407u;
    const auto spin = std::chrono::microseconds((state_ >> 33) % 3);
    const auto until = std::chrono::steady_clock::now() + spin;
    while (std::chrono::steady_clock::now() < until) {
    }
  }

 private:
  std::uint64_t state_;
  std::uint64_t last_ = 0;
  bool seen_ = false;
};

}  // namespace

TEST_CASE("pipeline: every stage of a lane sees its batches in order, whatever the threads") {
  Registry r = builtin_registry();
  StageType t;
  t.name = "order_check";
  t.summary = "fails when a batch arrives out of order";
  std::atomic<std::uint64_t> made{0};
  t.make_lane = [&made](const ParamValues&) {
    return std::make_unique<OrderCheck>(made.fetch_add(1));
  };
  r.add(t);
  const std::string dir = test::temp_dir("pipe-order");
  write_noise(dir + "/d.csv", 8, 100000, 5);
  // Threads that only spin, so that the run's workers are preempted at any instruction, as on
  // a loaded machine: that is when a reordering between two nodes happens.
  std::atomic<bool> done{false};
  std::vector<std::thread> load;
  for (unsigned i = 0; i < std::max(2u, std::thread::hardware_concurrency()); ++i) {
    load.emplace_back([&done] {
      while (!done.load(std::memory_order_relaxed)) {
      }
    });
  }
  const RunSummary s = run_text(R"(
pipeline: order
prior: 500
chunk_rows: 16
in_flight: 256
sources: [{type: file, path: d.csv, device: dev}]
stages: [{type: order_check}, {type: order_check}, {type: order_check}, {type: order_check}]
sinks: [{type: csv, path: out.csv}]
)",
                                dir, 2, r);
  done = true;
  for (std::thread& th : load) th.join();
  INFO(s.error);
  CHECK(s.status == RunSummary::Status::complete);
  CHECK(s.rows_written.at(0) == 100000);
}

namespace {

// The rows of each chunk a file source of `columns` columns and 300 rows sends under `ctx`.
std::vector<std::size_t> chunk_rows_of(int columns, const SourceContext& ctx) {
  const std::string dir = test::temp_dir("pipe-chunk-size");
  std::string text = "t_s";
  for (int c = 0; c < columns; ++c) text += ",c" + std::to_string(c);
  text += "\n";
  for (int i = 0; i < 300; ++i) {
    text += std::to_string(i);
    for (int c = 0; c < columns; ++c) text += ",1.5";
    text += "\n";
  }
  test::write_file(dir + "/d.csv", text);
  const StageType* type = builtin_stages().find(StageKind::source, "file");
  REQUIRE(type != nullptr);
  ParamValues values(type->params);
  values.set(file_params::path, dir + "/d.csv");
  const auto source = type->make_source(values, ctx);
  std::vector<std::size_t> rows;
  Chunk chunk;
  while (true) {
    chunk = Chunk{};
    if (!source->next(chunk)) break;
    rows.push_back(chunk.rows());
  }
  return rows;
}

}  // namespace

TEST_CASE("file source: a wide source sends fewer rows per chunk, chunk_samples at most") {
  SourceContext ctx;
  ctx.chunk_rows = 200;
  ctx.chunk_samples = 64 * 80;
  // 64 columns: 80 rows a chunk.
  CHECK(chunk_rows_of(64, ctx) == std::vector<std::size_t>{80, 80, 80, 60});
  // 2 columns: chunk_rows caps it.
  CHECK(chunk_rows_of(2, ctx) == std::vector<std::size_t>{200, 100});
  // Never fewer than 64 rows, however wide.
  ctx.chunk_samples = 64;
  CHECK(chunk_rows_of(64, ctx) == std::vector<std::size_t>{64, 64, 64, 64, 44});
}

TEST_CASE("pipeline YAML: chunk_samples is read and checked") {
  const std::string dir = test::temp_dir("pipe-chunk-samples");
  test::write_file(dir + "/d.csv", "t_s,x\n0,1\n");
  const std::string tail =
      "sources: [{type: file, path: d.csv}]\nsinks: [{type: csv, path: o.csv}]\n";
  const PipelineSpec spec = load_pipeline_text("pipeline: p\nchunk_samples: 5000\n" + tail,
                                               "p.yaml", dir, builtin_stages());
  CHECK(spec.chunk_samples == 5000);
  // Below its range (16): an error naming the key, with file, line and column.
  CHECK_THROWS_WITH(
      load_pipeline_text("pipeline: p\nchunk_samples: 8\n" + tail, "p.yaml", dir, builtin_stages()),
      doctest::Contains("p.yaml:2:16"));
}
