// A pipeline file's text as one YAML document, with the error a user can act on: the file,
// line and column of a syntax error; an empty file; more than one document. Internal to the
// library (engine/pipeline_yaml.cpp). Also the keys of an entry, with groups spelt out.
//
// Threading: a pure function of its arguments.
#pragma once

#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include <driftflow/registry.hpp>

namespace driftflow {

// The document's root, never null. Throws PipelineError naming `name`.
YAML::Node read_one_document(const std::string& text, const std::string& name);

// One key of an entry with its value. A map under a key that is no parameter, where the
// type has parameters named <key>_<name>, stands for those: `tls: {ca: x}` is `tls_ca: x`.
struct YamlEntry {
  YAML::Node first, second;
  std::string key, path;
};
std::vector<YamlEntry> yaml_entries(const YAML::Node& n, const StageType& t,
                                    const std::string& path);

}  // namespace driftflow
