// driftflow: random-drift compensation for MEMS gyroscopes with AKF-PSR (Xiao et al., IEEE
// Sensors Journal 19(14), 2019). The umbrella header: everything an application may use.
//
// Most applications need only driftflow::Compensator (compensator.hpp). The algorithm classes
// behind it are public too, for applications that run one step on its own.
#pragma once

#include <driftflow/akf_psr.hpp>
#include <driftflow/ar1_kalman.hpp>
#include <driftflow/cc_estimate.hpp>
#include <driftflow/compensator.hpp>
#include <driftflow/error.hpp>
#include <driftflow/metrics.hpp>
#include <driftflow/neighbour_model.hpp>
#include <driftflow/normaliser.hpp>
#include <driftflow/outlier_clip.hpp>
#include <driftflow/params.hpp>
#include <driftflow/version.hpp>
