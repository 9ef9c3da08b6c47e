// The Allan analysis as people read it: its JSON object (the contract of `driftflow allan
// --json`, docs/ALLAN.md), the noise table, a Kalibr imu.yaml and the plot. Internal to the
// library; the tool and the report use it.
//
// Threading: pure functions. Lifetime: plain values.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include <driftflow/allan.hpp>
#include <driftflow/export.h>

#include "analysis/svg_plot.hpp"

DRIFTFLOW_INTERNAL_BEGIN

namespace driftflow::allan_output {

// One analysed column: its name, the unit of its rate (as a RateUnit, and as text for another
// unit: "LSB") and its result.
struct Column {
  std::string name;
  RateUnit unit = RateUnit::other;
  std::string unit_text;  // the rate's unit as written ("deg/s", "rad/s", "LSB")
  AllanResult result;
};

// The rate's unit: `given` when not empty, else deg/s when a scale converts counts to deg/s
// (`scaled`), else what the column's name says (_dps, _rads), else the column's own; `text` is
// set to its name ("native" for the column's own unit when none is given).
RateUnit unit_of(const std::string& given, const std::string& column, bool scaled,
                 std::string& text);

// The cluster-time spacing a text names: octave, decade (10 a decade), decade:N (N from 1 to
// 1000, into `per_decade`) or all. An ArgumentError starting with `name` (the flag or keyword
// that gave it) for any other.
TauSpacing tau_spacing(const std::string& text, int& per_decade, const std::string& name);

// The unit of a noise term of a rate in `rate_unit` whose coefficient goes as s^power_of_s:
// ("deg/s", 1) "deg", ("deg/s", 0.5) "deg/sqrt(s)", ("deg/s", -0.5) "deg/s/sqrt(s)", ("deg/s",
// -1) "deg/s^2"; for another unit U: "U*s", "U*sqrt(s)", "U", "U/sqrt(s)", "U/s".
std::string term_unit(const std::string& rate_unit, double power_of_s);

// The column's object of the JSON contract.
nlohmann::json to_json(const Column& c);

// The noise parameters of the columns as a text table, in the units of data sheets where the
// rate is in deg/s or rad/s (N in deg/sqrt(h), B in deg/h, K in deg/h/sqrt(h)), else in the
// column's own; "<=" marks a bound.
std::string noise_table(const std::vector<Column>& columns);

// A Kalibr IMU model (imu.yaml, also read by OpenVINS): the gyroscope's noise density N and
// random walk K, each the mean over the gyro columns, in rad/s/sqrt(Hz) and rad/s^2/sqrt(Hz);
// the accelerometer's from `accel` (rates in m/s^2) when given. Throws driftflow::Error when a
// gyro column's unit is neither deg/s nor rad/s.
std::string kalibr_yaml(const std::vector<Column>& gyro, const std::vector<Column>& accel,
                        const std::string& rostopic, double update_rate_hz,
                        const std::string& source);

// A curve of the plot: a result, its label and colour.
struct Curve {
  std::string label;
  const AllanResult* result = nullptr;
  std::string color;
};
// A log-log panel of the Allan deviations of `curves` with their confidence bands, and for the
// first curve the slope lines of the terms read from it and the read-off points labelled with
// value and unit.
plot::Panel allan_panel(const std::string& title, const std::vector<Curve>& curves, RateUnit unit,
                        const std::string& unit_text);

}  // namespace driftflow::allan_output

DRIFTFLOW_INTERNAL_END
