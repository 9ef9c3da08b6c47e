// Registration of the built-in stage types; each function lives in its stage's folder.
// Internal to the library.
#pragma once

#include <driftflow/registry.hpp>

namespace driftflow::builtin {

void register_source_file(Registry& r);
void register_source_serial(Registry& r);
void register_outlier_clip(Registry& r);
void register_normalise(Registry& r);
void register_cc_estimate(Registry& r);
void register_neighbours(Registry& r);
void register_akf(Registry& r);
void register_ar1_kf(Registry& r);
void register_sink_csv(Registry& r);
void register_report(Registry& r);

}  // namespace driftflow::builtin
