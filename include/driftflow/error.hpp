// The error type of driftflow: bad input, bad parameters, or data the method cannot work on.
// Everything the user can fix is reported by throwing driftflow::Error with a message that names
// what is wrong and, where known, the sample it happened at; the command-line tool turns it into
// one line naming file, row or parameter and exits with status 2.
//
// Its kind is its type: a plain Error is about the data (a sample, a prior window the method
// cannot use), ArgumentError about an argument (an option, a pipeline's YAML), IoError about
// the files and devices (one that cannot be opened or read), OutputError (not an Error) about
// an output that cannot be written. The classes add no member, so an
// Error thrown by a plugin built against an earlier driftflow is still caught whole; bindings
// raise one class per kind (the Python package's DataError, ArgumentError and IOError).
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

// An option out of its range, an unknown name, a pipeline that does not validate.
class ArgumentError : public Error {
 public:
  using Error::Error;
  ~ArgumentError() override;
};

// A file or device that cannot be opened, read or written.
class IoError : public Error {
 public:
  using Error::Error;
  ~IoError() override;
};

// An output that cannot be written (a full disk, a folder that cannot be made): the
// environment failed, not the input, so it is not an Error (the tool exits with status 1).
class OutputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
  ~OutputError() override;
};

// What an exception is about, by its dynamic type: `io` for an IoError or an OutputError,
// `argument` for an ArgumentError, `data` for any other Error, `internal` for the rest (a bug,
// or memory).
enum class ErrorKind { data, argument, io, internal };
ErrorKind error_kind(const std::exception& e) noexcept;

// Throws an error of the same kind as `e`, with `message` and e's sample: for the places that
// add where an error happened (a stage's name, a source's file) to its message.
[[noreturn]] void throw_like(const Error& e, const std::string& message);

}  // namespace driftflow

DRIFTFLOW_API_END
