// Plugins as a user meets them: found by path or name, refused with a reason for each failure
// mode, their stages used from YAML like built-in ones, and named when they fail while running.
#include <cstdlib>
#include <filesystem>
#include <string>

#include <doctest/doctest.h>

#include <driftflow/pipeline.hpp>
#include <driftflow/plugin.hpp>
#include <driftflow/registry.hpp>

#include "support.hpp"

using namespace driftflow;
namespace fs = std::filesystem;

namespace {

const std::string plugin_dir = test::built::test_plugin_dir;
std::string test_plugin(const std::string& name) {
  return plugin_dir + "/libtest_plugin_" + name + ".so";
}

// The message of the PluginError that loading `name` into a fresh registry throws.
std::string refusal(const std::string& name, Registry r = builtin_registry()) {
  try {
    load_plugin(r, name);
  } catch (const PluginError& e) {
    return e.what();
  }
  return "";
}

// Sets an environment variable for one scope.
class EnvVar {
 public:
  EnvVar(const char* name, const std::string& value) : name_(name) {
    if (const char* old = std::getenv(name)) old_ = old;
    ::setenv(name, value.c_str(), 1);
  }
  ~EnvVar() {
    if (old_) {
      ::setenv(name_, old_->c_str(), 1);
    } else {
      ::unsetenv(name_);
    }
  }

 private:
  const char* name_;
  std::optional<std::string> old_;
};

}  // namespace

TEST_CASE("plugin: loaded by path, its stages carry its name, version and path") {
  Registry r = builtin_registry();
  const PluginInfo info = load_plugin(r, test_plugin("alpha"));
  CHECK(info.name == "alpha");
  CHECK(info.version == "1.0.0");
  CHECK(info.stages == std::vector<std::string>{"test.same", "test.throws_alpha"});
  const StageType* t = r.find(StageKind::lane, "test.throws_alpha");
  REQUIRE(t);
  CHECK(t->origin == "plugin alpha 1.0.0, " + fs::canonical(test_plugin("alpha")).string());
  // Loading the same library again into the same registry adds nothing and is no error.
  CHECK_NOTHROW(load_plugin(r, test_plugin("alpha")));
}

TEST_CASE("plugin: a bare name is looked up in DRIFTFLOW_PLUGIN_PATH, lib<name>.so too") {
  EnvVar env("DRIFTFLOW_PLUGIN_PATH", "/nonexistent-folder:" + plugin_dir);
  Registry r = builtin_registry();
  CHECK(load_plugin(r, "libtest_plugin_alpha.so").name == "alpha");
  Registry r2 = builtin_registry();
  CHECK(load_plugin(r2, "test_plugin_beta").name == "beta");
}

TEST_CASE("plugin error: not found lists every path searched") {
  EnvVar env("DRIFTFLOW_PLUGIN_PATH", "/nonexistent-a:/nonexistent-b");
  const std::string e = refusal("libacme.so");
  CHECK(e.find("plugin 'libacme.so' not found; looked for /nonexistent-a/libacme.so, "
               "/nonexistent-b/libacme.so, " +
               (installed_plugin_dir() / "libacme.so").string()) == 0);
  const std::string by_path = refusal("./nowhere/libacme.so");
  CHECK(by_path == "plugin './nowhere/libacme.so' not found; looked for ./nowhere/libacme.so");
}

TEST_CASE("plugin error: a shared library without the entry point is not a driftflow plugin") {
  const std::string path = fs::canonical(plugin_dir + "/libtest_plugin_no_entry.so").string();
  CHECK(refusal(path) ==
        path + ": not a driftflow plugin: it exports no driftflow_plugin_entry function");
}

TEST_CASE("plugin error: a file that is no shared library is not a driftflow plugin") {
  const std::string dir = test::temp_dir("plugin-text");
  test::write_file(dir + "/libfake.so", "this is text\n");
  const std::string e = refusal(dir + "/libfake.so");
  CHECK(e.find(dir + "/libfake.so: not a driftflow plugin: not a shared library (") == 0);
}

TEST_CASE("plugin error: another ABI major version is refused before anything is called") {
  // The plugin's register_stages traps: reaching it would end this test program.
  const std::string path = fs::canonical(plugin_dir + "/libtest_plugin_bad_abi.so").string();
  CHECK(refusal(path) == path +
                             ": built for plugin ABI 99, this driftflow has ABI 1 (the major "
                             "versions must be equal): rebuild it against this driftflow");
}

TEST_CASE("plugin error: a stage name already registered names both libraries") {
  Registry r = builtin_registry();
  load_plugin(r, test_plugin("alpha"));
  const std::string a = fs::canonical(test_plugin("alpha")).string();
  const std::string b = fs::canonical(test_plugin("beta")).string();
  CHECK(refusal(b, r) ==
        b +
            ": stage type 'test.same' of plugin beta 1.0.0 is already registered by plugin alpha "
            "1.0.0, " +
            a);
  // The refused plugin added nothing, not even its other stage.
  CHECK(r.find(StageKind::lane, "test.throws_beta") == nullptr);
}

TEST_CASE("plugin: a YAML pipeline names its plugins and uses their stages like built-in ones") {
  const std::string dir = test::temp_dir("plugin-yaml");
  test::write_file(dir + "/d.csv", "t_s,x\n0,1\n");
  const std::string yaml = "pipeline: p\nprior: 500\nplugins: [\"" + test_plugin("alpha") +
                           "\"]\nsources: [{type: file, path: d.csv}]\n"
                           "stages: [{type: test.throws_alpha, at: 10, kind: std}]\n"
                           "sinks: [{type: csv, path: o.csv}]\n";
  const PipelineSpec spec = load_pipeline_text(yaml, dir + "/p.yaml", dir, builtin_stages());
  REQUIRE(spec.plugins.size() == 1);
  REQUIRE(spec.stages.size() == 1);
  CHECK(spec.stages[0].type->name == "test.throws_alpha");
  CHECK(spec.stages[0].values.describe(*spec.stages[0].type->params[1]) == "std");
  // The caller's registry is left as it was.
  CHECK(builtin_stages().find(StageKind::lane, "test.throws_alpha") == nullptr);
}

TEST_CASE("plugin error: YAML validation of a plugin's stage is as strict as for built-in ones") {
  const std::string dir = test::temp_dir("plugin-yaml-bad");
  test::write_file(dir + "/p.yaml", "pipeline: p\nplugins: [\"" + test_plugin("alpha") +
                                        "\", libnothere.so]\nsources: [{type: file, path: "
                                        "d.csv}]\nstages: [{type: test.throws_alpha, at: -1, "
                                        "kinds: std}]\nsinks: [{type: csv, path: o.csv}]\n");
  const test::Run r = test::driftflow("run '" + dir + "/p.yaml'");
  CHECK(r.status == 2);
  CHECK(r.err.find(dir + "/p.yaml:2:") != std::string::npos);
  CHECK(r.err.find("plugins[1]: plugin 'libnothere.so' not found; looked for ") !=
        std::string::npos);
  CHECK(r.err.find("stages[0].at: -1 is out of range: expected integer in [0, 1000000000]") !=
        std::string::npos);
  CHECK(r.err.find("stages[0].kinds: unknown key 'kinds'") != std::string::npos);
}

TEST_CASE("plugin error: a stage that throws while running names the plugin, lane and sample") {
  const std::string dir = test::temp_dir("plugin-throws");
  std::string csv = "t_s,x\n";
  for (int i = 0; i < 4000; ++i) csv += std::to_string(i) + "," + std::to_string(i % 7) + "\n";
  test::write_file(dir + "/d.csv", csv);
  const std::string lib = fs::canonical(test_plugin("alpha")).string();
  for (const char* kind : {"error", "std", "other"}) {
    CAPTURE(kind);
    test::write_file(dir + "/p.yaml", "pipeline: p\nprior: 500\nchunk_rows: 1000\nplugins: [\"" +
                                          test_plugin("alpha") +
                                          "\"]\nsources: [{type: file, path: d.csv, device: dev}]\n"
                                          "stages: [{type: test.throws_alpha, at: 3000, kind: " +
                                          std::string(kind) +
                                          "}]\nsinks: [{type: csv, path: o.csv}]\n");
    const test::Run r = test::driftflow("run '" + dir + "/p.yaml' --quiet");
    const std::string stage =
        "lane dev.x: stage test.throws_alpha (plugin alpha 1.0.0, " + lib + ")";
    if (std::string(kind) == "error") {
      CHECK(r.status == 2);  // a fault the stage found in the data
      CHECK(r.err.find(stage + ": the test stage gives up (sample 3000, line 3002)") !=
            std::string::npos);
    } else if (std::string(kind) == "std") {
      CHECK(r.status == 1);
      CHECK(r.err.find(stage + ": the test stage ran out of something (in samples 3000 to 3999)") !=
            std::string::npos);
    } else {
      CHECK(r.status == 1);
      CHECK(r.err.find(stage + ": threw something that is not a std::exception (in samples 3000 to "
                               "3999)") != std::string::npos);
    }
  }
}

TEST_CASE(
    "plugin: driftflow stages lists plugin stages with their origin, and says what it skipped") {
  const std::string dir = test::temp_dir("plugin-list");
  fs::copy_file(test_plugin("alpha"), dir + "/libalpha.so");
  fs::copy_file(plugin_dir + "/libtest_plugin_bad_abi.so", dir + "/libbad.so");
  const test::Run r = test::driftflow("stages", "DRIFTFLOW_PLUGIN_PATH='" + dir + "'");
  CHECK(r.status == 0);
  CHECK(r.out.find("test.throws_alpha") != std::string::npos);
  CHECK(r.out.find("[plugin alpha 1.0.0, " + fs::canonical(dir + "/libalpha.so").string() + "]") !=
        std::string::npos);
  // The example plugin installed beside the library is found without any setting.
  CHECK(r.out.find("despike.median") != std::string::npos);
  CHECK(r.err.find("driftflow: skipped " + fs::canonical(dir + "/libbad.so").string() +
                   ": built for plugin ABI 99,") != std::string::npos);
  const test::Run one =
      test::driftflow("stages test.throws_alpha", "DRIFTFLOW_PLUGIN_PATH='" + dir + "'");
  CHECK(one.status == 0);
  CHECK(one.out.find("plugins: [libalpha.so]") != std::string::npos);
}

TEST_CASE("plugin: an unknown stage type that an installed plugin has says which to name") {
  const std::string dir = test::temp_dir("plugin-hint");
  test::write_file(dir + "/p.yaml",
                   "pipeline: p\nsources: [{type: file, path: d.csv}]\n"
                   "stages: [{type: despike.median}]\nsinks: [{type: csv, path: o.csv}]\n");
  const test::Run r = test::driftflow("run '" + dir + "/p.yaml'");
  CHECK(r.status == 2);
  CHECK(r.err.find("stages[0].type: unknown stage type 'despike.median': the installed plugin "
                   "despike ") != std::string::npos);
  CHECK(r.err.find("name it under plugins: [libdespike.so]") != std::string::npos);
}

TEST_CASE("plugin: despike_paper.yaml gives the paper pipeline's outputs on the clean recording") {
  // The shipped recording has no glitch 6 sigma from its median, so the despike stage changes
  // no sample and the outputs are those of mpu6050_paper.yaml, bit for bit.
  const std::string out = test::temp_dir("despike-paper");
  for (const char* p : {"mpu6050_paper.yaml", "despike_paper.yaml"}) {
    const test::Run r = test::driftflow("run '" + test::repo(std::string("pipelines/") + p) +
                                        "' --quiet --out '" + out + "'");
    REQUIRE_MESSAGE(r.status == 0, r.err);
  }
  const auto a = test::read_csv(out + "/out/mpu6050-paper/mpu0.csv");
  const auto b = test::read_csv(out + "/out/despike-paper/mpu0.csv");
  REQUIRE(a.size() == 7);
  CHECK(a == b);
}

TEST_CASE("plugin error: a stage type without its factory is refused when it registers") {
  const std::string path = fs::canonical(test_plugin("no_factory")).string();
  CHECK(refusal(path) == path +
                             ": plugin no_factory 1.0.0 could not register its stages: stage type "
                             "'test.no_factory' has no factory for its kind (make_lane is empty)");
}

TEST_CASE("plugin error: a factory that makes nothing is named before the run starts") {
  const std::string dir = test::temp_dir("plugin-null");
  test::write_file(dir + "/d.csv", "t_s,x\n0,1\n");
  test::write_file(dir + "/p.yaml", "pipeline: p\nprior: 500\nplugins: [\"" +
                                        test_plugin("null_factory") +
                                        "\"]\nsources: [{type: file, path: d.csv}]\n"
                                        "stages: [{type: test.null_factory}]\n"
                                        "sinks: [{type: csv, path: o.csv}]\n");
  const test::Run r = test::driftflow("run '" + dir + "/p.yaml'");
  CHECK(r.status == 2);
  CHECK(r.err.find("stages[0]: stage test.null_factory (plugin null_factory 1.0.0, ") !=
        std::string::npos);
  CHECK(r.err.find("): its factory made nothing") != std::string::npos);
  CHECK_FALSE(fs::exists(dir + "/o.csv"));
}
