# The README's embedding example, built so that it cannot rot (tests/test_examples.cpp runs it).
add_executable(driftflow_example_compensate compensate.cpp)
target_link_libraries(driftflow_example_compensate PRIVATE driftflow TBB::tbb driftflow_warnings)
