// A 2-D array of float64 in memory as a pipeline's source, and a sink that writes the lanes'
// outputs into another: how the Python package's filter() runs the same pipeline as
// `driftflow filter` (the same stages, the same report) on numpy arrays, without a file.
//
// Threading: the engine calls a source and a sink from one thread at a time (pipeline.hpp);
// they touch no Python object, so the run goes on with the GIL released. Lifetime: both only
// point at the arrays, which the caller keeps alive until run_pipeline() returns.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <driftflow/pipeline.hpp>
#include <driftflow/registry.hpp>

#include "engine/sample_guard.hpp"
#include "source_file/file_source.hpp"

namespace driftflow::python {

// A strided view of rows x columns doubles (numpy's strides, in elements).
struct ArrayView {
  const double* data = nullptr;
  std::size_t rows = 0, columns = 0;
  std::ptrdiff_t row_stride = 0, column_stride = 0;
  double at(std::size_t r, std::size_t c) const {
    return data[static_cast<std::ptrdiff_t>(r) * row_stride +
                static_cast<std::ptrdiff_t>(c) * column_stride];
  }
};

// The array source's parameters: those of the file source that an array has too, declared
// there once.
namespace array_params {
inline constexpr const ParamSpec* all[] = {&file_params::rate, &file_params::max_rows,
                                           &file_params::bad_rows, &max_excursion_param};
}  // namespace array_params

struct ArrayInput {
  ArrayView values;
  std::vector<std::string> columns;  // one name per column: the lanes' names
  std::string device;
  // Time stamps in seconds, one per row, or none (data null): the sample period then comes
  // from the rate, or is unknown.
  const double* time = nullptr;
  std::ptrdiff_t time_stride = 0;
};

// A source type whose one source reads `input` (which must outlive the run), as the file
// source reads a file: the prior window must be finite; after it a bad value (NaN, Inf, or one
// beyond max_excursion) is handled by bad_rows and counted; time stamps that go back or jump
// are counted. Fault lists hold row indices (from 0), not lines.
StageType array_source_type(const ArrayInput& input);

// A sink type whose one sink writes each lane's outputs into `out` (rows x columns, C order,
// which must outlive the run): the raw value inside the prior window, the compensated value
// after it, NaN for a missing or skipped sample.
StageType array_sink_type(double* out, std::size_t columns);

}  // namespace driftflow::python
