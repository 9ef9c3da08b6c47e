// Registration of the built-in stage types; each function lives in its stage's folder.
// Internal to the library (and the Python package, for the mix-ins).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <driftflow/export.h>
#include <driftflow/pipeline.hpp>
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
// Built when libmosquitto is found (DRIFTFLOW_MQTT); empty otherwise.
void register_mqtt(Registry& r);

}  // namespace driftflow::builtin

// Exported for the mix-ins: a source or sink of the Python package derives from them, and
// the engine finds them by dynamic_cast, which needs one type_info for both libraries.
DRIFTFLOW_INTERNAL_BEGIN

namespace driftflow::builtin {

// A built-in sink that has a report for RunSummary::report_json. A mix-in rather than a
// virtual of Sink, so that the sinks of plugins built against an earlier Sink keep their
// vtables; the engine asks for it by dynamic_cast after finish().
class JsonReport {
 public:
  virtual ~JsonReport() = default;
  virtual std::string report_json() const = 0;
};

// A source that knows how many rows it holds before it is read (an array in memory), for the
// report's Allan analysis, which bounds its largest cluster time by a file's length. The same
// mix-in way as JsonReport.
class KnownRows {
 public:
  virtual ~KnownRows() = default;
  // At least the rows next() will give, as csv::count_lines() is for a file.
  virtual std::uint64_t rows_upper_bound() const = 0;
};

// A source that stands for several devices found when it starts (the mqtt source: one device
// per matching topic). The engine takes its devices in its place, each a source of its own, by
// dynamic_cast as for the mix-ins above.
class SourceSet {
 public:
  virtual ~SourceSet() = default;
  // The devices, in a fixed order (by name); called once.
  virtual std::vector<std::unique_ptr<Source>> take_devices() = 0;
};

// A source that came from a message bus: the topic its rows arrived on, for a sink's {topic}.
class TopicOf {
 public:
  virtual ~TopicOf() = default;
  virtual std::string topic() const = 0;
};

}  // namespace driftflow::builtin

DRIFTFLOW_INTERNAL_END
