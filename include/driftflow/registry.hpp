// The registry of stage types: every source, lane stage and sink a pipeline can name, with its
// parameter declarations, a one-line summary, where it comes from, and a factory. YAML
// validation, `driftflow stages` and the generated reference all read from it.
//
// Threading: fill a registry from one thread, then read it from any number. Lifetime: the
// StageType objects live as long as their registry; pointers to them stay valid while entries
// are added.
#pragma once

#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include <driftflow/export.h>
#include <driftflow/params.hpp>
#include <driftflow/stage.hpp>

DRIFTFLOW_API_BEGIN

namespace driftflow {

class Source;
class Sink;
struct SourceContext;
struct SinkContext;

// source: makes lanes from a file or a device; lane: one step of every lane; sink: takes the
// lanes' outputs.
enum class StageKind { source, lane, sink };
// The word a pipeline's YAML and its messages use for a type of this kind: "source", "stage"
// (a lane stage is one of the pipeline's `stages:`) or "sink".
std::string_view yaml_word(StageKind kind);
[[deprecated(
    "named yaml_word since 0.2: it gives \"stage\" for StageKind::lane")]] inline std::string_view
kind_name(StageKind kind) {
  return yaml_word(kind);
}

// What a stage's check may look at besides its own values.
struct StageCheck {
  std::uint64_t n_min = 0;          // the pipeline's prior window
  std::vector<std::string> before;  // the lane stages before this one, by type name, in order
  // Their values, in the same order (empty for an entry in error). (Last, so that the members
  // before it keep their places for plugins built earlier.)
  std::vector<ParamValues> before_values;
};

struct StageType {
  std::string name;  // as written in YAML `type:`
  StageKind kind = StageKind::lane;
  std::string summary;  // one line
  std::string details;  // a paragraph for `driftflow stages NAME`; may be empty
  std::vector<const ParamSpec*> params;
  std::string origin = "built-in";  // or the plugin's path and version
  // Checks the parameter values against each other, the pipeline's prior window and the lane
  // stages before this one, before anything runs. Throws driftflow::Error.
  std::function<void(const ParamValues&, const StageCheck&)> check;
  // The factory of the kind; the others stay empty.
  std::function<std::unique_ptr<LaneStage>(const ParamValues&)> make_lane;
  std::function<std::unique_ptr<Source>(const ParamValues&, const SourceContext&)> make_source;
  std::function<std::unique_ptr<Sink>(const ParamValues&, const SinkContext&)> make_sink;
  // A sink only, may be empty: the lane stage type this sink compares each lane's output with
  // ("ar1_kf" for the report's AR(1) baseline), or "" for none. The engine runs that stage on
  // every lane as a branch beside the lane's own stages, on the raw values, and hands its
  // output to every sink in Sample::baseline (StageRunner::branch).
  std::function<std::string(const ParamValues&)> lane_branch;
};

class Registry {
 public:
  // Adds a type. Throws driftflow::Error when the kind already has a type of that name, naming
  // both origins.
  void add(StageType type);
  const StageType* find(StageKind kind, std::string_view name) const;
  // Adds parameters to a type that is there (a plugin's adaptive rule adds its own to the akf
  // stage); one already there (the same declaration) is skipped. Throws driftflow::Error when
  // the type is missing or another parameter has the name.
  void add_params(StageKind kind, std::string_view name,
                  const std::vector<const ParamSpec*>& params, const std::string& origin);
  // Every type, sources first, then lane stages, then sinks, each by name.
  std::vector<const StageType*> all() const;
  // Up to `count` names of the kind closest to `name` (edit distance), for "did you mean".
  std::vector<std::string> nearest(StageKind kind, std::string_view name,
                                   std::size_t count = 3) const;

 private:
  std::deque<StageType> types_;
};

// A registry holding every built-in stage type.
Registry builtin_registry();
// One such registry for the whole program, made on first use (thread-safe).
const Registry& builtin_stages();

// Edit distance between two names, for suggestions.
std::size_t edit_distance(std::string_view a, std::string_view b);

// Names that become file and folder names ({pipeline}, {device}): letters, digits, '-', '_'
// and '.', not empty, not "." or "..". Throws driftflow::Error saying what `what` must be.
void check_plain_name(std::string_view name, std::string_view what);

}  // namespace driftflow

DRIFTFLOW_API_END
