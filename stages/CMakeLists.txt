# Each stage folder adds its algorithm class (Eigen only) to the one driftflow library.
target_sources(driftflow PRIVATE
  core/params.cpp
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
