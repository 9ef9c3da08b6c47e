# Each stage folder adds its algorithm class (Eigen only) to the one driftflow library.
target_sources(driftflow PRIVATE
  core/params.cpp
  core/lane_chain.cpp
  core/registry.cpp
  outlier_clip/outlier_clip_stage.cpp
  normalise/normalise_stage.cpp
  cc_estimate/cc_estimate_stage.cpp
  neighbours/neighbours_stage.cpp
  akf/akf_stage.cpp
  ar1_kf/ar1_kf_stage.cpp
  outlier_clip/outlier_clip.cpp
  normalise/normaliser.cpp
  cc_estimate/cc_estimate.cpp
  neighbours/neighbour_model.cpp
  akf/akf_psr.cpp
  ar1_kf/ar1_kalman.cpp
  compensator/compensator.cpp
  report/metrics.cpp
  source_file/csv.cpp
)
