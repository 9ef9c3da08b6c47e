#include "engine/text.hpp"

#include <algorithm>

#include <driftflow/error.hpp>

namespace driftflow {

namespace {

// The length of the UTF-8 sequence that starts `s` at `i`, or 0 when it is not a valid one
// (overlong forms and surrogates included, as a terminal would show them as replacement marks).
std::size_t utf8_length(std::string_view s, std::size_t i) {
  const auto b = [&](std::size_t k) { return static_cast<unsigned char>(s[i + k]); };
  const unsigned char c = b(0);
  std::size_t n = 0;
  unsigned lo = 0x80, hi = 0xBF;  // the range of the second byte
  if (c >= 0xC2 && c <= 0xDF) {
    n = 2;
  } else if (c >= 0xE0 && c <= 0xEF) {
    n = 3;
    if (c == 0xE0) lo = 0xA0;
    if (c == 0xED) hi = 0x9F;
  } else if (c >= 0xF0 && c <= 0xF4) {
    n = 4;
    if (c == 0xF0) lo = 0x90;
    if (c == 0xF4) hi = 0x8F;
  } else {
    return 0;
  }
  if (i + n > s.size()) return 0;
  if (b(1) < lo || b(1) > hi) return 0;
  for (std::size_t k = 2; k < n; ++k) {
    if (b(k) < 0x80 || b(k) > 0xBF) return 0;
  }
  return n;
}

}  // namespace

std::string excerpt(std::string_view text, std::size_t max_chars) {
  static const char* hex = "0123456789abcdef";
  std::string out;
  std::size_t shown = 0, i = 0;
  while (i < text.size() && shown < max_chars) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (c >= 0x20 && c < 0x7F) {
      out += static_cast<char>(c);
      ++i;
    } else if (std::size_t n = c >= 0x80 ? utf8_length(text, i) : 0) {
      out.append(text.substr(i, n));
      i += n;
    } else if (c == '\t' || c == '\n' || c == '\r') {
      out += c == '\t' ? "\\t" : c == '\n' ? "\\n" : "\\r";
      ++i;
    } else {
      out += "\\x";
      out += hex[c >> 4];
      out += hex[c & 15];
      ++i;
    }
    ++shown;
  }
  if (i < text.size()) out += "... (" + std::to_string(text.size()) + " bytes)";
  return out;
}

std::string expand_path_part(std::string pattern, const std::string& key,
                             const std::string& value) {
  const std::string braced = "{" + key + "}";
  if (pattern.find(braced) == std::string::npos) return pattern;
  std::string why;
  if (value.empty()) {
    why = "is empty";
  } else if (value == "." || value == "..") {
    why = "is '" + value + "'";
  } else if (value.find('/') != std::string::npos) {
    why = "holds a '/'";
  } else if (std::any_of(value.begin(), value.end(), [](char c) {
               return static_cast<unsigned char>(c) < 0x20 || c == 0x7F;
             })) {
    why = "holds a control character";
  }
  if (!why.empty()) {
    throw Error("path " + excerpt(pattern) + ": the " + key + " name '" + excerpt(value) + "' " +
                why + ", which cannot stand for one part of a path; give it another name");
  }
  for (std::size_t at = pattern.find(braced); at != std::string::npos;
       at = pattern.find(braced, at + value.size())) {
    pattern.replace(at, braced.size(), value);
  }
  return pattern;
}

}  // namespace driftflow
