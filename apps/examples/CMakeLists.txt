# The README's examples, built so that they cannot rot (tests/test_examples.cpp runs them and
# checks that the README shows them as they are).
add_executable(driftflow_example_compensate compensate.cpp)
target_link_libraries(driftflow_example_compensate PRIVATE driftflow TBB::tbb driftflow_warnings)

add_executable(driftflow_example_compensate_c compensate.c)
set_target_properties(driftflow_example_compensate_c PROPERTIES C_STANDARD 99 C_EXTENSIONS OFF)
target_link_libraries(driftflow_example_compensate_c PRIVATE driftflow)
target_compile_options(driftflow_example_compensate_c PRIVATE -Wall -Wextra -Wpedantic
                       $<$<BOOL:${DRIFTFLOW_WARNINGS_AS_ERRORS}>:-Werror>)
# clang links a C program with the C half of UBSan's runtime only; the C++ library it calls
# needs the C++ half (its vptr checks), and that needs libstdc++.
if(DRIFTFLOW_SANITIZE STREQUAL "address" AND CMAKE_C_COMPILER_ID STREQUAL "Clang")
  target_link_options(driftflow_example_compensate_c PRIVATE -fsanitize-link-c++-runtime)
  target_link_libraries(driftflow_example_compensate_c PRIVATE stdc++)
endif()

add_library(driftflow_example_bias MODULE bias_plugin.cpp)
target_link_libraries(driftflow_example_bias PRIVATE driftflow driftflow_warnings)
set_target_properties(driftflow_example_bias PROPERTIES OUTPUT_NAME example_bias
                      CXX_VISIBILITY_PRESET hidden
                      LIBRARY_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/examples")
