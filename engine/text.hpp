// Input text as messages may show it, and paths made from patterns. Internal to the library
// and the tool.
//
// Threading: pure functions.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

#include <driftflow/export.h>

DRIFTFLOW_INTERNAL_BEGIN

namespace driftflow {

// Input text as it may appear in a message: bytes that a terminal would not show as text
// (control bytes, bytes that are not UTF-8) as \xNN (tab, line feed and carriage return as \t,
// \n and \r), and at most about `max_chars` characters,
// then "... (N bytes)". A binary header or a 100 MB cell must not flood the terminal.
std::string excerpt(std::string_view text, std::size_t max_chars = 48);

// `pattern` with every `{key}` replaced by `value`, which must be able to stand for one part of
// a path: not empty, not "." or "..", no '/' and no control byte (a device named ".." from a file
// "...csv" would otherwise lead out of the folder given). Throws driftflow::Error naming the
// pattern and the value.
std::string expand_path_part(std::string pattern, const std::string& key, const std::string& value);

}  // namespace driftflow

DRIFTFLOW_INTERNAL_END
