// The report sink's parameters, declared once: YAML validation, `driftflow stages report` and the
// tool's `filter` (which sets them from its flags) read them from here.
//
// Threading and lifetime: constexpr data.
#pragma once

#include <string>
#include <string_view>

#include <driftflow/compensator.hpp>
#include <driftflow/export.h>
#include <driftflow/params.hpp>
#include <driftflow/pipeline.hpp>

DRIFTFLOW_INTERNAL_BEGIN

namespace driftflow {

// The choices of layout and baseline, in the order of their declarations' choices.
enum class ReportLayout { lanes, columns };
enum class ReportBaseline { ar1, none };

namespace report_params {
inline constexpr std::string_view layout_choices[] = {"lanes", "columns"};
inline constexpr std::string_view baseline_choices[] = {"ar1", "none"};
inline constexpr ParamSpec path{.name = "path",
                                .type = ParamType::text,
                                .doc = "the report's folder; {pipeline} is replaced",
                                .default_string = "out/{pipeline}"};
inline constexpr ParamSpec json{
    .name = "json",
    .type = ParamType::text,
    .doc = "the JSON report, in the folder unless absolute; \"\" for none",
    .default_string = "report.json"};
inline constexpr ParamSpec markdown{
    .name = "markdown",
    .type = ParamType::text,
    .doc = "the report for reading: tables and what they mean; \"\" for none",
    .default_string = "report.md"};
inline constexpr ParamSpec svg{.name = "svg",
                               .type = ParamType::text,
                               .doc = "plots per source ({device} is replaced); \"\" for none",
                               .default_string = "{device}.svg"};
inline constexpr ParamSpec layout{
    .name = "layout",
    .type = ParamType::choice,
    .default_value = 0,
    .choices = layout_choices,
    .doc = "JSON layout: a run with its sources and lanes, or one object per column (one source)"};
inline constexpr ParamSpec baseline{
    .name = "baseline",
    .type = ParamType::choice,
    .default_value = 0,
    .choices = baseline_choices,
    .doc = "run the paper's AR(1) Kalman baseline on each raw lane for comparison, or not"};
inline constexpr ParamSpec zoom{.name = "zoom",
                                .type = ParamType::real,
                                .unit = "s",
                                .min = 0.01,
                                .max = 1e6,
                                .default_value = 5,
                                .doc = "length of the close-up plot after the prior window"};
inline constexpr ParamSpec allan_max_tau{
    .name = "allan_max_tau",
    .type = ParamType::real,
    .unit = "s",
    .min = 0.001,
    .max = 1e9,
    .default_value = 0,
    .doc =
        "the largest cluster time of the Allan analysis (its buffer: 32 bytes per sample of "
        "it, per lane)",
    .has_special = true,
    .special_value = 0,
    .special_doc =
        "a file's rows / 9, at most 100,000 samples (8 MiB a lane; octaves to 655 s at 100 Hz)"};
inline constexpr const ParamSpec* all[] = {&path,   &json,     &markdown, &svg,
                                           &layout, &baseline, &zoom,     &allan_max_tau};
}  // namespace report_params

// The report sink of `driftflow filter` (and of the Python package's filter()): one object per
// column, the AR(1) baseline beside the paper's method (none when the AR(1) filter is the
// method), report.json to `json` and the plot to `svg` when they are not empty.
StageConfig filter_report(Method method, const std::string& json, const std::string& svg);

}  // namespace driftflow

DRIFTFLOW_INTERNAL_END
