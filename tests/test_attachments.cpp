// LaneModel's typed attachments (attachments.hpp): what a stage publishes for later stages is
// found by its type, and the pipeline hands a plugin's own type from one stage to the next.
#include <memory>
#include <string>

#include <doctest/doctest.h>

#include <driftflow/attachments.hpp>
#include <driftflow/error.hpp>
#include <driftflow/phase_space.hpp>
#include <driftflow/pipeline.hpp>
#include <driftflow/registry.hpp>
#include <driftflow/stage.hpp>

#include "support.hpp"

using namespace driftflow;

namespace {
struct Calibration {
  double offset = 0;
  std::unique_ptr<int> move_only;  // a value that cannot be copied still attaches
};
}  // namespace

TEST_CASE("attachments: a value put is found by its type, and only by it") {
  Attachments a;
  CHECK(a.find<PhaseSpace>() == nullptr);
  a.put(PhaseSpace{.tau = 3, .m = 5, .l = 12});
  REQUIRE(a.find<PhaseSpace>() != nullptr);
  CHECK(a.find<PhaseSpace>()->m == 5);
  CHECK(a.find<Calibration>() == nullptr);
  a.put(PhaseSpace{.tau = 1, .m = 2, .l = 6});  // a later stage replaces it
  CHECK(a.get<PhaseSpace>().tau == 1);
}

TEST_CASE("attachments error: get of a type nobody published names the type") {
  const Attachments a;
  CHECK_THROWS_WITH_AS(a.get<PhaseSpace>(),
                       "no stage before this one published a driftflow::PhaseSpace", Error);
}

TEST_CASE("attachments: take moves an owned value out, once") {
  Attachments a;
  a.put(Calibration{.offset = 2.5, .move_only = std::make_unique<int>(7)});
  std::optional<Calibration> c = a.take<Calibration>();
  REQUIRE(c.has_value());
  CHECK(c->offset == 2.5);
  CHECK(*c->move_only == 7);
  CHECK_FALSE(a.has<Calibration>());
  CHECK_FALSE(a.take<Calibration>().has_value());
}

TEST_CASE("attachments: a lent object is read in place, cannot be taken, and is dropped") {
  Attachments a;
  PhaseSpace mine{.tau = 4, .m = 3, .l = 9};
  a.lend(mine);
  CHECK(a.find<PhaseSpace>() == &mine);
  CHECK_FALSE(a.take<PhaseSpace>().has_value());
  CHECK(a.has<PhaseSpace>());
  a.put(Calibration{.offset = 1, .move_only = nullptr});
  a.drop_lent();
  CHECK_FALSE(a.has<PhaseSpace>());
  CHECK(a.has<Calibration>());  // owned values stay
}

namespace {
// Two stages of one plugin: the first publishes a type of its own on the prior window, the
// second reads it. Before attachments a stage could hand on numbers only (figures).
class PublishOffset final : public LaneStage {
 public:
  void fit(LaneModel& model) override {
    double sum = 0;
    for (double v : model.prior) sum += v;
    model.put(
        Calibration{.offset = sum / static_cast<double>(model.prior.size()), .move_only = nullptr});
  }
  void process(std::span<Sample>, std::uint64_t) override {}
};
class SubtractOffset final : public LaneStage {
 public:
  void fit(LaneModel& model) override { offset_ = model.get<Calibration>().offset; }
  void process(std::span<Sample> samples, std::uint64_t) override {
    for (Sample& s : samples) s.value -= offset_;
  }

 private:
  double offset_ = 0;
};
// x: 500 rows alternating 1 and 3 (the prior, mean 2), then 10 and 20.
void write_steps(const std::string& path) {
  std::string csv = "x\n";
  for (int i = 0; i < 500; ++i) csv += i % 2 == 0 ? "1\n" : "3\n";
  test::write_file(path, csv + "10\n20\n");
}
Registry with_offset_stages() {
  Registry r = builtin_registry();
  StageType publish;
  publish.name = "publish_offset";
  publish.summary = "attaches the prior's mean";
  publish.make_lane = [](const ParamValues&) { return std::make_unique<PublishOffset>(); };
  r.add(publish);
  StageType subtract;
  subtract.name = "subtract_offset";
  subtract.summary = "subtracts the attached mean";
  subtract.make_lane = [](const ParamValues&) { return std::make_unique<SubtractOffset>(); };
  r.add(subtract);
  return r;
}
}  // namespace

TEST_CASE("attachments: a stage reads the type an earlier stage of its lane attached") {
  const std::string dir = test::temp_dir("attach-pipeline");
  write_steps(dir + "/d.csv");
  const Registry r = with_offset_stages();
  const std::string yaml = R"(
pipeline: offsets
prior: 500
sources: [{type: file, path: d.csv, device: dev, time: none}]
stages: [{type: publish_offset}, {type: subtract_offset}]
sinks: [{type: csv, path: out.csv}]
)";
  const RunSummary s = run_pipeline(load_pipeline_text(yaml, dir + "/p.yaml", dir, r));
  REQUIRE(s.status == RunSummary::Status::complete);
  // The prior (1, 3, 1, 3, ...) passes through; after it the prior's mean, 2, is subtracted.
  const auto out = test::lines_of(test::read_file(dir + "/out.csv"));
  REQUIRE(out.size() == 503);
  CHECK(out[1] == "1,1");
  CHECK(out[501] == "10,8");
  CHECK(out[502] == "20,18");
}

TEST_CASE("attachments error: a stage whose type was never attached fails its lane clearly") {
  const std::string dir = test::temp_dir("attach-missing");
  write_steps(dir + "/d.csv");
  const Registry r = with_offset_stages();
  const std::string yaml = R"(
pipeline: offsets
prior: 500
sources: [{type: file, path: d.csv, device: dev, time: none}]
stages: [{type: subtract_offset}]
sinks: [{type: csv, path: out.csv}]
)";
  const RunSummary s = run_pipeline(load_pipeline_text(yaml, dir + "/p.yaml", dir, r));
  CHECK(s.status == RunSummary::Status::failed);
  CHECK(s.error.find("stage subtract_offset: no stage before this one published a ") !=
        std::string::npos);
}
