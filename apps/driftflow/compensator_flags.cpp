// The compensator's flags of `driftflow filter` and `driftflow motion`.
#include "compensator_flags.hpp"

#include <algorithm>

#include <driftflow/error.hpp>
#include <driftflow/registry.hpp>

namespace driftflow::cli {

// The filter's flags, one per field of CompensatorOptions, each from its declaration and named
// by option_name() (the clip's `apply` is --clip-apply); the akf's own parameters follow the
// phase space's (l), where --help has always listed them.
void add_compensator_flags(ParamFlags& f, CLI::App& app) {
  for (const ParamField<CompensatorOptions>& c : compensator_fields) {
    std::string flag(option_name(*c.spec));
    std::replace(flag.begin(), flag.end(), '_', '-');
    f.add(app, *c.spec, flag);
    if (c.spec == &neighbour_params::l) {
      for (const ParamField<AkfParams>& p : akf_fields) f.add(app, *p.spec);
    }
  }
}

namespace {

// The flags as a ParamSource for the akf's fields; its one text parameter is the adaptive
// rule's name, checked against the rules known (ParamFlags::rule).
class FlagsSource final : public ParamSource {
 public:
  explicit FlagsSource(const ParamFlags& f) : f_(f) {}
  double number(const ParamSpec& p) const override {
    return p.type == ParamType::choice ? f_.choice(p) : f_.number(p);
  }
  std::string text(const ParamSpec& p) const override { return f_.rule(p); }

 private:
  const ParamFlags& f_;
};

}  // namespace

CompensatorOptions compensator_options(const ParamFlags& f) {
  CompensatorOptions o;
  read_fields<CompensatorOptions>(compensator_fields, o, FlagsSource(f));
  read_fields<AkfParams>(akf_fields, o, FlagsSource(f));
  // A t_max given that cannot work is refused; without one, the default is lowered to what
  // --n-min allows (the cc_estimate stage does it, and its warning says so).
  if (o.method == Method::akf_psr && (o.tau == 0 || o.m == 0) && f.given(cc_params::t_max)) {
    check_cc_fits(o.n_min, o.t_max);
  }
  // The rules between options are written once, in validate() and check_read(); their
  // messages begin with the option ("l = 3 must be ...", "motion_gate is a parameter of ..."),
  // said here as the flag ("--l 3 must be ...", "--motion-gate is a parameter of ...").
  try {
    validate(o);
    check_read(o, [&](const ParamSpec& p) { return f.given(p); });
  } catch (const Error& e) {
    const std::string what = e.what();
    const std::size_t eq = what.find(" = "), sp = what.find(' ');
    if (eq != std::string::npos && eq == sp) {
      const std::string flag = f.flag_named(what.substr(0, eq));
      if (!flag.empty()) throw Error(flag + " " + what.substr(eq + 3));
    } else if (sp != std::string::npos) {
      const std::string flag = f.flag_named(what.substr(0, sp));
      if (!flag.empty()) throw Error(flag + what.substr(sp));
    }
    throw;
  }
  return o;
}

}  // namespace driftflow::cli
