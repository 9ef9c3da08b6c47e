// Parameter declarations: the one place where a tunable value gets its name, type, unit, range,
// default and one-line doc. Option structs take their defaults from these declarations, the
// command-line tool builds its flags and `--help` from them, and the parameter checks below
// read their ranges from them, so a value is never described twice.
//
// Threading: everything here is immutable data or a pure function; safe from any thread.
// Lifetime: declarations are constexpr objects with static storage.
#pragma once

#include <cmath>
#include <limits>
#include <map>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <variant>
#include <vector>

#include <driftflow/export.h>

DRIFTFLOW_API_BEGIN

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
  // A value outside [min, max] with a meaning of its own ("0 = estimate"), written "auto";
  // `has_special` false when there is none. The special value is also what the option structs
  // hold by default. Outside the range, so that no number a user writes can mean it.
  bool has_special = false;
  double special_value = 0;
  std::string_view special_doc = {};
  // text: the default ("" = none); text_list: empty is the default.
  std::string_view default_string = {};
  // The value must be given (no default).
  bool required = false;
  // An older name, still accepted in YAML and on the command line ("" when none).
  std::string_view alias = {};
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

// Index of `text` among the choices of `p` (with - and _ alike), or -1.
int choice_index(const ParamSpec& p, std::string_view text);

// The default as text ("5000", "auto", "paper"), for help texts and docs.
std::string default_text(const ParamSpec& p);

// The accepted values as text ("integer in [2, 5], or 0 = estimate").
std::string range_text(const ParamSpec& p);

// Checks a value of an integer or real parameter against its declaration; throws
// driftflow::Error naming the parameter when it is out of range or not an integer. The special
// value passes: option structs hold it for "auto".
void check_param(const ParamSpec& p, double value);
// As check_param, for a number a user wrote (YAML, a flag, a keyword): the special value lies
// outside the range and is spelt "auto", so as a number it is out of range too (`tau: 0` is not
// `tau: auto`).
void check_given(const ParamSpec& p, double value);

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

// Where the value of a field is read from: a stage's ParamValues (values_source()), the
// tool's flags, ... `number`: an integer, a real or a choice's index; `text`: a text parameter.
class ParamSource {
 public:
  virtual double number(const ParamSpec& p) const = 0;
  virtual std::string text(const ParamSpec& p) const = 0;

 protected:
  ~ParamSource() = default;
};

// A declaration tied to the field it fills in an options struct T, so that the field is named
// once: GNU Radio 4 annotates a block's members with their name, doc, unit and limits and
// reflection does the rest; C++20 has no reflection, so the member pointer names the field
// and param_field() makes the three functions every list of fields needs. A field is an int,
// a double, an enum (a choice, by index) or a type made from and shown as text (a rule's name).
template <class T>
struct ParamField {
  const ParamSpec* spec = nullptr;
  void (*read)(T& to, const ParamSource& from) = nullptr;
  void (*write)(const T& from, ParamValues& to) = nullptr;
  // The field as a number: its value, a choice's index; NaN for a text.
  double (*number)(const T& from) = nullptr;
};

namespace detail {
template <class M>
struct member_of;
template <class T, class V>
struct member_of<V T::*> {
  using owner = T;
  using value = V;
};
}  // namespace detail

template <const ParamSpec& Spec, auto Member>
constexpr ParamField<typename detail::member_of<decltype(Member)>::owner> param_field() {
  using T = typename detail::member_of<decltype(Member)>::owner;
  using V = typename detail::member_of<decltype(Member)>::value;
  ParamField<T> f;
  f.spec = &Spec;
  f.read = [](T& to, const ParamSource& from) {
    if constexpr (std::is_enum_v<V>) {
      to.*Member = static_cast<V>(static_cast<int>(from.number(Spec)));
    } else if constexpr (std::is_same_v<V, int>) {
      to.*Member = static_cast<int>(from.number(Spec));
    } else if constexpr (std::is_same_v<V, double>) {
      to.*Member = from.number(Spec);
    } else {
      to.*Member = V(from.text(Spec));
    }
  };
  f.write = [](const T& from, ParamValues& to) {
    if constexpr (std::is_enum_v<V> || std::is_arithmetic_v<V>) {
      to.set(Spec, static_cast<double>(from.*Member));
    } else {
      to.set(Spec, ParamValue(std::string((from.*Member).str())));
    }
  };
  f.number = [](const T& from) {
    if constexpr (std::is_arithmetic_v<V> || std::is_enum_v<V>) {
      return static_cast<double>(from.*Member);
    } else {
      return std::numeric_limits<double>::quiet_NaN();
    }
  };
  return f;
}

// Every field of `fields` from `from`, into `to`.
template <class T>
void read_fields(std::span<const ParamField<T>> fields, T& to, const ParamSource& from) {
  for (const ParamField<T>& f : fields) f.read(to, from);
}
// Every field of `fields` from `from`, set in `to`.
template <class T>
void write_fields(std::span<const ParamField<T>> fields, const T& from, ParamValues& to) {
  for (const ParamField<T>& f : fields) f.write(from, to);
}
// check_param() on every number among `fields` (a choice or a text is checked where it is
// read). A negative value of a parameter whose special value is negative is that special
// value ("negative = auto", as the options structs say) and passes.
template <class T>
void check_fields(std::span<const ParamField<T>> fields, const T& o) {
  for (const ParamField<T>& f : fields) {
    if (f.spec->type == ParamType::choice || f.spec->type == ParamType::text) continue;
    const double v = f.number(o);
    if (f.spec->has_special && f.spec->special_value < 0 && v < 0) continue;
    check_param(*f.spec, v);
  }
}

// A stage's values as a ParamSource.
class ValuesSource final : public ParamSource {
 public:
  explicit ValuesSource(const ParamValues& v) : v_(v) {}
  double number(const ParamSpec& p) const override { return v_.number(p); }
  std::string text(const ParamSpec& p) const override { return v_.text(p); }

 private:
  const ParamValues& v_;
};

}  // namespace driftflow

DRIFTFLOW_API_END
