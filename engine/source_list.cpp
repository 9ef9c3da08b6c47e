#include "engine/source_list.hpp"

#include <fstream>
#include <glob.h>

#include "engine/text.hpp"
#include "source_file/file_source.hpp"

namespace driftflow {

namespace {

std::filesystem::path under(const std::filesystem::path& base, const std::string& p) {
  const std::filesystem::path path(p);
  return path.is_relative() && !base.empty() ? base / path : path;
}

// The paths a manifest lists, relative ones against the manifest's folder: one a line, blank
// lines and lines starting with '#' skipped, spaces at either end trimmed.
std::optional<std::vector<std::string>> read_manifest(const std::filesystem::path& file,
                                                      std::string& why) {
  std::ifstream in(file);
  if (!in) {
    why = "cannot open the manifest " + file.string();
    return std::nullopt;
  }
  std::vector<std::string> out;
  std::string line;
  while (std::getline(in, line)) {
    const auto a = line.find_first_not_of(" \t\r");
    if (a == std::string::npos || line[a] == '#') continue;
    const auto b = line.find_last_not_of(" \t\r");
    out.push_back(under(file.parent_path(), line.substr(a, b - a + 1)).string());
  }
  if (out.empty()) why = "the manifest " + file.string() + " lists no file";
  return out;
}

}  // namespace

std::vector<StageConfig> expand_file_sources(const StageConfig& c,
                                             const std::filesystem::path& base_dir,
                                             std::optional<SourceListProblem>& problem) {
  const bool manifest = c.values.given(file_params::manifest);
  const std::string pattern = c.values.text(file_params::path);
  if (!manifest && pattern.find_first_of("*?[") == std::string::npos) return {c};
  if (c.values.given(file_params::device)) {
    problem = {"device", std::string("a ") + (manifest ? "manifest" : "path with a glob") +
                             " is one device per file, named by its stem: leave device out"};
    return {};
  }
  std::vector<std::string> files;
  if (manifest) {
    std::string why;
    const auto listed = read_manifest(under(base_dir, c.values.text(file_params::manifest)), why);
    if (!listed || listed->empty()) {
      problem = {"manifest", why};
      return {};
    }
    files = *listed;
  } else {
    glob_t g{};
    const int rc = ::glob(under(base_dir, pattern).c_str(), 0, nullptr, &g);
    files.assign(g.gl_pathv, g.gl_pathv + (rc == 0 ? g.gl_pathc : 0));
    ::globfree(&g);
    if (files.empty()) {
      problem = {"path", "no file matches '" + excerpt(pattern) + "'"};
      return {};
    }
  }
  std::vector<StageConfig> out;
  for (const std::string& f : files) {  // glob() sorts them; a manifest keeps its order
    StageConfig one = c;
    one.values.set(file_params::path, f);
    one.where = c.where + " (" + f + ")";
    out.push_back(std::move(one));
  }
  return out;
}

}  // namespace driftflow
