#include "engine/builtin.hpp"

namespace driftflow {

Registry builtin_registry() {
  Registry r;
  builtin::register_source_file(r);
  builtin::register_source_serial(r);
  builtin::register_outlier_clip(r);
  builtin::register_normalise(r);
  builtin::register_cc_estimate(r);
  builtin::register_neighbours(r);
  builtin::register_akf(r);
  builtin::register_ar1_kf(r);
  builtin::register_sink_csv(r);
  builtin::register_report(r);
#ifdef DRIFTFLOW_HAVE_MQTT
  builtin::register_mqtt(r);
#endif
  return r;
}

const Registry& builtin_stages() {
  static const Registry r = builtin_registry();
  return r;
}

}  // namespace driftflow
