// Parameter declarations: defaults, ranges and texts come from one place.
#include <doctest/doctest.h>

#include <driftflow/compensator.hpp>
#include <driftflow/error.hpp>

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
  CHECK(o.adaptive == Adaptive::motion);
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

TEST_CASE("choices map to enum values by position") {
  CHECK(choice_index(akf_params::transition, "local_linear") ==
        static_cast<int>(Transition::local_linear));
  CHECK(choice_index(akf_params::transition, "linear") == -1);
  CHECK(choice_name(outlier_clip_params::apply, ClipApply::stream) == "stream");
  CHECK(range_text(cc_params::tau_rule) == "one of ds_bar_min, s_bar_zero");
}
