#include <cmath>
#include <sstream>

#include <driftflow/error.hpp>
#include <driftflow/params.hpp>

namespace driftflow {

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
  for (std::size_t i = 0; i < p.choices.size(); ++i) {
    if (p.choices[i] == text) return static_cast<int>(i);
  }
  return -1;
}

std::string default_text(const ParamSpec& p) {
  if (p.type == ParamType::choice) {
    return std::string(p.choices[static_cast<std::size_t>(p.default_value)]);
  }
  if (p.has_special) return "auto";
  return number_text(p.default_value);
}

std::string range_text(const ParamSpec& p) {
  std::string out;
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
  throw Error(std::string(p.name) + " = " + number_text(value) + " " + what + ": expected " +
              range_text(p));
}

}  // namespace driftflow
