// Parameters that more than one source type takes, declared once for all of them.
//
// Threading and lifetime: constexpr data.
#pragma once

#include <string_view>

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

// The live sources' (serial, mqtt): a device's own stamp, its rate, and how often a chunk goes.
inline constexpr std::string_view time_unit_choices[] = {"s", "ms", "us", "ns"};
inline constexpr ParamSpec time_unit{
    .name = "time_unit",
    .type = ParamType::choice,
    .default_value = 0,
    .choices = time_unit_choices,
    .doc = "unit of the time field (ms, us, ns: counted from the first)"};
inline constexpr ParamSpec rate{.name = "rate",
                                .type = ParamType::real,
                                .unit = "Hz",
                                .min = 1e-6,
                                .max = 1e9,
                                .default_value = 0,
                                .doc = "the device's sample rate, for the Allan deviation",
                                .has_special = true,
                                .special_value = 0,
                                .special_doc = "from the time stamps"};
inline constexpr ParamSpec latency{.name = "latency",
                                   .type = ParamType::real,
                                   .unit = "ms",
                                   .min = 1,
                                   .max = 60000,
                                   .default_value = 100,
                                   .doc = "a chunk goes on at least this often while data come"};

}  // namespace driftflow::source_params

DRIFTFLOW_INTERNAL_END
