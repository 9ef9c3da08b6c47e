// A file source that stands for many files: a path with a glob (`logs/dot_*.csv`) or a manifest
// (a text file of paths, one a line), one source per file in that order (a glob's sorted), each
// a device named by its file's stem. So a fleet of thousands of recordings is one pipeline, and
// driftflow.dask.run() spreads its sources over machines. Internal to the engine.
//
// Threading: reads the file system; no shared state. Lifetime: plain values.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <driftflow/pipeline.hpp>

namespace driftflow {

// What is wrong with the entry: the key it is about ("path", "device", "manifest") and why.
struct SourceListProblem {
  std::string key;
  std::string message;
};

// The sources `c` (a file source) stands for: itself for a plain path, else one per file;
// `problem` is set (and nothing returned) for a glob without a match, an empty or unreadable
// manifest, or a device name given with either (each file is its own device).
std::vector<StageConfig> expand_file_sources(const StageConfig& c,
                                             const std::filesystem::path& base_dir,
                                             std::optional<SourceListProblem>& problem);

}  // namespace driftflow
