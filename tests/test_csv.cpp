// The CSV reader of the file source.
#include <cmath>
#include <filesystem>
#include <iterator>
#include <string>

#include <doctest/doctest.h>

#include <driftflow/error.hpp>

#include "engine/text.hpp"
#include "source_file/csv.hpp"
#include "support.hpp"

using namespace driftflow;

TEST_CASE("numbers: decimal, exponent, sign, nan and inf, anything else is not a number") {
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

TEST_CASE("a line longer than any row is read past, its start kept, the next line intact") {
  const std::string dir = test::temp_dir("csv-overlong");
  // The limit is the larger of max_line_bytes and 16 times the header line (4 bytes here).
  test::write_file(dir + "/d.csv",
                   "t,x\n1,2\n" + std::string(1000, '5') + "\n3,4\n" + std::string(999, '6'));
  csv::ReaderOptions o;
  o.strict = false;
  o.max_line_bytes = 100;
  csv::Reader reader(dir + "/d.csv", o);
  csv::Row row;
  REQUIRE(reader.next(row));
  CHECK(row.overlong == 0);
  CHECK(row.fields.size() == 2);
  REQUIRE(reader.next(row));
  CHECK(row.line == 3);
  CHECK(row.overlong == 1000);
  CHECK(row.fields.empty());
  CHECK(row.text == std::string(256, '5'));  // only the start is kept, for messages
  REQUIRE(reader.next(row));
  CHECK(row.overlong == 0);
  CHECK(row.text == "3,4");
  REQUIRE(reader.next(row));  // the last line, without a newline
  CHECK(row.overlong == 999);
  CHECK_FALSE(reader.next(row));
  CHECK(reader.bytes_read() == 4 + 4 + 1001 + 4 + 999);

  o.strict = true;
  csv::Reader strict(dir + "/d.csv", o);
  REQUIRE(strict.next(row));
  CHECK_THROWS_WITH_AS(strict.next(row),
                       (dir + "/d.csv:3: the line is 1000 bytes long, longer than any row can be "
                              "(100 bytes)")
                           .c_str(),
                       Error);
}

TEST_CASE("a header with control bytes is not text, named with its column") {
  const std::string dir = test::temp_dir("csv-binary");
  test::write_file(dir + "/d.bin", std::string("t,x\x01y\n1,2\n"));
  CHECK_THROWS_WITH_AS(csv::Reader(dir + "/d.bin"),
                       (dir + "/d.bin:1:4: the header holds the byte 0x01, which text does not: "
                              "this does not look like a CSV file")
                           .c_str(),
                       Error);
  test::write_file(dir + "/tab.csv", "t\tx\n1\t2\n");  // tabs are text
  csv::ReaderOptions o;
  o.delimiter = '\t';
  CHECK(csv::Reader(dir + "/tab.csv", o).header().size() == 2);
}

TEST_CASE("excerpt: input text in a message is escaped where not text, and cut short") {
  CHECK(excerpt("gx_lsb") == "gx_lsb");
  CHECK(excerpt("a\tb\x01\x7f") == "a\\tb\\x01\\x7f");
  CHECK(excerpt("\xc2\xb0/s") == "\xc2\xb0/s");         // UTF-8 stays as it is: the degree sign
  CHECK(excerpt("\xc0\xaf") == "\\xc0\\xaf");           // an overlong form is not UTF-8
  CHECK(excerpt("\xed\xa0\x80") == "\\xed\\xa0\\x80");  // nor a surrogate
  CHECK(excerpt("\xe2\x82") == "\\xe2\\x82");           // nor a cut sequence
  CHECK(excerpt(std::string(100, '7'), 10) == "7777777777... (100 bytes)");
  CHECK(excerpt(std::string(10, '7'), 10) == "7777777777");
}

TEST_CASE("quote: a field reads back as itself, tabs at its ends too (found by fuzzing)") {
  for (const std::string f : {"gx", "g x", " gx", "gx\t", "\tgx", "a,b", "a\"b", "a\nb", ""}) {
    CAPTURE(f);
    csv::Row row;
    row.text = csv::quote(f);
    std::string error;
    REQUIRE(csv::split(row, error));
    REQUIRE(row.fields.size() == 1);
    CHECK(row.fields[0].text == f);
  }
  CHECK(csv::quote("gx\t") == "\"gx\t\"");
  CHECK(csv::quote("gx") == "gx");
}

TEST_CASE("a refused file leaves no descriptor open (found by fuzzing)") {
  const std::string dir = test::temp_dir("csv-fd");
  test::write_file(dir + "/empty.csv", "");
  const auto open_fds = [] {
    return std::distance(std::filesystem::directory_iterator("/proc/self/fd"),
                         std::filesystem::directory_iterator{});
  };
  const auto before = open_fds();
  for (int i = 0; i < 100; ++i) CHECK_THROWS_AS(csv::Reader(dir + "/empty.csv"), Error);
  CHECK(open_fds() == before);
}
