// Parameter declarations: the one place where a tunable value gets its name, type, unit, range,
// default and one-line doc. Option structs take their defaults from these declarations, the
// command-line tool builds its flags and `--help` from them, and the parameter checks below
// read their ranges from them, so a value is never described twice.
//
// Threading: everything here is immutable data or a pure function; safe from any thread.
// Lifetime: declarations are constexpr objects with static storage.
#pragma once

#include <map>
#include <span>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace driftflow {

// text: a string (a path, a name); text_list: a list of strings (column names).
enum class ParamType { integer, real, choice, text, text_list };

struct ParamSpec {
  std::string_view name;  // as written in YAML; on the command line with '-' for '_'
  ParamType type;
  std::string_view unit = {};  // "" when dimensionless
  double min = 0;              // inclusive lower bound (integer, real)
  double max = 0;              // inclusive upper bound (integer, real)
  double default_value = 0;    // integer/real: the value; choice: index into `choices`
  std::span<const std::string_view> choices = {};  // choice only; index = enum value
  std::string_view doc = {};                       // one line, no trailing period
  // A value outside [min, max] with a meaning of its own ("0 = estimate"); `has_special` false
  // when there is none. The special value is also what the option structs hold by default.
  bool has_special = false;
  double special_value = 0;
  std::string_view special_doc = {};
  // text: the default ("" = none); text_list: empty is the default.
  std::string_view default_string = {};
  // The value must be given (no default).
  bool required = false;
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

// Checks a declaration itself, as a plugin hands it over: a plain name ([A-Za-z0-9_]), a known
// type, finite bounds with min <= max and the default inside them (unless there is a special
// value, which is then the default, or the value is required), and for a choice at least one
// choice, each non-empty and different, with the default one of them. Throws driftflow::Error
// naming the parameter. Everything that reads declarations (validation, help, docs) relies on this
// holding.
void check_declaration(const ParamSpec& p);

// The name of the type as written in messages and docs ("integer", "one of a, b", "list of
// names").
std::string type_text(const ParamSpec& p);

// A parameter's value: a number (integer, real, or the index of a choice), a text, or a list.
using ParamValue = std::variant<double, std::string, std::vector<std::string>>;

// Parses a text as a value of `p` (a number, "auto" for the special value, a choice name, the
// text itself), checked against the declaration. Throws driftflow::Error with a message that
// does not name the parameter (the caller knows where the text came from).
ParamValue parse_param(const ParamSpec& p, std::string_view text);

// The values of one stage's parameters, every declared parameter present (given or default).
// Typed getters take the declaration, so a name cannot be misspelt between the two.
//
// Threading: read-only after filling; safe to read from any thread.
class ParamValues {
 public:
  // Fills every parameter of `specs` with its default; required ones stay unset.
  explicit ParamValues(std::span<const ParamSpec* const> specs = {});
  void set(const ParamSpec& p, ParamValue v);
  // A number (an integer, a real, or the index of a choice).
  void set(const ParamSpec& p, double v) { set(p, ParamValue(v)); }
  bool given(const ParamSpec& p) const;  // set explicitly, not by default
  bool has(const ParamSpec& p) const;    // set or defaulted

  double number(const ParamSpec& p) const;
  int integer(const ParamSpec& p) const { return static_cast<int>(number(p)); }
  int choice(const ParamSpec& p) const { return static_cast<int>(number(p)); }
  template <class Enum>
  Enum choice_as(const ParamSpec& p) const {
    return static_cast<Enum>(choice(p));
  }
  const std::string& text(const ParamSpec& p) const;
  const std::vector<std::string>& list(const ParamSpec& p) const;
  // The value as it would be written in YAML ("auto", "paper", "[a, b]").
  std::string describe(const ParamSpec& p) const;

 private:
  struct Slot {
    ParamValue value;
    bool given = false;
  };
  const Slot& slot(const ParamSpec& p) const;
  std::map<std::string, Slot, std::less<>> slots_;
};

}  // namespace driftflow
