// Parameter declarations: the one place where a tunable value gets its name, type, unit, range,
// default and one-line doc. Option structs take their defaults from these declarations, the
// command-line tool builds its flags and `--help` from them, and the parameter checks below
// read their ranges from them, so a value is never described twice.
//
// Threading: everything here is immutable data or a pure function; safe from any thread.
// Lifetime: declarations are constexpr objects with static storage.
#pragma once

#include <span>
#include <string>
#include <string_view>

namespace driftflow {

enum class ParamType { integer, real, choice };

struct ParamSpec {
  std::string_view name;  // as written in YAML; on the command line with '-' for '_'
  ParamType type;
  std::string_view unit;  // "" when dimensionless
  double min;             // inclusive lower bound (integer, real)
  double max;             // inclusive upper bound (integer, real)
  double default_value;   // integer/real: the value; choice: index into `choices`
  std::span<const std::string_view> choices;  // choice only; index = enum value
  std::string_view doc;                       // one line, no trailing period
  // A value outside [min, max] with a meaning of its own ("0 = estimate"); `has_special` false
  // when there is none. The special value is also what the option structs hold by default.
  bool has_special = false;
  double special_value = 0;
  std::string_view special_doc = {};
};

// The default of an integer or real parameter as the option structs store it.
template <class T>
constexpr T param_default(const ParamSpec& p) {
  return p.has_special ? static_cast<T>(p.special_value) : static_cast<T>(p.default_value);
}

// The default of a choice parameter as its enum.
template <class Enum>
constexpr Enum choice_default(const ParamSpec& p) {
  return static_cast<Enum>(static_cast<int>(p.default_value));
}

// The name of an enum value of a choice parameter.
template <class Enum>
constexpr std::string_view choice_name(const ParamSpec& p, Enum e) {
  return p.choices[static_cast<std::size_t>(e)];
}

// Index of `text` among the choices of `p`, or -1.
int choice_index(const ParamSpec& p, std::string_view text);

// The default as text ("5000", "auto", "paper"), for help texts and docs.
std::string default_text(const ParamSpec& p);

// The accepted values as text ("integer in [2, 5], or 0 = estimate").
std::string range_text(const ParamSpec& p);

// Checks a value of an integer or real parameter against its declaration; throws
// driftflow::Error naming the parameter when it is out of range or not an integer.
void check_param(const ParamSpec& p, double value);

}  // namespace driftflow
