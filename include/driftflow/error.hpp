// The error type of driftflow: bad input, bad parameters, or data the method cannot work on.
// Everything the user can fix is reported by throwing driftflow::Error with a message that names
// what is wrong and, where known, the sample it happened at; the command-line tool turns it into
// one line naming file, row or parameter and exits with status 2.
//
// Threading: an Error is an immutable value. Lifetime: an ordinary exception object.
#pragma once

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>

#include <driftflow/export.h>

DRIFTFLOW_API_BEGIN

namespace driftflow {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message);
  // `sample`: zero-based index of the lane's sample that caused the error.
  Error(const std::string& message, std::uint64_t sample);
  // Defined in the library, so that the type is one type in every library that catches it
  // (plugins are loaded with their own copies of inline code).
  ~Error() override;

  const std::optional<std::uint64_t>& sample() const { return sample_; }

 private:
  std::optional<std::uint64_t> sample_;
};

// Work stopped because the run was asked to stop (Ctrl-C), not because anything is wrong.
class Interrupted : public Error {
 public:
  Interrupted();
  ~Interrupted() override;
};

}  // namespace driftflow

DRIFTFLOW_API_END
