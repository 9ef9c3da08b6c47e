// A stage type described from its declarations, as `driftflow stages` shows it: each
// parameter's doc line, the adaptive rules a stage can choose, a YAML line to start from, and
// the whole as JSON (`driftflow stages --json`, the Python package's stages()). Internal to
// the library; the tool and the Python package use it.
//
// Threading: pure functions of the declarations (rules_of() reads the rule registry, which is
// filled before any command runs). Lifetime: plain values.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include <driftflow/export.h>
#include <driftflow/registry.hpp>

DRIFTFLOW_INTERNAL_BEGIN

namespace driftflow {

// A parameter's doc line: with what auto means, and the older name it still accepts.
std::string doc_of(const ParamSpec& p);

// A YAML entry with the type's defaults, e.g. "- {type: akf, transition: paper, ...}".
std::string example(const StageType& t);

// The rules a stage with `adaptive` can choose (the akf stage), as "name (origin): summary".
std::vector<std::string> rules_of(const StageType& t);

// {"name", "kind" (source, stage or sink), "origin", "summary", "details", "example",
// "rules", "params": [{"name", "type", "unit", "accepts", "default", "doc", "min", "max",
// "choices", "auto", "required", "alias"}]}: "accepts", "default" and "doc" are the texts of
// the table `driftflow stages NAME` prints; "min" and "max" are null for a parameter that is
// not a number, "auto" what auto means (null when it is not accepted).
nlohmann::json stage_json(const StageType& t);
// Every type of the registry, in its order.
nlohmann::json stages_json(const Registry& r);

}  // namespace driftflow

DRIFTFLOW_INTERNAL_END
