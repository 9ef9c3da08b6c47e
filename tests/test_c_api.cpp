// The C API (driftflow/driftflow.h), one failure mode per test: statuses and messages, never an
// exception, and the same numbers as the C++ Compensator.
#include <cmath>
#include <cstddef>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include <doctest/doctest.h>

#include <driftflow/compensator.hpp>
#include <driftflow/driftflow.h>

#include "support.hpp"

namespace {
driftflow_options golden_c_options() {
  driftflow_options o;
  driftflow_options_init(&o);
  o.n_min = 2000;
  o.n_max = 2000;
  o.tau = 5;
  o.m = 2;
  o.l = 6;
  o.adaptive = DRIFTFLOW_ADAPTIVE_NONE;
  o.clip_apply = DRIFTFLOW_CLIP_STREAM;
  return o;
}
}  // namespace

TEST_CASE("c api: the defaults are the Compensator's") {
  driftflow_options o;
  REQUIRE(driftflow_options_init(&o) == DRIFTFLOW_OK);
  const driftflow::CompensatorOptions d;
  CHECK(o.n_min == d.n_min);
  CHECK(o.tau == d.tau);
  CHECK(o.m == d.m);
  CHECK(o.l == d.l);
  CHECK(o.q == d.q);
  CHECK(o.transition == static_cast<int>(d.transition));
  CHECK(o.clip_apply == static_cast<int>(d.clip_apply));
  CHECK(o.adaptive == DRIFTFLOW_ADAPTIVE_REST_LEVEL);
  CHECK(o.motion_gate == d.motion_gate);
  CHECK(o.rest_hold == d.rest_hold);
  CHECK(std::string(driftflow_version()) == DRIFTFLOW_VERSION_STRING);
}

TEST_CASE("c api: outputs equal the C++ Compensator's bit for bit") {
  const auto x = test::read_column(test::repo("tests/data/synthetic_ar1.csv"), "x");
  const driftflow_options o = golden_c_options();
  driftflow_compensator* c = nullptr;
  REQUIRE(driftflow_compensator_new(&o, &c) == DRIFTFLOW_OK);
  driftflow::CompensatorOptions co;
  co.n_min = co.n_max = 2000;
  co.tau = 5;
  co.m = 2;
  co.l = 6;
  co.adaptive = driftflow::Adaptive::none;
  co.clip_apply = driftflow::ClipApply::stream;
  driftflow::Compensator cpp(co);
  std::vector<double> y(x.size());
  std::size_t done = 0;
  REQUIRE(driftflow_compensator_push_many(c, x.data(), y.data(), x.size(), &done) == DRIFTFLOW_OK);
  CHECK(done == x.size());
  for (std::size_t k = 0; k < x.size(); ++k) REQUIRE(y[k] == cpp.push(x[k]));
  driftflow_model m;
  REQUIRE(driftflow_compensator_model(c, &m) == DRIFTFLOW_OK);
  CHECK(m.tau == 5);
  CHECK(m.m == 2);
  CHECK(m.l == 6);
  CHECK(m.q == cpp.q());
  CHECK(driftflow_compensator_ready(c) == 1);
  CHECK(driftflow_compensator_samples(c) == x.size());
  driftflow_compensator_free(c);
}

TEST_CASE("c api error: NULL arguments are invalid arguments with a message") {
  driftflow_options o = golden_c_options();
  CHECK(driftflow_options_init(nullptr) == DRIFTFLOW_INVALID_ARGUMENT);
  CHECK(driftflow_compensator_new(&o, nullptr) == DRIFTFLOW_INVALID_ARGUMENT);
  driftflow_compensator* c = reinterpret_cast<driftflow_compensator*>(1);
  CHECK(driftflow_compensator_new(nullptr, &c) == DRIFTFLOW_INVALID_ARGUMENT);
  CHECK(c == nullptr);
  CHECK(std::string(driftflow_last_error()) == "driftflow_compensator_new: options is NULL");
  double y;
  CHECK(driftflow_compensator_push(nullptr, 1.0, &y) == DRIFTFLOW_INVALID_ARGUMENT);
  CHECK(driftflow_compensator_ready(nullptr) == 0);
  driftflow_compensator_free(nullptr);  // allowed
}

TEST_CASE("c api error: an option out of range names it and its range") {
  driftflow_options o = golden_c_options();
  o.n_min = 3;
  driftflow_compensator* c = nullptr;
  CHECK(driftflow_compensator_new(&o, &c) == DRIFTFLOW_INVALID_ARGUMENT);
  CHECK(c == nullptr);
  CHECK(std::string(driftflow_last_error()) ==
        "n_min = 3 is out of range: expected integer in [500, 100000000]");
  o = golden_c_options();
  o.transition = 7;
  CHECK(driftflow_compensator_new(&o, &c) == DRIFTFLOW_INVALID_ARGUMENT);
  CHECK(std::string(driftflow_last_error()) == "transition: not 0 (paper) or 1 (local_linear)");
}

TEST_CASE("c api error: a NaN inside the prior window is bad data, and stays so") {
  driftflow_options o = golden_c_options();
  o.n_min = o.n_max = 500;
  driftflow_compensator* c = nullptr;
  REQUIRE(driftflow_compensator_new(&o, &c) == DRIFTFLOW_OK);
  double y = 0;
  REQUIRE(driftflow_compensator_push(c, 1.0, &y) == DRIFTFLOW_OK);
  CHECK(y == 1.0);  // the prior window passes unchanged
  CHECK(driftflow_compensator_push(c, std::numeric_limits<double>::quiet_NaN(), &y) ==
        DRIFTFLOW_BAD_DATA);
  const std::string e = driftflow_compensator_error(c);
  CHECK(e.find("inside the prior window") != std::string::npos);
  CHECK(std::string(driftflow_last_error()) == e);
  CHECK(std::string(driftflow_status_text(DRIFTFLOW_BAD_DATA)) == "bad data");
  driftflow_compensator_free(c);
}

TEST_CASE("c api error: a constant prior window fails the fit, and every later push too") {
  driftflow_options o = golden_c_options();
  o.n_min = o.n_max = 500;
  driftflow_compensator* c = nullptr;
  REQUIRE(driftflow_compensator_new(&o, &c) == DRIFTFLOW_OK);
  std::vector<double> x(600, 2.5), y(600, 0.0);
  std::size_t done = 0;
  CHECK(driftflow_compensator_push_many(c, x.data(), y.data(), x.size(), &done) ==
        DRIFTFLOW_BAD_DATA);
  CHECK(done == 499);  // the push that completes the window fits, and fails
  double out;
  CHECK(driftflow_compensator_push(c, 1.0, &out) == DRIFTFLOW_BAD_DATA);
  CHECK(driftflow_compensator_ready(c) == 0);
  driftflow_compensator_free(c);
}

TEST_CASE("c api error: options that driftflow_options_init did not fill are refused") {
  driftflow_options o{};  // struct_size 0, as a caller that forgot the init would leave it
  o.n_min = 2000;
  driftflow_compensator* c = nullptr;
  CHECK(driftflow_compensator_new(&o, &c) == DRIFTFLOW_INVALID_ARGUMENT);
  CHECK(c == nullptr);
  CHECK(std::string(driftflow_last_error()).find("driftflow_options_init") != std::string::npos);
}

TEST_CASE("c api error: the model before the prior window is complete is not ready") {
  const driftflow_options o = golden_c_options();
  driftflow_compensator* c = nullptr;
  REQUIRE(driftflow_compensator_new(&o, &c) == DRIFTFLOW_OK);
  driftflow_model m;
  CHECK(driftflow_compensator_model(c, &m) == DRIFTFLOW_NOT_READY);
  CHECK(std::string(driftflow_last_error()) == "the prior window is not complete yet");
  CHECK(std::string(driftflow_compensator_error(c)) == "the prior window is not complete yet");
  driftflow_compensator_free(c);
}

TEST_CASE("c api: every option of CompensatorOptions is there, with its default") {
  driftflow_options o;
  REQUIRE(driftflow_options_init(&o) == DRIFTFLOW_OK);
  const driftflow::CompensatorOptions d;
  CHECK(o.p0 == d.p0);
  CHECK(o.k_sigma == d.k_sigma);
  CHECK(o.t_max == d.t_max);
  CHECK(o.tau_rule == static_cast<int>(d.tau_rule));
  CHECK(o.m_rule == static_cast<int>(d.m_rule));
  CHECK(o.m_max == d.m_max);
  CHECK(o.theiler == d.theiler);
  CHECK(o.search == static_cast<int>(d.search));
  CHECK(o.ridge == d.ridge);
  CHECK(o.fading_factor == d.fading_factor);
  CHECK(o.r_bound == d.r_bound);
  CHECK(o.n_max == d.n_max);
  CHECK(o.r == d.r);
  CHECK(o.method == static_cast<int>(d.method));
}

TEST_CASE("c api error: a configuration that cannot run is refused by new, not by a later push") {
  driftflow_options o;
  REQUIRE(driftflow_options_init(&o) == DRIFTFLOW_OK);
  o.n_min = 1000;
  o.t_max = 300;  // chosen, and it would leave 3 points per C-C subseries
  driftflow_compensator* c = nullptr;
  CHECK(driftflow_compensator_new(&o, &c) == DRIFTFLOW_INVALID_ARGUMENT);
  CHECK(c == nullptr);
  CHECK(std::string(driftflow_last_error()).find("t_max = 300 leaves 3 points") !=
        std::string::npos);
  o.t_max = 200;  // the default: lowered to what the prior window allows
  REQUIRE(driftflow_compensator_new(&o, &c) == DRIFTFLOW_OK);
  test::Noise n(3);
  double y = 0;
  for (int i = 0; i < 1200; ++i)
    REQUIRE(driftflow_compensator_push(c, n.normal(), &y) == DRIFTFLOW_OK);
  CHECK(driftflow_compensator_ready(c) == 1);
  driftflow_compensator_free(c);
  o.search = 5;  // one past DRIFTFLOW_SEARCH_AUTO
  CHECK(driftflow_compensator_new(&o, &c) == DRIFTFLOW_INVALID_ARGUMENT);
}

TEST_CASE("c api: a program built against 0.1.0's smaller options struct still runs, on defaults") {
  driftflow_options o;
  REQUIRE(driftflow_options_init(&o) == DRIFTFLOW_OK);
  o.struct_size = offsetof(driftflow_options, p0);  // 0.1.0's struct ended at rest_hold
  o.t_max = -1;                                     // not read: past the old struct
  o.n_min = 2000;
  driftflow_compensator* c = nullptr;
  REQUIRE(driftflow_compensator_new(&o, &c) == DRIFTFLOW_OK);
  driftflow_compensator_free(c);
  o.struct_size = offsetof(driftflow_options, p0) + 4;  // no layout this library knows
  CHECK(driftflow_compensator_new(&o, &c) == DRIFTFLOW_INVALID_ARGUMENT);
}

TEST_CASE("c api: a binding with 0.1.0's smaller struct gets only its fields written") {
  // 0.1.0's struct ends at rest_hold: driftflow_options_init_size with that size must not write
  // past it (the bytes after belong to the caller).
  constexpr std::size_t v1 = offsetof(driftflow_options, p0);
  alignas(driftflow_options) unsigned char buf[sizeof(driftflow_options) + 16];
  std::memset(buf, 0xA5, sizeof buf);
  auto* o = reinterpret_cast<driftflow_options*>(buf);
  REQUIRE(driftflow_options_init_size(o, v1) == DRIFTFLOW_OK);
  CHECK(o->struct_size == v1);
  CHECK(o->n_min == 5000);
  for (std::size_t i = v1; i < sizeof buf; ++i) REQUIRE(buf[i] == 0xA5);
  // Such a struct makes a compensator with the defaults of the later fields.
  driftflow_compensator* c = nullptr;
  o->n_min = 2000;
  CHECK(driftflow_compensator_new(o, &c) == DRIFTFLOW_OK);
  driftflow_compensator_free(c);
  // The whole struct, and a size it does not know, which says the sizes it knows.
  REQUIRE(driftflow_options_init_size(o, sizeof(driftflow_options)) == DRIFTFLOW_OK);
  CHECK(o->struct_size == sizeof(driftflow_options));
  CHECK(driftflow_options_init_size(o, v1 + 8) == DRIFTFLOW_INVALID_ARGUMENT);
  CHECK(std::string(driftflow_last_error()).find(std::to_string(v1) + "); built against") !=
        std::string::npos);
}

TEST_CASE("c api: min_rate reaches rest_level, in the input's units") {
  // A slow rate of 0.8 sigma: found with the default min_rate (0.5 long-run std), not with a
  // min_rate of 10 sigma, where it is followed as bias.
  test::Noise noise(21);
  std::vector<double> x(8000);
  for (std::size_t k = 0; k < x.size(); ++k)
    x[k] = 3 + 0.1 * noise.normal() + (k >= 3000 ? 0.08 : 0);
  auto run = [&](double min_rate) {
    driftflow_options o;
    REQUIRE(driftflow_options_init(&o) == DRIFTFLOW_OK);
    CHECK(o.min_rate == 0);
    o.n_min = 2000;
    o.tau = 1;
    o.m = 2;
    o.min_rate = min_rate;
    driftflow_compensator* c = nullptr;
    REQUIRE(driftflow_compensator_new(&o, &c) == DRIFTFLOW_OK);
    std::vector<double> y(x.size());
    std::size_t done = 0;
    REQUIRE(driftflow_compensator_push_many(c, x.data(), y.data(), x.size(), &done) ==
            DRIFTFLOW_OK);
    driftflow_compensator_free(c);
    // The C++ Compensator with the same min_rate, bit for bit.
    driftflow::CompensatorOptions co;
    co.n_min = 2000;
    co.tau = 1;
    co.m = 2;
    co.min_rate = min_rate;
    driftflow::Compensator cpp(co);
    for (std::size_t k = 0; k < x.size(); ++k) REQUIRE(y[k] == cpp.push(x[k]));
    double kept = 0;
    for (std::size_t k = 3000; k < x.size(); ++k) kept += y[k] - 3;
    return kept / (0.08 * static_cast<double>(x.size() - 3000));
  };
  CHECK(run(0) > 0.9);
  CHECK(run(1.0) < 0.2);
}
