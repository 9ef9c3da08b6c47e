// Normaliser: spec section 2, paper eq. 7.
#include <vector>

#include <doctest/doctest.h>

#include <driftflow/error.hpp>
#include <driftflow/normaliser.hpp>

using namespace driftflow;

TEST_CASE("min and max of the prior map to -1 and 1, and back") {
  const std::vector<double> x = {4, 10, 6, 8};
  const Normaliser n = Normaliser::fit(x);
  CHECK(n.lo() == 4);
  CHECK(n.hi() == 10);
  CHECK(n.forward(4) == -1.0);
  CHECK(n.forward(10) == 1.0);
  CHECK(n.forward(7) == 0.0);
  CHECK(n.forward(13) == 2.0);  // later samples may leave [-1, 1]
  CHECK(n.inverse(n.forward(8.5)) == doctest::Approx(8.5));
  CHECK(n.inverse(-3.0) == doctest::Approx(-2.0));
}

TEST_CASE("a constant prior is an error, not a division by zero") {
  const std::vector<double> x(600, 3.0);
  CHECK_THROWS_WITH_AS(Normaliser::fit(x), doctest::Contains("constant"), Error);
}

TEST_CASE("an empty prior is an error") {
  CHECK_THROWS_AS(Normaliser::fit(std::vector<double>{}), Error);
}
