#include "engine/yaml_override.hpp"

#include <algorithm>
#include <limits>

#include <driftflow/pipeline.hpp>

namespace driftflow {

std::string apply_override(YAML::Node root, const std::string& setting) {
  const auto eq = setting.find('=');
  if (eq == std::string::npos || eq == 0) {
    throw PipelineError({"--set " + setting + ": expected key.path=value"});
  }
  const std::string path = setting.substr(0, eq);
  YAML::Node value;
  try {
    value = YAML::Load(setting.substr(eq + 1));
  } catch (const YAML::Exception& e) {
    throw PipelineError({"--set " + path + ": the value is not YAML: " + e.msg});
  }
  YAML::Node cur;
  cur.reset(root);
  std::string done;
  std::size_t i = 0;
  while (i < path.size()) {
    std::size_t j = path.find_first_of(".[", i);
    if (j == std::string::npos) j = path.size();
    const std::string key = path.substr(i, j - i);
    if (key.empty()) throw PipelineError({"--set " + path + ": an empty key"});
    const bool last = j == path.size();
    done += (done.empty() ? "" : ".") + key;
    if (!cur.IsMap() && cur.IsDefined() && !cur.IsNull()) {
      throw PipelineError(
          {"--set " + path + ": '" + done + "' is inside a value that is not a map"});
    }
    if (last) {
      cur[key] = value;
      return done;  // the path with its indices written plainly
    }
    YAML::Node next = cur[key];
    i = j;
    while (i < path.size() && path[i] == '[') {
      const std::size_t close = path.find(']', i);
      if (close == std::string::npos)
        throw PipelineError({"--set " + path + ": a '[' without ']'"});
      const std::string digits = path.substr(i + 1, close - i - 1);
      if (digits.empty() || !std::all_of(digits.begin(), digits.end(), ::isdigit)) {
        throw PipelineError({"--set " + path + ": '[" + digits + "]' is not an index"});
      }
      // Read by hand, saturating: std::stoul throws out_of_range on 30 digits, and no
      // sequence has that many entries anyway.
      std::size_t k = 0;
      for (const char c : digits) {
        const std::size_t d = static_cast<std::size_t>(c - '0');
        k = k > (std::numeric_limits<std::size_t>::max() - d) / 10
                ? std::numeric_limits<std::size_t>::max()
                : k * 10 + d;
      }
      if (!next.IsSequence() || k >= next.size()) {
        throw PipelineError({"--set " + path + ": " + done + " has " +
                             std::to_string(next.IsSequence() ? next.size() : 0) + " entries"});
      }
      // stages[01] is stages[1]. Appended piece by piece: GCC 12 warns (-Wrestrict, a false
      // positive) on a chained operator+ here.
      done += '[';
      done += std::to_string(k);
      done += ']';
      YAML::Node element = next[k];
      next.reset(element);
      i = close + 1;
    }
    if (i < path.size()) {
      if (path[i] != '.') throw PipelineError({"--set " + path + ": expected '.' after ']'"});
      ++i;
      if (i == path.size()) throw PipelineError({"--set " + path + ": an empty key at the end"});
    } else {
      // The path ended with an index: replace that element.
      next = value;
      return done;
    }
    cur.reset(next);
  }
  return path;
}

}  // namespace driftflow
