#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <sstream>

#include <driftflow/error.hpp>
#include <driftflow/params.hpp>

#include "engine/text.hpp"

namespace driftflow {

Error::Error(const std::string& message) : std::runtime_error(message) {}
Error::Error(const std::string& message, std::uint64_t sample)
    : std::runtime_error(message), sample_(sample) {}
Error::~Error() = default;
Interrupted::Interrupted() : Error("interrupted") {}
Interrupted::~Interrupted() = default;
ArgumentError::~ArgumentError() = default;
IoError::~IoError() = default;
OutputError::~OutputError() = default;

ErrorKind error_kind(const std::exception& e) noexcept {
  if (dynamic_cast<const ArgumentError*>(&e)) return ErrorKind::argument;
  if (dynamic_cast<const IoError*>(&e) || dynamic_cast<const OutputError*>(&e)) {
    return ErrorKind::io;
  }
  if (dynamic_cast<const Error*>(&e)) return ErrorKind::data;
  return ErrorKind::internal;
}

void throw_like(const Error& e, const std::string& message) {
  const auto make = [&](auto tag) -> decltype(tag) {
    return e.sample() ? decltype(tag)(message, *e.sample()) : decltype(tag)(message);
  };
  switch (error_kind(e)) {
    case ErrorKind::argument:
      throw make(ArgumentError(""));
    case ErrorKind::io:
      throw make(IoError(""));
    default:
      throw make(Error(""));
  }
}

namespace {

std::string number_text(double v) {
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  std::ostringstream os;
  os.precision(12);
  os << v;
  return os.str();
}

}  // namespace

int choice_index(const ParamSpec& p, std::string_view text) {
  // '-' and '_' are the same in a choice, as in a flag's name: `--method ar1-kf` is ar1_kf.
  const auto same = [](std::string_view a, std::string_view b) {
    if (a.size() != b.size()) return false;
    for (std::size_t i = 0; i < a.size(); ++i) {
      const char x = a[i] == '-' ? '_' : a[i], y = b[i] == '-' ? '_' : b[i];
      if (x != y) return false;
    }
    return true;
  };
  for (std::size_t i = 0; i < p.choices.size(); ++i) {
    if (same(p.choices[i], text)) return static_cast<int>(i);
  }
  return -1;
}

std::string default_text(const ParamSpec& p) {
  switch (p.type) {
    case ParamType::choice:
      return std::string(p.choices[static_cast<std::size_t>(p.default_value)]);
    case ParamType::text:
      return p.required ? "(required)" : std::string(p.default_string);
    case ParamType::text_list:
      return p.required ? "(required)" : "[]";
    default:
      break;
  }
  if (p.required) return "(required)";
  if (p.has_special) return "auto";
  return number_text(p.default_value);
}

std::string type_text(const ParamSpec& p) {
  switch (p.type) {
    case ParamType::integer:
      return "integer";
    case ParamType::real:
      return "number";
    case ParamType::choice:
      return range_text(p);
    case ParamType::text:
      return "text";
    case ParamType::text_list:
      return "list of names";
  }
  return "";
}

std::string range_text(const ParamSpec& p) {
  std::string out;
  if (p.type == ParamType::text) return "text";
  if (p.type == ParamType::text_list) return "a list of names, [a, b, c]";
  if (p.type == ParamType::choice) {
    out = "one of";
    for (std::size_t i = 0; i < p.choices.size(); ++i) {
      out += (i ? ", " : " ");
      out += p.choices[i];
    }
    return out;
  }
  out = p.type == ParamType::integer ? "integer" : "number";
  out += " in [" + number_text(p.min) + ", " + number_text(p.max) + "]";
  if (p.has_special) {
    out += ", or auto (";
    out += p.special_doc;
    out += ")";
  }
  return out;
}

void check_param(const ParamSpec& p, double value) {
  if (p.has_special && value == p.special_value) return;
  std::string what;
  if (!std::isfinite(value)) {
    what = "is not a finite number";
  } else if (p.type == ParamType::integer && value != std::floor(value)) {
    what = "is not an integer";
  } else if (value < p.min || value > p.max) {
    what = "is out of range";
  } else {
    return;
  }
  throw ArgumentError(std::string(p.name) + " = " + number_text(value) + " " + what +
                      ": expected " + range_text(p));
}

void check_given(const ParamSpec& p, double value) {
  if (p.has_special && value == p.special_value) {
    throw ArgumentError(std::string(p.name) + " = " + number_text(value) +
                        " is out of range: expected " + range_text(p));
  }
  check_param(p, value);
}

ParamValue parse_param(const ParamSpec& p, std::string_view text) {
  switch (p.type) {
    case ParamType::text:
      return std::string(text);
    case ParamType::text_list:
      throw ArgumentError("expected a list of names, [a, b, c]");
    case ParamType::choice: {
      const int i = choice_index(p, text);
      if (i < 0) throw ArgumentError("'" + std::string(text) + "' is not " + range_text(p));
      return static_cast<double>(i);
    }
    case ParamType::integer:
    case ParamType::real:
      break;
  }
  if (text == "auto") {
    if (!p.has_special) throw ArgumentError("'auto' is not accepted: expected " + range_text(p));
    return p.special_value;
  }
  // Decimal notation only (no hex, no leading '+' games): strtod would take "0x1F".
  double v = 0;
  std::string_view t = text;
  while (!t.empty() && t.front() == ' ') t.remove_prefix(1);
  while (!t.empty() && t.back() == ' ') t.remove_suffix(1);
  const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
  if (t.empty() || ec != std::errc() || end != t.data() + t.size()) {
    throw ArgumentError("'" + std::string(text) + "' is not a number: expected " + range_text(p));
  }
  try {
    check_given(p, v);
  } catch (const Error& e) {
    // Drop the "name = " prefix: the caller names the parameter.
    const std::string m = e.what();
    const auto at = m.find(" = ");
    throw ArgumentError(at == std::string::npos ? m : m.substr(at + 3));
  }
  return v;
}

ParamValues::ParamValues(std::span<const ParamSpec* const> specs) {
  for (const ParamSpec* p : specs) {
    if (p->required) continue;
    Slot s;
    switch (p->type) {
      case ParamType::text:
        s.value = std::string(p->default_string);
        break;
      case ParamType::text_list:
        s.value = std::vector<std::string>{};
        break;
      case ParamType::choice:
        s.value = p->default_value;
        break;
      default:
        s.value = param_default<double>(*p);
        break;
    }
    slots_.emplace(std::string(p->name), std::move(s));
  }
}

void ParamValues::set(const ParamSpec& p, ParamValue v) {
  slots_[std::string(p.name)] = Slot{std::move(v), true};
}

bool ParamValues::given(const ParamSpec& p) const {
  const auto it = slots_.find(p.name);
  return it != slots_.end() && it->second.given;
}

bool ParamValues::has(const ParamSpec& p) const {
  return slots_.find(p.name) != slots_.end();
}

const ParamValues::Slot& ParamValues::slot(const ParamSpec& p) const {
  const auto it = slots_.find(p.name);
  if (it == slots_.end()) throw ArgumentError("parameter " + std::string(p.name) + " has no value");
  return it->second;
}

double ParamValues::number(const ParamSpec& p) const {
  return std::get<double>(slot(p).value);
}
const std::string& ParamValues::text(const ParamSpec& p) const {
  return std::get<std::string>(slot(p).value);
}
const std::vector<std::string>& ParamValues::list(const ParamSpec& p) const {
  return std::get<std::vector<std::string>>(slot(p).value);
}

std::string ParamValues::describe(const ParamSpec& p) const {
  const auto it = slots_.find(p.name);
  if (it == slots_.end()) return "(unset)";
  const ParamValue& v = it->second.value;
  if (const auto* l = std::get_if<std::vector<std::string>>(&v)) {
    std::string s = "[";
    for (std::size_t i = 0; i < l->size(); ++i) s += (i ? ", " : "") + (*l)[i];
    return s + "]";
  }
  if (const auto* t = std::get_if<std::string>(&v)) return *t;
  const double d = std::get<double>(v);
  if (p.type == ParamType::choice) return std::string(p.choices[static_cast<std::size_t>(d)]);
  if (p.has_special && d == p.special_value) return "auto";
  return number_text(d);
}

void check_declaration(const ParamSpec& p) {
  const auto plain = [](std::string_view name) {
    return !name.empty() && std::all_of(name.begin(), name.end(), [](char c) {
      return std::isalnum(static_cast<unsigned char>(c)) || c == '_';
    });
  };
  if (!p.alias.empty() && (!plain(p.alias) || p.alias == p.name)) {
    throw ArgumentError("parameter " + excerpt(p.name) + ": its alias '" + excerpt(p.alias) +
                        "' is not a plain name different from it");
  }
  if (!plain(p.name)) {
    throw ArgumentError(
        "a parameter named '" + excerpt(p.name) +
        "': a name is letters, digits and '_' (it is a YAML key and a command-line flag)");
  }
  const std::string what = "parameter " + std::string(p.name);
  switch (p.type) {
    case ParamType::integer:
    case ParamType::real: {
      if (!std::isfinite(p.min) || !std::isfinite(p.max) || !(p.min <= p.max)) {
        throw ArgumentError(what + ": its bounds [" + number_text(p.min) + ", " +
                            number_text(p.max) + "] are not finite with min <= max");
      }
      if (!std::isfinite(p.default_value) || (p.has_special && !std::isfinite(p.special_value))) {
        throw ArgumentError(what + ": its default is not a finite number");
      }
      if (p.has_special && p.special_value >= p.min && p.special_value <= p.max) {
        throw ArgumentError(what + ": its special value " + number_text(p.special_value) +
                            " is inside [" + number_text(p.min) + ", " + number_text(p.max) +
                            "]: a number written there could not be told from 'auto'");
      }
      const bool inside = p.default_value >= p.min && p.default_value <= p.max;
      // With a special value, that is the default (param_default()).
      const bool special = p.has_special;
      if (!inside && !special && !p.required) {
        throw ArgumentError(what + ": its default " + number_text(p.default_value) +
                            " is outside [" + number_text(p.min) + ", " + number_text(p.max) + "]");
      }
      return;
    }
    case ParamType::choice: {
      if (p.choices.empty()) throw ArgumentError(what + ": a choice with no choices");
      for (std::size_t i = 0; i < p.choices.size(); ++i) {
        if (p.choices[i].empty())
          throw ArgumentError(what + ": choice " + std::to_string(i) + " is empty");
        for (std::size_t k = 0; k < i; ++k) {
          if (p.choices[k] == p.choices[i]) {
            throw ArgumentError(what + ": the choice '" + excerpt(p.choices[i]) +
                                "' is there twice");
          }
        }
      }
      const double d = p.default_value;
      if (!(d >= 0 && d < static_cast<double>(p.choices.size()) && d == std::floor(d))) {
        throw ArgumentError(what + ": its default " + number_text(d) +
                            " is not the index of a choice (0 to " +
                            std::to_string(p.choices.size() - 1) + ")");
      }
      return;
    }
    case ParamType::text:
    case ParamType::text_list:
      return;
  }
  throw ArgumentError(what + ": its type (" + std::to_string(static_cast<int>(p.type)) +
                      ") is none of integer, real, choice, text, text_list");
}

}  // namespace driftflow
