add_executable(driftflow_cli
  main.cpp
  app_util.cpp
  cli_params.cpp
  cmd_estimate.cpp
  cmd_filter.cpp
  cmd_run.cpp
  compensator_flags.cpp
  run_progress.cpp
  stop_signals.cpp
  cmd_stages.cpp
  cmd_motion.cpp
  cmd_allan.cpp
)
set_target_properties(driftflow_cli PROPERTIES OUTPUT_NAME driftflow
                      RUNTIME_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}")
driftflow_precompile(driftflow_cli <fstream> <iostream> <mutex> <thread> <CLI/CLI.hpp>
                     <driftflow/compensator.hpp> <driftflow/pipeline.hpp>)
target_link_libraries(driftflow_cli PRIVATE driftflow driftflow_internal TBB::tbb CLI11::CLI11
                      nlohmann_json::nlohmann_json driftflow_warnings driftflow_fp)
