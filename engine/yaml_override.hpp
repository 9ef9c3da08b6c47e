// `driftflow run --set KEY.PATH=VALUE`: one change of a pipeline's YAML tree before it is
// checked. Internal to the library (engine/pipeline_yaml.cpp).
//
// Threading: a pure function of its arguments (it changes `root`).
#pragma once

#include <string>

#include <yaml-cpp/yaml.h>

namespace driftflow {

// Applies "a.b[2].c=value" to the YAML tree; returns the canonical path ("b[2].c", indices
// written plainly). Throws PipelineError with what is wrong with the setting.
std::string apply_override(YAML::Node root, const std::string& setting);

}  // namespace driftflow
