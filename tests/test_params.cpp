// Parameter declarations: defaults, ranges and texts come from one place.
#include <cmath>

#include <doctest/doctest.h>

#include <driftflow/compensator.hpp>
#include <driftflow/error.hpp>
#include <driftflow/registry.hpp>

using namespace driftflow;

TEST_CASE("option defaults are the declared defaults") {
  const CompensatorOptions o;
  CHECK(o.n_min == 5000);
  CHECK(o.n_max == 0);  // auto: n_min
  CHECK(o.tau == 0);    // auto: C-C estimate
  CHECK(o.m == 0);
  CHECK(o.l == 0);  // auto: 2m + 2
  CHECK(o.q < 0);   // auto: from the prior
  CHECK(o.r < 0);
  CHECK(o.k_sigma == 3);
  CHECK(o.t_max == 200);
  CHECK(o.m_max == 5);
  CHECK(o.clip_apply == ClipApply::prior);  // stream must never be the default (spec section 1)
  CHECK(o.adaptive == Adaptive::rest_level);
  CHECK(o.method == Method::akf_psr);
}

TEST_CASE("check_param rejects values outside the declared range, naming the parameter") {
  CHECK_NOTHROW(check_param(cc_params::t_max, 200));
  CHECK_THROWS_WITH_AS(check_param(cc_params::t_max, 1), doctest::Contains("t_max = 1"), Error);
  CHECK_THROWS_WITH_AS(check_param(cc_params::m_max, 2.5), doctest::Contains("not an integer"),
                       Error);
  CHECK_THROWS_WITH_AS(check_param(outlier_clip_params::k_sigma, NAN),
                       doctest::Contains("not a finite number"), Error);
}

TEST_CASE("a special value is accepted beside the range and shown as auto") {
  CHECK_NOTHROW(check_param(neighbour_params::tau, 0));
  CHECK_THROWS_AS(check_param(neighbour_params::tau, -1), Error);
  CHECK(default_text(neighbour_params::tau) == "auto");
  CHECK(range_text(neighbour_params::m).find("or auto (from cc_estimate)") != std::string::npos);
}

TEST_CASE("the special value is spelt auto: written as a number it is out of range") {
  // tau: 0 once meant auto, and q: -1 too, though 0 and -1 lie outside their ranges.
  CHECK(std::get<double>(parse_param(neighbour_params::tau, "auto")) == 0);
  CHECK_THROWS_WITH_AS(parse_param(neighbour_params::tau, "0"),
                       "0 is out of range: expected integer in [1, 10000], or auto (from "
                       "cc_estimate)",
                       Error);
  CHECK_THROWS_WITH_AS(parse_param(akf_params::q, "-1"), doctest::Contains("-1 is out of range"),
                       Error);
  CHECK_THROWS_WITH_AS(check_given(neighbour_params::m, 0),
                       doctest::Contains("m = 0 is out of range"), Error);
  CHECK_NOTHROW(check_given(neighbour_params::m, 5));
  // min_rate's range begins above 0, its special value: "min_rate: 0" was auto in disguise.
  CHECK_THROWS_AS(parse_param(akf_params::min_rate, "0"), Error);
  CHECK(std::get<double>(parse_param(akf_params::min_rate, "1e-9")) == 1e-9);
}

TEST_CASE("choices map to enum values by position") {
  CHECK(choice_index(akf_params::transition, "local_linear") ==
        static_cast<int>(Transition::local_linear));
  CHECK(choice_index(akf_params::transition, "linear") == -1);
  CHECK(choice_name(outlier_clip_params::apply, ClipApply::stream) == "stream");
  CHECK(range_text(cc_params::tau_rule) == "one of ds_bar_min, s_bar_zero");
}

TEST_CASE("every built-in declaration passes the check that plugin declarations get") {
  for (const StageType* t : builtin_stages().all()) {
    CAPTURE(t->name);
    for (const ParamSpec* p : t->params) {
      CAPTURE(p->name);
      CHECK_NOTHROW(check_declaration(*p));
    }
  }
}

namespace {
constexpr std::string_view two[] = {"a", "b"};
constexpr std::string_view twice[] = {"a", "a"};
constexpr std::string_view blank[] = {"a", ""};
}  // namespace

TEST_CASE("declaration check: a name that is no YAML key") {
  CHECK_THROWS_WITH_AS(check_declaration({"", ParamType::text}),
                       "a parameter named '': a name is letters, digits and '_' (it is a YAML key "
                       "and a command-line flag)",
                       Error);
  CHECK_THROWS_AS(check_declaration({"a-b", ParamType::text}), Error);
  CHECK_THROWS_AS(check_declaration({"a\nb", ParamType::text}), Error);
}

TEST_CASE("declaration check: bounds and defaults of numbers") {
  CHECK_NOTHROW(check_declaration({"k", ParamType::real, "", 0, 1, 0.5}));
  CHECK_THROWS_WITH_AS(check_declaration({"k", ParamType::real, "", 1, 0, 0.5}),
                       "parameter k: its bounds [1, 0] are not finite with min <= max", Error);
  CHECK_THROWS_AS(check_declaration({"k", ParamType::real, "", 0, INFINITY, 1}), Error);
  CHECK_THROWS_AS(check_declaration({"k", ParamType::real, "", 0, NAN, 1}), Error);
  CHECK_THROWS_WITH_AS(check_declaration({"k", ParamType::integer, "", 0, 1, 2}),
                       "parameter k: its default 2 is outside [0, 1]", Error);
  CHECK_THROWS_AS(check_declaration({"k", ParamType::real, "", 0, 1, NAN}), Error);
  // A default that is the special value lies outside the range by design.
  ParamSpec special{
      .name = "k", .type = ParamType::integer, .min = 2, .max = 5, .default_value = 0};
  special.has_special = true;
  CHECK_NOTHROW(check_declaration(special));
  // A special value inside the range could not be told from a number written there.
  special.special_value = 3;
  CHECK_THROWS_WITH_AS(check_declaration(special),
                       "parameter k: its special value 3 is inside [2, 5]: a number written there "
                       "could not be told from 'auto'",
                       Error);
}

TEST_CASE("declaration check: choices") {
  CHECK_NOTHROW(check_declaration({"c", ParamType::choice, "", 0, 0, 1, two}));
  CHECK_THROWS_WITH_AS(check_declaration({"c", ParamType::choice}),
                       "parameter c: a choice with no choices", Error);
  CHECK_THROWS_WITH_AS(check_declaration({"c", ParamType::choice, "", 0, 0, 2, two}),
                       "parameter c: its default 2 is not the index of a choice (0 to 1)", Error);
  CHECK_THROWS_AS(check_declaration({"c", ParamType::choice, "", 0, 0, 0.5, two}), Error);
  CHECK_THROWS_WITH_AS(check_declaration({"c", ParamType::choice, "", 0, 0, 0, twice}),
                       "parameter c: the choice 'a' is there twice", Error);
  CHECK_THROWS_WITH_AS(check_declaration({"c", ParamType::choice, "", 0, 0, 0, blank}),
                       "parameter c: choice 1 is empty", Error);
}

TEST_CASE("declaration check: a type that is none of the five") {
  CHECK_THROWS_WITH_AS(check_declaration({"t", static_cast<ParamType>(9)}),
                       "parameter t: its type (9) is none of integer, real, choice, text, "
                       "text_list",
                       Error);
}

TEST_CASE("params: a choice reads '-' and '_' alike, as flag names do") {
  // The method's choices are named as the stages are (ar1_kf); ar1-kf, the 0.1.0 spelling,
  // still reads.
  CHECK(choice_index(compensator_params::method, "ar1_kf") == 1);
  CHECK(choice_index(compensator_params::method, "ar1-kf") == 1);
  CHECK(choice_index(compensator_params::method, "akf-psr") == 0);
  CHECK(choice_index(compensator_params::method, "ar1kf") == -1);
  CHECK(choice_index(compensator_params::method, "ar1_kf_") == -1);
}

TEST_CASE("params error: an alias that is not a plain name different from the name") {
  ParamSpec p{.name = "fading_factor", .type = ParamType::real, .min = 0, .max = 1, .alias = "b c"};
  CHECK_THROWS_WITH_AS(check_declaration(p),
                       "parameter fading_factor: its alias 'b c' is not a plain name different "
                       "from it",
                       Error);
  p.alias = "fading_factor";
  CHECK_THROWS_AS(check_declaration(p), Error);
  p.alias = "b";
  CHECK_NOTHROW(check_declaration(p));
}
