# The engine: parameters and the registry of stage types, pipelines read from YAML, plugins
# loaded, and a pipeline run as one oneTBB flow graph (docs/DESIGN.md). Part of the one driftflow
# library.
target_sources(driftflow PRIVATE
  params.cpp
  lane_chain.cpp
  saved_model.cpp
  attachments.cpp
  registry.cpp
  output_file.cpp
  pipeline_yaml.cpp
  yaml_override.cpp
  yaml_document.cpp
  run.cpp
  run_state.cpp
  monitor.cpp
  chunk_writer.cpp
  stage_body.cpp
  split_body.cpp
  source_feed.cpp
  plugin_loader.cpp
  builtin.cpp
  text.cpp
  table.cpp
  stage_docs.cpp
  source_list.cpp
)
