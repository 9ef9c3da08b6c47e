#include "py_options.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include <driftflow/akf_psr.hpp>
#include <driftflow/error.hpp>

#include "py_errors.hpp"

namespace py = pybind11;

namespace driftflow::python {

namespace {

// The Python value as a ParamValue for set_option(), which checks it against its declaration.
ParamValue plain_value(const std::string& name, py::handle v) {
  if (PyBool_Check(v.ptr())) {
    raise_argument(name + ": expected a number or a name, not True or False");
  }
  if (py::isinstance<py::str>(v)) return v.cast<std::string>();
  if (PyNumber_Check(v.ptr()) && !py::isinstance<py::str>(v)) {
    const double d = PyFloat_AsDouble(v.ptr());
    if (d == -1.0 && PyErr_Occurred()) throw py::error_already_set();
    return d;
  }
  raise_argument(name + ": expected a number or a name, not " +
                 py::str(py::type::of(v).attr("__name__")).cast<std::string>());
}

bool is_default(const ParamSpec& p, const ParamValue& v) {
  if (const auto* t = std::get_if<std::string>(&v))
    return p.type == ParamType::text && *t == p.default_string;
  const double d = std::get<double>(v);
  return p.type == ParamType::choice ? d == p.default_value : d == param_default<double>(p);
}

}  // namespace

ParamValue param_value(const ParamSpec& p, py::handle v, std::string_view keyword) {
  const std::string name(keyword.empty() ? p.name : keyword);
  if (p.type == ParamType::text_list) {
    if (py::isinstance<py::str>(v) || !py::isinstance<py::sequence>(v)) {
      raise_argument(name + ": expected a list of names");
    }
    std::vector<std::string> out;
    for (py::handle item : v) {
      if (!py::isinstance<py::str>(item)) raise_argument(name + ": expected a list of names");
      out.push_back(item.cast<std::string>());
    }
    return out;
  }
  ParamValue value = plain_value(name, v);
  try {
    if (const auto* text = std::get_if<std::string>(&value)) {
      // A text parameter takes it as it is; a choice or a number parses it as YAML would.
      if (p.type == ParamType::text) return value;
      return parse_param(p, *text);
    }
    const double d = std::get<double>(value);
    if (p.type == ParamType::text) raise_argument(name + ": expected a text, not a number");
    if (p.type == ParamType::choice) {
      if (!(d >= 0 && d < static_cast<double>(p.choices.size()) && d == std::floor(d))) {
        throw ArgumentError(range_text(p) + " expected");
      }
      return d;
    }
    check_given(p, d);
    return d;
  } catch (const Error& e) {
    const std::string what = e.what();
    // check_param() names the parameter already; parse_param() does not.
    raise_argument(what.rfind(name + " ", 0) == 0 ? what : name + ": " + what);
  }
}

void take_params(py::dict& kwargs, std::span<const ParamSpec* const> specs, ParamValues& values) {
  for (const ParamSpec* p : specs) {
    for (const std::string_view name : {p->name, p->alias}) {
      const py::str key{std::string(name)};
      if (name.empty() || !kwargs.contains(key)) continue;
      const py::object v = kwargs[key];
      if (PyDict_DelItem(kwargs.ptr(), key.ptr()) != 0) throw py::error_already_set();
      if (!v.is_none()) values.set(*p, param_value(*p, v));
    }
  }
}

CompensatorOptions compensator_options(const py::dict& kwargs) {
  CompensatorOptions o;
  std::vector<const ParamSpec*> given;
  for (const auto& [key, v] : kwargs) {
    if (v.is_none()) continue;
    const std::string name = py::str(key).cast<std::string>();
    // Checked as a flag is, not as the library's option structs take it: a special value
    // written as a number (tau=0, r=-1) is out of range, "auto" means it; an integer option
    // takes no fraction, and a number too large for it is named as given.
    const ParamSpec& p = option_spec(name);
    const ParamValue value = param_value(p, v, name);
    set_option(o, name, value);
    // One given at its default changes nothing, so that Compensator(**c.options) makes c's
    // configuration again, though its dict holds every option.
    if (!is_default(p, value)) given.push_back(&p);
  }
  validate(o);
  check_read(o, [&](const ParamSpec& p) {
    return std::find(given.begin(), given.end(), &p) != given.end();
  });
  return o;
}

namespace {

template <class T>
void put_fields(std::span<const ParamField<T>> fields, const T& o, py::dict& out) {
  for (const ParamField<T>& f : fields) {
    const ParamSpec& p = *f.spec;
    ParamValues one(std::span<const ParamSpec* const>(&f.spec, 1));
    f.write(o, one);
    const py::str key{std::string(option_name(p))};
    switch (p.type) {
      case ParamType::choice:
        out[key] = std::string(p.choices[static_cast<std::size_t>(one.choice(p))]);
        break;
      case ParamType::integer:
      case ParamType::real: {
        // The special value by its word, as a keyword takes it ("auto"; 0 is out of range).
        const double d = one.number(p);
        if (p.has_special && (d == p.special_value || (p.special_value < 0 && d < 0))) {
          out[key] = "auto";
        } else if (p.type == ParamType::integer) {
          out[key] = static_cast<long long>(d);
        } else {
          out[key] = d;
        }
        break;
      }
      case ParamType::text:
        out[key] = one.text(p);
        break;
      case ParamType::text_list:
        out[key] = one.list(p);
        break;
    }
  }
}

}  // namespace

py::dict options_dict(const CompensatorOptions& o) {
  py::dict out;
  put_fields<CompensatorOptions>(compensator_fields, o, out);
  put_fields<AkfParams>(akf_fields, o, out);
  return out;
}

}  // namespace driftflow::python
