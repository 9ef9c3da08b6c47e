// Fuzz target: loading a plugin's manifest (register_plugin: the ABI versions, name, version,
// register_stages, and the stage types and parameter declarations it registers), as a plugin's
// driftflow_plugin_info reaches the loader, without a shared library around it.
//
// The input builds the manifest: versions, strings (or null pointers), and what register_stages
// does: the stage types it adds (names, kinds, factories, parameters with bounds, defaults,
// special values and choices) or the failure it reports (its reason may fill the buffer without
// a terminating NUL). Invariants, beyond "no crash, no sanitizer report": a refusal is a
// PluginError; an accepted plugin's declarations all pass check_declaration(), its types are
// found in the registry, and a pipeline using a lane type with its defaults validates without
// any exception other than PipelineError.
#include <cmath>
#include <cstring>
#include <deque>
#include <filesystem>
#include <limits>
#include <string>
#include <unistd.h>
#include <vector>

#include <driftflow/error.hpp>
#include <driftflow/pipeline.hpp>
#include <driftflow/plugin.hpp>
#include <driftflow/registry.hpp>
#include <driftflow/stage.hpp>

#include "engine/plugin_manifest.hpp"
#include "fuzz_input.hpp"

using namespace driftflow;

namespace {

class PassThrough final : public LaneStage {
 public:
  void fit(LaneModel&) override {}
  void process(std::span<Sample>, std::uint64_t) override {}
};

// Storage the declarations point into; lives for one input.
struct Manifest {
  fuzz::FuzzInput* in = nullptr;
  bool fail = false;
  std::deque<std::string> strings;
  std::deque<std::vector<std::string_view>> choices;
  std::deque<ParamSpec> params;
};
Manifest* current = nullptr;

double number(fuzz::FuzzInput& in) {
  static const double values[] = {0,
                                  1,
                                  -1,
                                  0.5,
                                  2,
                                  5,
                                  3000,
                                  1e300,
                                  -1e300,
                                  1e-300,
                                  4.2e9,
                                  -7,
                                  std::numeric_limits<double>::infinity(),
                                  -std::numeric_limits<double>::infinity(),
                                  std::numeric_limits<double>::quiet_NaN(),
                                  1e15};
  return values[in.byte() % (sizeof values / sizeof values[0])];
}

std::string_view keep(Manifest& m, std::string s) {
  m.strings.push_back(std::move(s));
  return m.strings.back();
}

void add_types(PluginRegistrar& r) {
  Manifest& m = *current;
  fuzz::FuzzInput& in = *m.in;
  const int types = in.byte() % 5;
  for (int t = 0; t < types; ++t) {
    StageType type;
    type.name = in.text(24);
    type.kind = static_cast<StageKind>(in.byte() % 3);
    type.summary = in.text(16);
    const std::uint8_t flags = in.byte();
    if (flags & 1) {
      type.make_lane = [](const ParamValues&) { return std::make_unique<PassThrough>(); };
    }
    if (flags & 2) {
      type.make_source = [](const ParamValues&, const SourceContext&) -> std::unique_ptr<Source> {
        return nullptr;
      };
    }
    if (flags & 4) {
      type.make_sink = [](const ParamValues&, const SinkContext&) -> std::unique_ptr<Sink> {
        return nullptr;
      };
    }
    const int n = in.byte() % 4;
    for (int k = 0; k < n; ++k) {
      if (in.byte() % 16 == 0) {
        type.params.push_back(nullptr);
        continue;
      }
      ParamSpec p{.name = keep(m, in.text(16)), .type = static_cast<ParamType>(in.byte() % 6)};
      p.unit = keep(m, in.text(8));
      p.min = number(in);
      p.max = number(in);
      p.default_value = number(in);
      const std::uint8_t f = in.byte();
      p.has_special = f & 1;
      p.special_value = number(in);
      p.required = f & 2;
      p.default_string = keep(m, in.text(8));
      std::vector<std::string_view> c;
      for (int i = in.byte() % 4; i > 0; --i) c.push_back(keep(m, in.text(8)));
      m.choices.push_back(std::move(c));
      p.choices = m.choices.back();
      p.doc = keep(m, in.text(16));
      m.params.push_back(p);
      type.params.push_back(&m.params.back());
    }
    r.add(std::move(type));
  }
}

int register_stages(driftflow_registrar* registrar, char* error, std::size_t error_size) {
  Manifest& m = *current;
  if (m.fail) {
    // A reason of any length, NUL-terminated or not.
    const std::string why = m.in->text(2 * error_size);
    std::memcpy(error, why.data(), std::min(why.size(), error_size));
    if (why.size() < error_size) error[why.size()] = '\0';
    return 1;
  }
  try {
    PluginRegistrar r(registrar);
    add_types(r);
    return 0;
  } catch (const std::exception& e) {
    std::snprintf(error, error_size, "%s", e.what());
    return 1;
  }
}

const std::filesystem::path& base_dir() {
  static const std::filesystem::path dir =
      fuzz::folder_with_csv("driftflow-fuzz-plugin", "t_s,x\n0,1\n0.01,1.5\n");
  return dir;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  fuzz::FuzzInput in(data, size);
  Manifest m;
  m.in = &in;
  current = &m;
  const std::uint8_t major = in.byte(), minor = in.byte(), flags = in.byte();
  const std::string name = in.text(32), version = in.text(16), description = in.text(64);
  m.fail = flags & 16;
  driftflow_plugin_info info{};
  info.abi_major = major % 4 == 3 ? major : DRIFTFLOW_PLUGIN_ABI_MAJOR;
  info.abi_minor = minor % 4 == 3 ? minor : DRIFTFLOW_PLUGIN_ABI_MINOR;
  info.name = flags & 1 ? nullptr : name.c_str();
  info.version = flags & 2 ? nullptr : version.c_str();
  info.description = flags & 4 ? nullptr : description.c_str();
  info.register_stages = flags & 8 ? nullptr : register_stages;
  const driftflow_plugin_info* given = flags & 32 && flags & 64 ? nullptr : &info;

  Registry registry = builtin_stages();
  PluginInfo loaded;
  try {
    loaded = register_plugin(registry, given, "/fuzz/libfuzz.so");
  } catch (const PluginError&) {
    current = nullptr;
    return 0;  // refused, with its reason
  } catch (const std::exception& e) {
    fuzz::broken(std::string("a refusal that is not a PluginError: ") + e.what());
  }
  for (const std::string& s : loaded.stages) {
    bool found = false;
    for (const StageType* t : registry.all()) {
      if (t->name != s || t->origin != loaded.origin()) continue;
      found = true;
      for (const ParamSpec* p : t->params) {
        try {
          check_declaration(*p);
        } catch (const Error& e) {
          fuzz::broken(std::string("an accepted declaration fails its check: ") + e.what());
        }
        // What `driftflow stages` and the docs read of it.
        (void)default_text(*p);
        (void)range_text(*p);
        (void)type_text(*p);
      }
      if (t->kind != StageKind::lane) continue;
      const std::string yaml =
          "pipeline: p\nprior: 500\nsources: [{type: file, path: d.csv}]\nstages: [{type: '" +
          t->name + "'}]\nsinks: []\n";
      try {
        (void)load_pipeline_text(yaml, "fuzz.yaml", base_dir(), registry);
      } catch (const PipelineError&) {
        // e.g. a required parameter not given
      } catch (const std::exception& e) {
        fuzz::broken(std::string("validating a plugin stage threw: ") + e.what());
      }
    }
    if (!found) fuzz::broken("an accepted stage is not in the registry: " + s);
  }
  current = nullptr;
  return 0;
}
