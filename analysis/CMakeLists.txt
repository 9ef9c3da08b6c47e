# What a run's figures mean, apart from the stages that make them: the std and Allan statistics
# (metrics.cpp, streaming.cpp), the SVG plots, and the motion evaluation harness (a static
# recording plus known rotations, scored against the truth: docs/MOTION.md). Part of the one
# driftflow library; the report sink and the tool use them.
target_sources(driftflow PRIVATE
  metrics.cpp
  streaming.cpp
  svg_plot.cpp
  motion_eval.cpp
  allan.cpp
  allan_noise.cpp
  allan_output.cpp
  prior_estimate.cpp
)
