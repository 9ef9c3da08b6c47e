// The file source's parameters, for the tool's flags. Internal to the library and the tool.
#pragma once

#include <string_view>

#include <driftflow/export.h>
#include <driftflow/params.hpp>

#include "engine/sample_guard.hpp"
#include "source_params.hpp"

DRIFTFLOW_INTERNAL_BEGIN

namespace driftflow {

namespace file_params {
inline constexpr std::string_view unit_choices[] = {"s", "ns"};
inline constexpr std::string_view bad_rows_choices[] = {"hold", "skip", "predict", "fail"};
inline constexpr ParamSpec path{
    .name = "path",
    .type = ParamType::text,
    .doc =
        "the CSV file, relative to the pipeline's folder; a glob (logs/*.csv) is one source per "
        "file, in sorted order, each a device named by its stem"};
inline constexpr ParamSpec manifest{
    .name = "manifest",
    .type = ParamType::text,
    .doc =
        "instead of path: a text file listing the CSV files, one a line (relative to its "
        "folder; blank lines and # comments skipped), one source per file in that order"};
inline constexpr ParamSpec device{
    .name = "device",
    .type = ParamType::text,
    .doc = "the device's name; lanes are named <device>.<column> (default: the file's stem)"};
inline constexpr ParamSpec columns{
    .name = "columns",
    .type = ParamType::text_list,
    .doc = "the columns to compensate, by header name (default: all but the time column)"};
inline constexpr ParamSpec time{
    .name = "time",
    .type = ParamType::text,
    .doc = "the time column (default: t_s when the file has it; none for no time column)"};
inline constexpr ParamSpec unit{.name = "unit",
                                .type = ParamType::choice,
                                .default_value = 0,
                                .choices = unit_choices,
                                .doc = "unit of the time column: seconds, or nanoseconds (EuRoC)"};
inline constexpr const ParamSpec& scale = source_params::scale;
inline constexpr ParamSpec delimiter{.name = "delimiter",
                                     .type = ParamType::text,
                                     .doc = "the field delimiter: one character, or tab",
                                     .default_string = ","};
inline constexpr ParamSpec comment{
    .name = "comment",
    .type = ParamType::text,
    .doc = "lines starting with this text are comments, not rows (default: none)"};
inline constexpr ParamSpec bad_rows{.name = "bad_rows",
                                    .type = ParamType::choice,
                                    .default_value = 0,
                                    .choices = bad_rows_choices,
                                    .doc =
                                        "a bad cell after the prior window: hold the last good "
                                        "value, skip it, predict it, or fail"};
inline constexpr ParamSpec max_rows{.name = "max_rows",
                                    .type = ParamType::integer,
                                    .unit = "rows",
                                    .min = 1,
                                    .max = 1e15,
                                    .default_value = 0,
                                    .doc = "read only the first N data rows",
                                    .has_special = true,
                                    .special_value = 0,
                                    .special_doc = "all rows"};
inline constexpr ParamSpec rate{.name = "rate",
                                .type = ParamType::real,
                                .unit = "Hz",
                                .min = 1e-6,
                                .max = 1e9,
                                .default_value = 0,
                                .doc = "sample rate when there is no time column",
                                .has_special = true,
                                .special_value = 0,
                                .special_doc = "from the time column"};
inline constexpr const ParamSpec* all[] = {&path,
                                           &manifest,
                                           &device,
                                           &columns,
                                           &time,
                                           &unit,
                                           &scale,
                                           &delimiter,
                                           &comment,
                                           &bad_rows,
                                           &max_rows,
                                           &rate,
                                           &max_excursion_param};
}  // namespace file_params

}  // namespace driftflow

DRIFTFLOW_INTERNAL_END
