// Parameters that more than one source type takes, declared once for all of them.
//
// Threading and lifetime: constexpr data.
#pragma once

#include <driftflow/export.h>
#include <driftflow/params.hpp>

DRIFTFLOW_INTERNAL_BEGIN

namespace driftflow::source_params {

inline constexpr ParamSpec scale{
    .name = "scale",
    .type = ParamType::real,
    .unit = "input units per output unit",
    .min = 1e-12,
    .max = 1e12,
    .default_value = 1,
    .doc = "values are divided by it, e.g. 131 for MPU-6050 counts to deg/s"};

}  // namespace driftflow::source_params

DRIFTFLOW_INTERNAL_END
