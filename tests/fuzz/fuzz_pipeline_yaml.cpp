// Fuzz target: the YAML pipeline loader and validator (load_pipeline_text with the built-in
// stages), as a user's pipeline file reaches it.
//
// Input: the YAML text; a first line "--set KEY=VALUE" is an override, as `driftflow run --set`
// gives it. Invariants, beyond "no crash, no sanitizer report": what is refused is refused with
// PipelineError (or driftflow::Error), never another exception (a YAML or standard library one
// escaping), and every problem is a non-empty line that names the file. Pipelines that name
// plugins are skipped (loading them would run code the input names).
#include <filesystem>
#include <string>
#include <unistd.h>
#include <vector>

#include <driftflow/error.hpp>
#include <driftflow/pipeline.hpp>
#include <driftflow/registry.hpp>

#include "fuzz_input.hpp"

using namespace driftflow;

namespace {

// A folder with one small CSV, d.csv, so that pipelines naming it get past the input check.
const std::filesystem::path& base_dir() {
  static const std::filesystem::path dir =
      fuzz::folder_with_csv("driftflow-fuzz-yaml", "t_s,x,y\n0,1,2\n0.01,1.5,2.5\n");
  return dir;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string text(reinterpret_cast<const char*>(data), size);
  std::vector<std::string> overrides;
  if (text.rfind("--set ", 0) == 0) {
    const std::size_t nl = text.find('\n');
    overrides.push_back(text.substr(6, nl == std::string::npos ? std::string::npos : nl - 6));
    text = nl == std::string::npos ? "" : text.substr(nl + 1);
  }
  // A pipeline's plugins would be loaded, that is dlopen()ed by the path the input gives: not
  // what a fuzz target should do. The plugin list is left out (the plugin manifest has a target
  // of its own).
  if (text.find("plug") != std::string::npos) return 0;
  try {
    const PipelineSpec spec =
        load_pipeline_text(text, "fuzz.yaml", base_dir(), builtin_stages(), overrides);
    if (spec.sources.empty()) fuzz::broken("a pipeline without sources was accepted");
  } catch (const PipelineError& e) {
    if (e.problems().empty()) fuzz::broken("a PipelineError without problems");
    for (const std::string& p : e.problems()) {
      if (p.empty() || p.find('\n') != std::string::npos) {
        fuzz::broken("a problem that is not one line: '" + p + "'");
      }
      if (p.find("fuzz.yaml") == std::string::npos && p.find("--set") == std::string::npos) {
        fuzz::broken("a problem that names neither the file nor the setting: " + p);
      }
    }
  } catch (const Error& e) {
    // A refusal with its reason.
  } catch (const std::exception& e) {
    fuzz::broken(std::string("an exception that is no refusal escaped: ") + e.what());
  }
  return 0;
}
