# Each stage folder adds its algorithm class (Eigen only) to the one driftflow library.
target_sources(driftflow PRIVATE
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
  neighbours/scan_search.cpp
  neighbours/scan_kernels.cpp
  neighbours/scan_kernels_int.cpp
  akf/akf_psr.cpp
  akf/rest_level.cpp
  akf/rules.cpp
  ar1_kf/ar1_kalman.cpp
  compensator/compensator.cpp
  source_file/csv.cpp
  source_file/file_source.cpp
  source_serial/serial_source.cpp
  source_serial/serial_lines.cpp
  sink_csv/csv_sink.cpp
  report/report_sink.cpp
  report/lane_accumulator.cpp
  report/report_model.cpp
  report/report_json.cpp
  report/report_markdown.cpp
  report/report_text.cpp
  report/report_svg.cpp
  report/report_merge.cpp
)
if(DRIFTFLOW_MQTT)
  target_sources(driftflow PRIVATE
    mqtt/mqtt_client.cpp
    mqtt/mqtt_payload.cpp
    mqtt/mqtt_source.cpp
    mqtt/mqtt_sink.cpp
  )
  target_link_libraries(driftflow PRIVATE PkgConfig::MOSQUITTO)
  target_compile_definitions(driftflow PRIVATE DRIFTFLOW_HAVE_MQTT=1)
endif()
# The C-C kernel's loops are plain array passes; -O3 lets GCC vectorise them all (at -O2 it
# vectorises only the cheapest, docs/PERFORMANCE.md).
# (TARGET_DIRECTORY: the library is made in the top folder, and a source's properties are
# those of the folder whose target compiles it.)
set(_driftflow_o3 cc_estimate/cc_estimate.cpp akf/akf_psr.cpp neighbours/neighbour_model.cpp
    neighbours/scan_search.cpp neighbours/scan_kernels.cpp
    neighbours/scan_kernels_int.cpp)
set_source_files_properties(${_driftflow_o3} TARGET_DIRECTORY driftflow
                            PROPERTIES COMPILE_OPTIONS -O3)
# The numeric kernels (the C-C pair counts, the neighbour search, the filter step) are not
# instrumented for libFuzzer's coverage: no fuzz target reaches them, and the counters on their
# inner loops made the C-C fit some 400 times slower than in the release build, most of the
# sanitizer suite's time. AddressSanitizer and UBSan still check them.
set(_driftflow_uncovered cc_estimate/cc_estimate.cpp neighbours/neighbour_model.cpp
    akf/akf_psr.cpp akf/rules.cpp)
if(DRIFTFLOW_FUZZ)
  set_property(SOURCE ${_driftflow_uncovered} TARGET_DIRECTORY driftflow APPEND
               PROPERTY COMPILE_OPTIONS -fno-sanitize=fuzzer-no-link)
endif()
# Neither set uses the library's precompiled header (cmake/pch.cmake): their options differ
# from the target's, and a compiler may refuse a header precompiled with other options.
set_source_files_properties(${_driftflow_o3} ${_driftflow_uncovered} TARGET_DIRECTORY driftflow
                            PROPERTIES SKIP_PRECOMPILE_HEADERS ON)

