#include <algorithm>
#include <cctype>

#include <driftflow/error.hpp>
#include <driftflow/registry.hpp>

#include "engine/text.hpp"

namespace driftflow {

std::string_view yaml_word(StageKind kind) {
  switch (kind) {
    case StageKind::source:
      return "source";
    case StageKind::lane:
      return "stage";
    case StageKind::sink:
      return "sink";
  }
  return "";
}

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (a[i - 1] != b[j - 1])});
    }
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

void check_plain_name(std::string_view name, std::string_view what) {
  const bool plain =
      !name.empty() && name != "." && name != ".." &&
      std::all_of(name.begin(), name.end(), [](char c) {
        return std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '.';
      });
  if (!plain) {
    throw Error("'" + excerpt(name) + "' cannot be " + std::string(what) +
                ": use letters, digits, '-', '_' and '.' (it names files and folders)");
  }
}

void Registry::add(StageType type) {
  if (const StageType* old = find(type.kind, type.name)) {
    throw Error(std::string(yaml_word(type.kind)) + " type '" + type.name + "' from " +
                type.origin + " is already registered by " + old->origin);
  }
  types_.push_back(std::move(type));
}

void Registry::add_params(StageKind kind, std::string_view name,
                          const std::vector<const ParamSpec*>& params, const std::string& origin) {
  StageType* type = nullptr;
  for (StageType& t : types_)
    if (t.kind == kind && t.name == name) type = &t;
  if (!type) {
    throw Error(origin + " adds parameters to " + std::string(yaml_word(kind)) + " type '" +
                std::string(name) + "', which is not registered");
  }
  for (const ParamSpec* p : params) {
    bool there = false;
    for (const ParamSpec* have : type->params) {
      if (have == p)
        there = true;
      else if (have->name == p->name) {
        throw Error(origin + " adds parameter " + std::string(p->name) + " to " +
                    std::string(yaml_word(kind)) + " type '" + type->name +
                    "', which has a parameter of that name");
      }
    }
    if (!there) type->params.push_back(p);
  }
}

const StageType* Registry::find(StageKind kind, std::string_view name) const {
  for (const StageType& t : types_) {
    if (t.kind == kind && t.name == name) return &t;
  }
  return nullptr;
}

std::vector<const StageType*> Registry::all() const {
  std::vector<const StageType*> out;
  for (const StageType& t : types_) out.push_back(&t);
  std::stable_sort(out.begin(), out.end(), [](const StageType* a, const StageType* b) {
    return a->kind != b->kind ? a->kind < b->kind : a->name < b->name;
  });
  return out;
}

std::vector<std::string> Registry::nearest(StageKind kind, std::string_view name,
                                           std::size_t count) const {
  std::vector<std::pair<std::size_t, std::string>> scored;
  for (const StageType& t : types_) {
    if (t.kind == kind) scored.emplace_back(edit_distance(name, t.name), t.name);
  }
  std::sort(scored.begin(), scored.end());
  std::vector<std::string> out;
  for (std::size_t i = 0; i < scored.size() && i < count; ++i) out.push_back(scored[i].second);
  return out;
}

}  // namespace driftflow
