// The payloads of the mqtt source and sink: rows of values from CSV lines or JSON objects, and
// the topic templates. Pure functions, tested without a broker.
//
// Threading: none shared. Lifetime: plain values.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace driftflow::mqtt {

struct PayloadRow {
  std::vector<double> values;  // one per field, in the fields' order; NaN: not a number
  std::string text;            // the row as CSV text (a CSV line as sent)
};

struct Parsed {
  std::vector<PayloadRow> rows;
  std::uint64_t malformed = 0;  // lines or objects that give no row (a wrong number of fields)
};

// A CSV payload: one or more lines ('\n', a trailing '\r' dropped, empty lines skipped), each
// with `fields` comma-separated values; a payload with no line at all is one malformed.
void parse_csv(std::string_view payload, std::size_t fields, Parsed& out);
// A JSON payload: an object, or an array of objects, each with the fields as keys (others are
// ignored). A key that is missing or not a number gives NaN; anything else is malformed.
void parse_json(std::string_view payload, const std::vector<std::string>& fields, Parsed& out);

// The device a topic stands for: `pattern` with {topic} (the topic, '/' as '_') and {topic[i]}
// (its level i, from 0) replaced, then every character that cannot be in a file name as '_'.
// "" when a level is missing.
std::string device_of_topic(const std::string& pattern, const std::string& topic);
// A topic's levels: "imu/+/gyro" as {"imu", "+", "gyro"}.
std::vector<std::string> levels(const std::string& topic);
// Whether the pattern takes anything from the topic.
bool names_from_topic(const std::string& pattern);

// Replaces {key} by value in a topic template.
std::string expand_topic(std::string pattern, std::string_view key, std::string_view value);

}  // namespace driftflow::mqtt
