// The reports of the parts of one run made into the report of the whole: a pipeline whose
// sources were split over machines (driftflow.dask.run, one task per source) gets the
// report.json and report.md that `driftflow run` writes for all its sources at once, figures
// equal and in the same order (the timings aside, which are the parts' own). Internal to the
// library; the Python package calls it.
//
// Threading: a pure function. Lifetime: plain values.
#pragma once

#include <string>
#include <vector>

#include <driftflow/export.h>

DRIFTFLOW_INTERNAL_BEGIN

namespace driftflow {

struct MergedReport {
  std::string json;      // report.json
  std::string markdown;  // report.md
};

// `parts`: each part's report.json text, in the order of the pipeline's sources; `errors`:
// the parts that failed with no report ("FILE: message"), which make the run failed;
// `svg_names`: the plot's file name of each source of the merged report ("" for none), as
// report.md links them; `seconds`: the whole run's wall time. Throws driftflow::Error for a
// part that is not a pipeline's report, or two parts with a device of the same name.
MergedReport merge_reports(const std::vector<std::string>& parts,
                           const std::vector<std::string>& errors,
                           const std::vector<std::string>& svg_names, double seconds);

}  // namespace driftflow

DRIFTFLOW_INTERNAL_END
