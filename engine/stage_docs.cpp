#include "engine/stage_docs.hpp"

#include <algorithm>
#include <filesystem>

#include <driftflow/adaptive_rule.hpp>
#include <driftflow/akf_psr.hpp>

namespace driftflow {

std::string doc_of(const ParamSpec& p) {
  std::string doc(p.doc);
  if (p.has_special && p.type != ParamType::choice) doc += "; auto: " + std::string(p.special_doc);
  if (!p.alias.empty()) doc += "; also accepted as " + std::string(p.alias);
  return doc;
}

std::string example(const StageType& t) {
  std::string s = "- {type: " + t.name;
  for (const ParamSpec* p : t.params) {
    if (rule_declaring(*p)) continue;  // valid only with its rule, which is not the default
    std::string v;
    if (p->required) {
      v = p->type == ParamType::text_list ? "[...]" : "...";
    } else if (p->type == ParamType::text_list) {
      continue;  // an empty default list is not written
    } else if (p->type == ParamType::text) {
      if (p->default_string.empty()) continue;
      v.append("\"").append(p->default_string).append("\"");  // (GCC 12: -Wrestrict on +)
    } else {
      v = default_text(*p);
    }
    s.append(", ").append(p->name).append(": ").append(v);
  }
  return s + "}";
}

std::vector<std::string> rules_of(const StageType& t) {
  std::vector<std::string> out;
  if (std::none_of(t.params.begin(), t.params.end(),
                   [](const ParamSpec* p) { return is_rule_choice(*p); }))
    return out;
  for (const RuleType* r : rule_types()) {
    std::string origin = r->origin;
    if (const auto comma = origin.find(", "); origin != "built-in" && comma != std::string::npos) {
      // "plugin NAME VERSION, PATH": the file name is what a pipeline names.
      const std::string file = std::filesystem::path(origin.substr(comma + 2)).filename().string();
      origin.replace(comma, std::string::npos, ", `" + file + "` under plugins:");
    }
    out.push_back(r->name + " (" + origin + "): " + r->summary);
  }
  return out;
}

namespace {

const char* type_name(ParamType t) {
  switch (t) {
    case ParamType::integer:
      return "integer";
    case ParamType::real:
      return "real";
    case ParamType::choice:
      return "choice";
    case ParamType::text:
      return "text";
    case ParamType::text_list:
      return "text_list";
  }
  return "?";
}

}  // namespace

nlohmann::json stage_json(const StageType& t) {
  nlohmann::json params = nlohmann::json::array();
  for (const ParamSpec* p : t.params) {
    const bool number = p->type == ParamType::integer || p->type == ParamType::real;
    nlohmann::json choices = nlohmann::json::array();
    for (std::string_view c : p->choices) choices.push_back(std::string(c));
    params.push_back(
        {{"name", std::string(p->name)},
         {"type", type_name(p->type)},
         {"unit", std::string(p->unit)},
         {"accepts", range_text(*p)},
         {"default", default_text(*p)},
         {"doc", doc_of(*p)},
         {"min", number ? nlohmann::json(p->min) : nlohmann::json()},
         {"max", number ? nlohmann::json(p->max) : nlohmann::json()},
         {"choices", choices},
         {"auto", p->has_special ? nlohmann::json(std::string(p->special_doc)) : nlohmann::json()},
         {"required", p->required},
         {"alias", std::string(p->alias)}});
  }
  return {{"name", t.name},       {"kind", std::string(yaml_word(t.kind))},
          {"origin", t.origin},   {"summary", t.summary},
          {"details", t.details}, {"example", example(t)},
          {"rules", rules_of(t)}, {"params", params}};
}

nlohmann::json stages_json(const Registry& r) {
  nlohmann::json out = nlohmann::json::array();
  for (const StageType* t : r.all()) out.push_back(stage_json(*t));
  return out;
}

}  // namespace driftflow
