// The csv sink's parameters, declared once: YAML validation, `driftflow stages csv` and the
// tool's `filter` read them from here.
//
// Threading and lifetime: constexpr data.
#pragma once

#include <driftflow/export.h>
#include <driftflow/params.hpp>

DRIFTFLOW_INTERNAL_BEGIN

namespace driftflow {

namespace csv_params {
inline constexpr ParamSpec path{
    .name = "path",
    .type = ParamType::text,
    .doc = "output file per source; {pipeline} and {device} are replaced",
    .default_string = "out/{pipeline}/{device}.csv"};
inline constexpr const ParamSpec* all[] = {&path};
}  // namespace csv_params

}  // namespace driftflow

DRIFTFLOW_INTERNAL_END
