// The phase space of a lane (paper eq. 1): lag tau, dimension m and the neighbours used per
// step l. Published on the LaneModel by cc_estimate (tau and m) and by neighbours (all three,
// as used), read by akf and the report.
//
// Threading and lifetime: a plain value.
#pragma once
#include <driftflow/export.h>

DRIFTFLOW_API_BEGIN

namespace driftflow {

struct PhaseSpace {
  int tau = 0;  // samples; 0: not known
  int m = 0;    // 0: not known
  int l = 0;    // 0: no neighbour model built
};

}  // namespace driftflow

DRIFTFLOW_API_END
