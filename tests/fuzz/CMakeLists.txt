# Fuzz targets. Built in every build with a replay driver, so that the committed corpora (the
# seeds and every input that once found a bug) run as tests; with DRIFTFLOW_FUZZ (clang), built
# as libFuzzer programs instead, which scripts/fuzz.sh runs for a bounded time.
set(DRIFTFLOW_FUZZ_TARGETS csv pipeline_yaml serial_lines plugin_manifest)
foreach(t IN LISTS DRIFTFLOW_FUZZ_TARGETS)
  add_executable(driftflow_fuzz_${t} fuzz_${t}.cpp)
  target_link_libraries(driftflow_fuzz_${t} PRIVATE driftflow driftflow_internal driftflow_warnings)
  if(DRIFTFLOW_FUZZ)
    target_compile_options(driftflow_fuzz_${t} PRIVATE -fsanitize=fuzzer)
    target_link_options(driftflow_fuzz_${t} PRIVATE -fsanitize=fuzzer)
    set(_replay -runs=0)
  else()
    target_sources(driftflow_fuzz_${t} PRIVATE replay_main.cpp)
    set(_replay)
  endif()
  add_test(NAME "fuzz corpus: ${t} (its seeds and every input that found a bug)"
           COMMAND driftflow_fuzz_${t} ${_replay} "${CMAKE_CURRENT_SOURCE_DIR}/corpus/${t}")
endforeach()
