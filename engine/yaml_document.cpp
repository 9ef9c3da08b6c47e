#include "engine/yaml_document.hpp"

#include <algorithm>
#include <sstream>

#include <yaml-cpp/eventhandler.h>

#include <driftflow/pipeline.hpp>

namespace driftflow {

namespace {

// Parser events for counting documents, nothing more.
class IgnoreEvents final : public YAML::EventHandler {
 public:
  void OnDocumentStart(const YAML::Mark&) override {}
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark&, YAML::anchor_t) override {}
  void OnAlias(const YAML::Mark&, YAML::anchor_t) override {}
  void OnScalar(const YAML::Mark&, const std::string&, YAML::anchor_t,
                const std::string&) override {}
  void OnSequenceStart(const YAML::Mark&, const std::string&, YAML::anchor_t,
                       YAML::EmitterStyle::value) override {}
  void OnSequenceEnd() override {}
  void OnMapStart(const YAML::Mark&, const std::string&, YAML::anchor_t,
                  YAML::EmitterStyle::value) override {}
  void OnMapEnd() override {}
};

// Blank lines, comments and document markers only.
bool only_comments(const std::string& text) {
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    const std::size_t a = line.find_first_not_of(" \t\r");
    if (a == std::string::npos || line[a] == '#') continue;
    const std::string rest = line.substr(a, line.find_last_not_of(" \t\r") + 1 - a);
    if (rest == "---" || rest == "...") continue;
    return false;
  }
  return true;
}

}  // namespace

YAML::Node read_one_document(const std::string& text, const std::string& name) {
  YAML::Node root;
  try {
    // Not YAML::LoadAll: in yaml-cpp 0.7 it loops for ever, its memory growing, on some invalid
    // input (a file holding only ",": jbeder/yaml-cpp#1040, fixed upstream after 0.7 by #1319).
    // The first document is loaded alone, and the parser is asked for a second one only once.
    root = YAML::Load(text);
    std::istringstream in(text);
    YAML::Parser parser(in);
    IgnoreEvents ignore;
    if (root && !root.IsNull() && parser.HandleNextDocument(ignore) &&
        parser.HandleNextDocument(ignore)) {
      throw PipelineError({name +
                           ": the file holds more than one YAML document (separated by ---); a "
                           "pipeline is one"});
    }
  } catch (const YAML::ParserException& e) {
    throw PipelineError({name + ":" + std::to_string(e.mark.line + 1) + ":" +
                         std::to_string(e.mark.column + 1) + ": not valid YAML: " + e.msg});
  }
  if (!root || root.IsNull()) {
    // yaml-cpp 0.7 reads some invalid text (",") as an empty document: say which it was.
    throw PipelineError(
        {name + (only_comments(text) ? ": the file is empty"
                                     : ": not valid YAML: no value could be read from it")});
  }
  return root;
}

std::vector<YamlEntry> yaml_entries(const YAML::Node& n, const StageType& t,
                                    const std::string& path) {
  auto is_param = [&](const std::string& k) {
    return std::any_of(t.params.begin(), t.params.end(),
                       [&](const ParamSpec* p) { return p->name == k || p->alias == k; });
  };
  std::vector<YamlEntry> out;
  for (auto it = n.begin(); it != n.end(); ++it) {
    const std::string key = it->first.Scalar();
    const bool group = it->second.IsMap() && !is_param(key) &&
                       std::any_of(t.params.begin(), t.params.end(), [&](const ParamSpec* p) {
                         return p->name.substr(0, key.size() + 1) == key + "_";
                       });
    if (!group) {
      out.push_back({it->first, it->second, key, path + "." + key});
      continue;
    }
    for (auto sub = it->second.begin(); sub != it->second.end(); ++sub) {
      const std::string k = key + "_" + sub->first.Scalar();
      out.push_back({sub->first, sub->second, k, path + "." + key + "." + sub->first.Scalar()});
    }
  }
  return out;
}

}  // namespace driftflow
