// Saved models: a lane loaded from the model saved once its prior window completed is
// compensated from its first sample, bit for bit as the run that fitted that window and went
// on; a model of another version, lane or options is refused, saying which.
#include <filesystem>
#include <stdexcept>

#include <doctest/doctest.h>

#include <driftflow/compensator.hpp>
#include <driftflow/driftflow.h>
#include <driftflow/pipeline.hpp>

#include "support.hpp"

namespace fs = std::filesystem;
using namespace driftflow;

namespace {

const char* kColumns = "--columns gx_lsb,gy_lsb,gz_lsb --time t_s";

// The shipped recording without its first `skip` data rows, as a file of its own.
std::string tail_of_recording(const std::string& dir, std::size_t skip) {
  const std::vector<std::string> lines = test::lines_of(test::read_file(test::kMpu));
  std::string out = lines[0] + "\n";
  for (std::size_t i = 1 + skip; i < lines.size(); ++i) out += lines[i] + "\n";
  const std::string path = dir + "/tail.csv";
  test::write_file(path, out);
  return path;
}

// The <column>_comp fields of each row of a csv sink's output, as text, from row `from`.
std::vector<std::string> comp_fields(const std::string& path, std::size_t from = 0) {
  std::vector<std::string> lines = test::lines_of(test::read_file(path));
  std::vector<std::string> out;
  for (std::size_t i = 1 + from; i < lines.size(); ++i) {
    std::string l = lines[i];
    for (int k = 0; k < 4; ++k) l.erase(0, l.find(',') + 1);  // t_s and the three inputs
    out.push_back(l);
  }
  return out;
}

// The models the default mode saves for the shipped recording's three lanes, fitted once for
// every subcase of the refusal test: doctest runs the test case again for each subcase, and the
// fit is most of its time (some 10 s under AddressSanitizer). Each subcase changes a copy.
const std::string& fitted_models() {
  static const std::string models = [] {
    const std::string dir = test::temp_dir("saved-model-fitted");
    const test::Run r =
        test::driftflow("filter '" + test::kMpu + "' " + kColumns + " --save-model '" + dir +
                        "/models' --output '" + dir + "/full.csv' --quiet");
    if (r.status != 0) throw std::runtime_error("the fit that saves the models failed: " + r.err);
    return dir + "/models";
  }();
  return models;
}

}  // namespace

TEST_CASE(
    "saved model: filter --load-model compensates from the first sample, bit for bit as "
    "the run that saved it went on") {
  for (const std::string mode :
       {"", " --transition paper --adaptive none --clip-apply stream", " --method ar1_kf"}) {
    CAPTURE(mode);
    const std::string dir = test::temp_dir("saved-model");
    const std::string file = test::kMpu;
    const test::Run full =
        test::driftflow("filter '" + file + "' " + kColumns + mode + " --save-model '" + dir +
                        "/models' --output '" + dir + "/full.csv'");
    REQUIRE_MESSAGE(full.status == 0, full.err);
    for (const char* lane : {"gx_lsb", "gy_lsb", "gz_lsb"}) {
      CHECK(fs::exists(dir + "/models/mpu6050_static_test." + std::string(lane) + ".model.json"));
    }
    const std::string rest = tail_of_recording(dir, 5000);
    // The lanes are named by the device, the file's stem: the tail keeps the name.
    fs::rename(rest, dir + "/mpu6050_static_test.csv");
    const test::Run loaded =
        test::driftflow("filter '" + dir + "/mpu6050_static_test.csv' " + kColumns + mode +
                        " --load-model '" + dir + "/models' --output '" + dir + "/loaded.csv'");
    REQUIRE_MESSAGE(loaded.status == 0, loaded.err);
    const std::vector<std::string> want = comp_fields(dir + "/full.csv", 5000);
    const std::vector<std::string> got = comp_fields(dir + "/loaded.csv");
    REQUIRE(want.size() == 4986);
    CHECK(got == want);
  }
}

TEST_CASE("saved model: a model of other options, another lane or another version is refused") {
  const std::string dir = test::temp_dir("saved-model-refused");
  const std::string& file = test::kMpu;
  fs::copy(fitted_models(), dir + "/models", fs::copy_options::recursive);
  REQUIRE(fs::exists(dir + "/models/mpu6050_static_test.gx_lsb.model.json"));
  const std::string load = " --load-model '" + dir + "/models' --output '" + dir + "/o.csv'";
  SUBCASE("other options: the option that differs, both values") {
    const test::Run r =
        test::driftflow("filter '" + file + "' " + kColumns + " --adaptive none" + load);
    CHECK(r.status != 0);
    CHECK(r.err.find("fitted with other options") != std::string::npos);
    CHECK_MESSAGE(
        r.err.find(".adaptive was \"rest_level\", this run has \"none\"") != std::string::npos,
        r.err);
  }
  SUBCASE("another lane: the model's file under another lane's name") {
    fs::copy_file(dir + "/models/mpu6050_static_test.gx_lsb.model.json",
                  dir + "/models/mpu6050_static_test.gy_lsb.model.json",
                  fs::copy_options::overwrite_existing);
    const test::Run r = test::driftflow("filter '" + file + "' " + kColumns + load);
    CHECK(r.status != 0);
    CHECK(r.err.find("the model of lane mpu6050_static_test.gx_lsb, not of lane "
                     "mpu6050_static_test.gy_lsb") != std::string::npos);
  }
  SUBCASE("another version") {
    const std::string p = dir + "/models/mpu6050_static_test.gx_lsb.model.json";
    std::string text = test::read_file(p);
    const std::size_t at = text.find("\"driftflow\": \"");
    REQUIRE(at != std::string::npos);
    const std::string older = "0.0.9-";
    text.insert(text.begin() + static_cast<std::ptrdiff_t>(at + 14), older.begin(), older.end());
    test::write_file(p, text);
    const test::Run r = test::driftflow("filter '" + file + "' " + kColumns + load);
    CHECK(r.status != 0);
    CHECK(r.err.find("saved by driftflow 0.0.9-") != std::string::npos);
  }
  SUBCASE("a fitted value changed: this build does not fit the window so") {
    const std::string p = dir + "/models/mpu6050_static_test.gx_lsb.model.json";
    std::string text = test::read_file(p);
    const std::size_t at = text.find("\"lower\": ");
    REQUIRE(at != std::string::npos);
    // Its first digit changed: still a number, another value.
    const std::size_t digit = text.find_first_of("0123456789", at);
    text[digit] = text[digit] == '1' ? '2' : '1';
    test::write_file(p, text);
    const test::Run r = test::driftflow("filter '" + file + "' " + kColumns + load);
    CHECK(r.status != 0);
    CHECK_MESSAGE(r.err.find("the saved clip.lower") != std::string::npos, r.err);
  }
  SUBCASE("no model for the lane") {
    const test::Run r = test::driftflow("filter '" + file + "' " + kColumns + " --load-model '" +
                                        dir + "/nothing' --output '" + dir + "/o.csv'");
    CHECK(r.status != 0);
    CHECK(r.err.find("no saved model for lane mpu6050_static_test.gx_lsb") != std::string::npos);
  }
}

TEST_CASE(
    "saved model: Compensator save and load, and the C API's, give the outputs of one "
    "compensator that went on") {
  const std::vector<double> x = test::read_column(test::kMpu, "gx_lsb");
  CompensatorOptions o;
  Compensator whole(o);
  std::vector<double> want;
  const std::string dir = test::temp_dir("saved-model-compensator");
  CHECK_THROWS_AS(whole.save(dir + "/early.json"), ArgumentError);
  for (std::size_t i = 0; i < x.size(); ++i) {
    want.push_back(whole.push(x[i]));
    if (i + 1 == static_cast<std::size_t>(o.n_min)) whole.save(dir + "/gx.json", "gx");
  }
  Compensator loaded(o);
  loaded.load(dir + "/gx.json", "gx");
  CHECK(loaded.ready());
  std::size_t same = 0;
  for (std::size_t i = static_cast<std::size_t>(o.n_min); i < x.size(); ++i) {
    const double y = loaded.push(x[i]);
    same += y == want[i] ? 1 : 0;
  }
  CHECK(same == x.size() - static_cast<std::size_t>(o.n_min));
  // Under another lane's name: refused.
  Compensator other(o);
  CHECK_THROWS_WITH_AS(other.load(dir + "/gx.json", "gy"), doctest::Contains("not of lane gy"),
                       Error);

  driftflow_options co;
  REQUIRE(driftflow_options_init(&co) == DRIFTFLOW_OK);
  driftflow_compensator* c = nullptr;
  REQUIRE(driftflow_compensator_new(&co, &c) == DRIFTFLOW_OK);
  CHECK(driftflow_compensator_save(c, (dir + "/c.json").c_str(), "gx") == DRIFTFLOW_NOT_READY);
  CHECK(driftflow_compensator_load(c, (dir + "/gx.json").c_str(), "gy") == DRIFTFLOW_BAD_DATA);
  CHECK(driftflow_compensator_load(c, (dir + "/none.json").c_str(), "gx") == DRIFTFLOW_IO_ERROR);
  REQUIRE(driftflow_compensator_load(c, (dir + "/gx.json").c_str(), "gx") == DRIFTFLOW_OK);
  same = 0;
  for (std::size_t i = static_cast<std::size_t>(o.n_min); i < x.size(); ++i) {
    double y = 0;
    REQUIRE(driftflow_compensator_push(c, x[i], &y) == DRIFTFLOW_OK);
    same += y == want[i] ? 1 : 0;
  }
  CHECK(same == x.size() - static_cast<std::size_t>(o.n_min));
  REQUIRE(driftflow_compensator_save(c, (dir + "/c.json").c_str(), nullptr) == DRIFTFLOW_OK);
  CHECK(test::read_file(dir + "/c.json").find("\"lane\": \"compensator\"") != std::string::npos);
  // An output that cannot be written is an I/O error (an empty path was once "internal").
  CHECK(driftflow_compensator_save(c, "", nullptr) == DRIFTFLOW_IO_ERROR);
  CHECK(driftflow_compensator_save(c, dir.c_str(), nullptr) == DRIFTFLOW_IO_ERROR);
  driftflow_compensator_free(c);
}

TEST_CASE("saved model: YAML model: {save, load} in a pipeline of two devices") {
  const std::string dir = test::temp_dir("saved-model-yaml");
  const std::string file = test::kMpu;
  const std::string body =
      "prior: 5000\nsources:\n  - {type: file, device: a, path: '" + file +
      "', time: t_s, columns: [gx_lsb]}\nstages:\n  - {type: outlier_clip}\n  - {type: "
      "normalise}\n  - {type: cc_estimate}\n  - {type: neighbours}\n  - {type: akf}\nsinks:\n"
      "  - {type: csv, path: '" +
      dir + "/{pipeline}.csv'}\n  - {type: report, path: '" + dir + "/{pipeline}'}\n";
  const RunSummary saved = run_pipeline(load_pipeline_text(
      "pipeline: s\nmodel: {save: models}\n" + body, dir + "/s.yaml", dir, builtin_stages()));
  REQUIRE(saved.status == RunSummary::Status::complete);
  CHECK(fs::exists(dir + "/models/a.gx_lsb.model.json"));
  const RunSummary loaded = run_pipeline(load_pipeline_text(
      "pipeline: l\nmodel: {load: models}\n" + body, dir + "/l.yaml", dir, builtin_stages()));
  REQUIRE(loaded.status == RunSummary::Status::complete);
  // Compensated from its first row: the model is fitted before it.
  const std::vector<double> l = test::read_column(dir + "/l.csv", "gx_lsb_comp");
  const std::vector<double> raw = test::read_column(file, "gx_lsb");
  REQUIRE(l.size() == raw.size());
  std::size_t changed = 0;
  for (std::size_t i = 0; i < 5000; ++i) changed += l[i] != raw[i] ? 1 : 0;
  CHECK(changed > 4000);
  CHECK_THROWS_WITH_AS(load_pipeline_text("pipeline: x\nmodel: {keep: m}\n" + body, dir + "/x.yaml",
                                          dir, builtin_stages()),
                       doctest::Contains("model.keep"), PipelineError);
}
