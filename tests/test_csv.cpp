// The CSV reader of the file source.
#include <cmath>
#include <string>

#include <doctest/doctest.h>

#include <driftflow/error.hpp>

#include "source_file/csv.hpp"
#include "support.hpp"

using namespace driftflow;

TEST_CASE("numbers: decimal, exponent, sign, nan and inf; anything else is not a number") {
  CHECK(*csv::parse_number("-428") == -428.0);
  CHECK(*csv::parse_number(" 1.5e-3 ") == 0.0015);
  CHECK(*csv::parse_number("+2") == 2.0);
  CHECK(*csv::parse_number(".5") == 0.5);
  CHECK(std::isnan(*csv::parse_number("NaN")));
  CHECK(*csv::parse_number("-inf") == -INFINITY);
  CHECK_FALSE(csv::parse_number(""));
  CHECK_FALSE(csv::parse_number("abc"));
  CHECK_FALSE(csv::parse_number("1.2.3"));
  CHECK_FALSE(csv::parse_number("12kg"));
  CHECK(*csv::parse_number("1e999") == INFINITY);
}

TEST_CASE("numbers are written back exactly") {
  for (double v : {0.1, -428.0, 1.0 / 3.0, 6.02214076e23, 5e-324}) {
    std::string s;
    csv::append_number(s, v);
    CHECK(*csv::parse_number(s) == v);
  }
  std::string s;
  csv::append_number(s, NAN);
  CHECK(s == "nan");
}

TEST_CASE("quoted fields, escaped quotes and positions") {
  csv::Row r;
  r.text = R"(1,"a, ""b""",  3)";
  std::string error;
  REQUIRE(csv::split(r, error));
  REQUIRE(r.fields.size() == 3);
  CHECK(r.fields[1].text == "a, \"b\"");
  CHECK(r.fields[2].text == "3");
  CHECK(r.fields[2].column == 14);
  r.text = "1,\"open";
  CHECK_FALSE(csv::split(r, error));
}

TEST_CASE("rows with the wrong number of fields are errors naming the line") {
  const std::string dir = test::temp_dir("csv-fields");
  test::write_file(dir + "/a.csv", "t,x\r\n0,1\r\n\r\n1,2,3\n");
  csv::Reader reader(dir + "/a.csv");
  CHECK(reader.header() == std::vector<std::string>{"t", "x"});
  csv::Row row;
  REQUIRE(reader.next(row));
  CHECK(row.text == "0,1");  // the CR of a CRLF file is not part of the row
  CHECK_THROWS_WITH_AS(reader.next(row), doctest::Contains("a.csv:4: the row has 3 fields"), Error);
}

TEST_CASE("an empty file and a missing file are errors naming the file") {
  const std::string dir = test::temp_dir("csv-empty");
  test::write_file(dir + "/empty.csv", "");
  CHECK_THROWS_WITH_AS(csv::Reader(dir + "/empty.csv"), doctest::Contains("empty"), Error);
  CHECK_THROWS_WITH_AS(csv::Reader(dir + "/none.csv"), doctest::Contains("cannot open"), Error);
}
