#include "mqtt/mqtt_payload.hpp"

#include <cctype>
#include <limits>

#include <nlohmann/json.hpp>

#include "source_file/csv.hpp"

namespace driftflow::mqtt {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

bool plain(char c) {
  return std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '.';
}

}  // namespace

std::vector<std::string> levels(const std::string& topic) {
  std::vector<std::string> out(1);
  for (char c : topic) {
    if (c == '/') {
      out.emplace_back();
    } else {
      out.back() += c;
    }
  }
  return out;
}

void parse_csv(std::string_view payload, std::size_t fields, Parsed& out) {
  const std::size_t rows = out.rows.size();
  const std::uint64_t malformed = out.malformed;
  while (!payload.empty()) {
    const std::size_t nl = payload.find('\n');
    std::string_view line = payload.substr(0, nl);
    payload = nl == std::string_view::npos ? std::string_view() : payload.substr(nl + 1);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (line.empty()) continue;
    PayloadRow row;
    row.values.reserve(fields);
    std::size_t at = 0;
    while (true) {
      const std::size_t comma = line.find(',', at);
      const std::string_view cell =
          line.substr(at, comma == std::string_view::npos ? line.npos : comma - at);
      row.values.push_back(csv::parse_number(cell).value_or(kNaN));
      if (comma == std::string_view::npos) break;
      at = comma + 1;
    }
    if (row.values.size() != fields) {
      ++out.malformed;
      continue;
    }
    row.text = std::string(line);
    out.rows.push_back(std::move(row));
  }
  // A message with no line (empty, or blank lines only) gives no row: it is one malformed, not
  // nothing (it was counted nowhere).
  if (out.rows.size() == rows && out.malformed == malformed) ++out.malformed;
}

void parse_json(std::string_view payload, const std::vector<std::string>& fields, Parsed& out) {
  const nlohmann::json doc = nlohmann::json::parse(payload.begin(), payload.end(), nullptr, false);
  if (doc.is_discarded() || !(doc.is_object() || doc.is_array())) {
    ++out.malformed;
    return;
  }
  auto one = [&](const nlohmann::json& o) {
    if (!o.is_object()) {
      ++out.malformed;
      return;
    }
    PayloadRow row;
    for (const std::string& f : fields) {
      const auto it = o.find(f);
      const double v = it != o.end() && it->is_number() ? it->get<double>() : kNaN;
      if (!row.text.empty() || &f != &fields.front()) row.text += ',';
      csv::append_number(row.text, v);
      row.values.push_back(v);
    }
    out.rows.push_back(std::move(row));
  };
  if (doc.is_object()) {
    one(doc);
  } else {
    for (const nlohmann::json& o : doc) one(o);
  }
}

bool names_from_topic(const std::string& pattern) {
  return pattern.find("{topic") != std::string::npos;
}

std::string device_of_topic(const std::string& pattern, const std::string& topic) {
  const std::vector<std::string> level = levels(topic);
  std::string out;
  for (std::size_t i = 0; i < pattern.size();) {
    if (pattern.compare(i, 7, "{topic}") == 0) {
      out += topic;
      i += 7;
      continue;
    }
    if (pattern.compare(i, 7, "{topic[") == 0) {
      const std::size_t close = pattern.find("]}", i);
      if (close != std::string::npos) {
        const std::string index = pattern.substr(i + 7, close - i - 7);
        char* end = nullptr;
        const long k = std::strtol(index.c_str(), &end, 10);
        if (index.empty() || *end != '\0' || k < 0 || static_cast<std::size_t>(k) >= level.size())
          return "";
        out += level[static_cast<std::size_t>(k)];
        i = close + 2;
        continue;
      }
    }
    out += pattern[i++];
  }
  for (char& c : out) {
    if (!plain(c)) c = '_';
  }
  if (out.empty() || out == "." || out == "..") return "";
  return out;
}

std::string expand_topic(std::string pattern, std::string_view key, std::string_view value) {
  // (.append(), not "{" + ... + "}": GCC 12 warns of a false -Wrestrict on that chain.)
  std::string k;
  k.append("{").append(key).append("}");
  for (std::size_t at = pattern.find(k); at != std::string::npos;
       at = pattern.find(k, at + value.size()))
    pattern.replace(at, k.size(), value);
  return pattern;
}

}  // namespace driftflow::mqtt
