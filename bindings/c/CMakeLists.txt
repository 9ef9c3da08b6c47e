# The C API (include/driftflow/driftflow.h) over driftflow::Compensator: for C programs and for
# languages that bind C. Part of the one driftflow library.
target_sources(driftflow PRIVATE c_api.cpp)
