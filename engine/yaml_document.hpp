// A pipeline file's text as one YAML document, with the error a user can act on: the file,
// line and column of a syntax error; an empty file; more than one document. Internal to the
// library (engine/pipeline_yaml.cpp).
//
// Threading: a pure function of its arguments.
#pragma once

#include <string>

#include <yaml-cpp/yaml.h>

namespace driftflow {

// The document's root, never null. Throws PipelineError naming `name`.
YAML::Node read_one_document(const std::string& text, const std::string& name);

}  // namespace driftflow
