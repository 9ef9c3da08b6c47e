// The mqtt source: rows from messages on an MQTT broker, one device per matching topic (a
// subscription may hold wildcards), one lane per column.
//
// libmosquitto's thread receives the messages and puts each, with its receive time, into its
// device's queue (bounded: a full queue drops the message and counts its rows). Each device is
// a live source of its own, read by its own thread, which parses the payloads in order: so a
// lane's samples keep the order the broker delivered them in, and a slow lane holds no other.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <memory>
#include <optional>

#include <driftflow/error.hpp>
#include <driftflow/pipeline.hpp>

#include "engine/builtin.hpp"
#include "engine/sample_guard.hpp"
#include "engine/table.hpp"
#include "engine/text.hpp"
#include "engine/time_track.hpp"
#include "mqtt/mqtt_client.hpp"
#include "mqtt/mqtt_hub.hpp"
#include "mqtt/mqtt_params.hpp"
#include "mqtt/mqtt_payload.hpp"
#include "source_file/csv.hpp"
#include "source_params.hpp"

namespace driftflow {

namespace {

using mqtt::Clock;
using mqtt::fields_of;
using mqtt::Hub;
using mqtt::Inbox;

class MqttDevice final : public Source, public builtin::TopicOf {
 public:
  MqttDevice(std::shared_ptr<Hub> hub, std::string device, const ParamValues& v,
             const SourceContext& ctx)
      : hub_(std::move(hub)),
        ctx_(ctx),
        device_(std::move(device)),
        fields_(fields_of(v)),
        json_(v.choice(mqtt_params::format) == 1),
        scale_(v.number(source_params::scale)),
        idle_s_(v.number(source_mqtt::idle_timeout)),
        latency_(std::chrono::duration<double, std::milli>(v.number(source_mqtt::latency))) {
    const std::string time = v.text(source_mqtt::time);
    for (const std::string& c : v.list(source_mqtt::columns)) {
      columns_.push_back(c);
      lane_field_.push_back(
          static_cast<std::size_t>(std::find(fields_.begin(), fields_.end(), c) - fields_.begin()));
    }
    if (!time.empty()) {
      time_field_ =
          static_cast<int>(std::find(fields_.begin(), fields_.end(), time) - fields_.begin());
    }
    static constexpr double unit_seconds[] = {1, 1e-3, 1e-6, 1e-9};
    time_seconds_ = unit_seconds[v.choice(source_mqtt::time_unit)];
    if (time_field_ < 0) header_ = "t_rx_s";
    for (const std::string& f : fields_) {
      if (!header_.empty()) header_ += ',';
      header_ += csv::quote(f);
    }
    if (v.number(source_mqtt::rate) > 0) rate_period_ = 1.0 / v.number(source_mqtt::rate);
    time_ = TimeTrack(rate_period_);
    faults_.lanes.resize(columns_.size());
    last_good_.assign(columns_.size(), 0.0);
    guard_ = SampleGuard(columns_.size(), v.number(max_excursion_param));
    last_heard_ = Clock::now();
  }

  const std::string& device() const override { return device_; }
  const std::vector<std::string>& columns() const override { return columns_; }
  const std::string& header_text() const override { return header_; }
  std::string where() const override { return hub_->where() + "/" + topic(); }
  std::string topic() const override {
    const std::string t = hub_->topic_of(device_);
    return t.empty() ? device_ : t;
  }
  bool live() const override { return true; }
  double sample_period() const override { return period(); }
  double scale() const override { return scale_; }

  SourceFaults faults() const override {
    SourceFaults f = faults_;
    const mqtt::Connection::Counts c = hub_->counts();
    f.reconnects = c.reconnects;
    f.away_s = c.away_s;
    f.overflow = overflow_;
    // From the stamps when the payloads hold them, else the time away in periods.
    f.lost_samples = time_field_ >= 0 ? time_.lost() : lost_while_away(c.away_s, period());
    // What a stop left unread: the rows of the message begun, and of the messages waiting (a
    // run stopped behind a slow sink once lost them without a count).
    f.dropped_lines =
        (parsed_.rows.size() - std::min(at_, parsed_.rows.size())) + hub_->waiting_rows(device_);
    for (const Inbox::Message& m : waiting_) f.dropped_lines += Hub::rows_in(m.payload);
    if (first_) f.other_topics = hub_->other_topics();
    return f;
  }
  void set_first() { first_ = true; }

  bool next(Chunk& chunk) override {
    chunk.lanes.resize(columns_.size());
    const auto begun = Clock::now();
    const std::size_t rows = ctx_.rows_per_chunk(columns_.size());
    while (true) {
      while (at_ < parsed_.rows.size() && chunk.rows() < rows) take(parsed_.rows[at_++], chunk);
      if (chunk.rows() >= rows || stopped()) break;
      if (chunk.rows() > 0 && Clock::now() - begun >= latency_) break;
      if (ended_) break;
      if (waiting_.empty()) {
        Clock::time_point heard;
        waiting_ = hub_->take(device_, std::chrono::milliseconds(50), heard, overflow_);
        // Idle is "connected and nothing comes": while the broker is away the source waits
        // for it, however long (reconnects are counted).
        if (!waiting_.empty() || !hub_->connected()) {
          last_heard_ = Clock::now();
        } else if (idle_s_ > 0 && Clock::now() - std::max(heard, last_heard_) >
                                      std::chrono::duration<double>(idle_s_)) {
          ended_ = true;
        }
        continue;
      }
      Inbox::Message m = std::move(waiting_.front());
      waiting_.pop_front();
      parsed_.rows.clear();
      at_ = 0;
      const std::uint64_t malformed = parsed_.malformed;
      if (json_) {
        mqtt::parse_json(m.payload, fields_, parsed_);
      } else {
        mqtt::parse_csv(m.payload, fields_.size(), parsed_);
      }
      // A row that did not parse is missing from every lane: counted there, as a bad row.
      for (std::uint64_t k = malformed; k < parsed_.malformed; ++k) bad_row_all();
      rx_ = m.rx;
    }
    chunk.period = period();
    if (ended_ && at_ >= parsed_.rows.size() && waiting_.empty()) time_.finish(faults_);
    return chunk.rows() > 0;
  }

 private:
  bool stopped() const { return ctx_.stop && ctx_.stop->load(std::memory_order_relaxed); }

  double period() const {
    if (time_field_ >= 0 || rate_period_ > 0) return time_.period();
    if (rx_rows_ < 2) return std::numeric_limits<double>::quiet_NaN();
    const double span = rx_last_ - rx_first_;
    return span > 0 ? span / static_cast<double>(rx_rows_ - 1)
                    : std::numeric_limits<double>::quiet_NaN();
  }

  void bad_row_all() {
    for (std::size_t k = 0; k < columns_.size(); ++k) note_bad(k);
  }
  void note_bad(std::size_t k) {
    LaneFaults& lf = faults_.lanes[k];
    ++lf.bad_rows;
    if (lf.first_bad.size() < 10) lf.first_bad.push_back(messages_row());
  }
  // The row's number among the device's rows, for first_bad (a bus has no lines).
  std::uint64_t messages_row() const { return rows_ + 1; }

  void take(const mqtt::PayloadRow& row, Chunk& chunk) {
    const std::vector<double>& v = row.values;
    double t = rx_;
    if (time_field_ >= 0) {
      const double stamp = v[static_cast<std::size_t>(time_field_)];
      if (time_seconds_ == 1) {
        t = stamp;
      } else {
        if (!first_stamp_ && std::isfinite(stamp)) first_stamp_ = stamp;
        t = (stamp - first_stamp_.value_or(stamp)) * time_seconds_;
      }
    }
    const bool in_prior = rows_ < ctx_.n_min;
    std::vector<Sample> row_samples(columns_.size());
    for (std::size_t k = 0; k < columns_.size(); ++k) {
      Sample& s = row_samples[k];
      s.raw = s.value = v[lane_field_[k]] / scale_;
      if (guard_.takes(k, s.raw, !in_prior)) {
        if (in_prior) guard_.prior(k, s.raw);
        last_good_[k] = s.raw;
        continue;
      }
      note_bad(k);
      // Inside the prior window there is no last good value: the row is left out. After it,
      // the value is held at the lane's last good one, as a file's bad_rows: hold does.
      if (in_prior) return;
      s.raw = s.value = last_good_[k];
      s.flags = Sample::held;
    }
    if (time_field_ >= 0) {
      chunk.lines.push_back(row.text);
    } else {
      char at[32];
      std::snprintf(at, sizeof at, "%.6f,", t);
      chunk.lines.push_back(at + row.text);
    }
    chunk.line_numbers.push_back(0);
    for (std::size_t k = 0; k < columns_.size(); ++k) chunk.lanes[k].push_back(row_samples[k]);
    chunk.time.push_back(t);
    ++rows_;
    if (time_field_ >= 0) {
      // A step of k periods lost k - 1 samples (a message the broker or the link dropped):
      // TimeTrack counts them from the jumps, a stamp far ahead not among them.
      time_.stamp(t, rows_, faults_);
    } else {
      if (rx_rows_ == 0) rx_first_ = t;
      rx_last_ = t;
      ++rx_rows_;
    }
  }

  std::shared_ptr<Hub> hub_;
  SourceContext ctx_;
  std::string device_;
  std::vector<std::string> fields_, columns_;
  std::vector<std::size_t> lane_field_;
  int time_field_ = -1;
  double time_seconds_ = 1;
  std::optional<double> first_stamp_;
  bool json_;
  double scale_;
  double idle_s_;
  std::chrono::duration<double, std::milli> latency_;
  std::string header_;
  double rate_period_ = std::numeric_limits<double>::quiet_NaN();
  TimeTrack time_;
  SourceFaults faults_;
  std::vector<double> last_good_;
  SampleGuard guard_{0, max_excursion_param.default_value};
  std::deque<Inbox::Message> waiting_;
  mqtt::Parsed parsed_;
  std::size_t at_ = 0;
  double rx_ = 0;
  double rx_first_ = 0, rx_last_ = 0;
  std::uint64_t rx_rows_ = 0;
  std::uint64_t rows_ = 0;
  std::uint64_t overflow_ = 0;
  bool ended_ = false;
  bool first_ = false;
  Clock::time_point last_heard_;
};

// What the factory makes: the devices of one subscription, which the engine takes in its place.
class MqttSet final : public Source, public builtin::SourceSet {
 public:
  MqttSet(const ParamValues& v, const SourceContext& ctx) : where_(v.text(mqtt_params::broker)) {
    auto hub = std::make_shared<Hub>(v, ctx);
    if (v.list(source_mqtt::devices).empty() &&
        mqtt::names_from_topic(v.text(source_mqtt::device))) {
      if (!hub->discover(v.number(source_mqtt::discover), v.number(source_mqtt::idle_timeout))) {
        if (ctx.stop && ctx.stop->load()) throw Interrupted();
        const std::string other = hub->unnamed();
        if (!other.empty()) {
          throw Error(std::to_string(hub->other_topics()) + " messages came on " +
                      v.text(source_mqtt::topic) +
                      " within idle_timeout_s, none for a device: " + "the first " + other);
        }
        throw Error("no message came on " + v.text(source_mqtt::topic) + " within idle_timeout_s");
      }
    }
    for (const std::string& d : hub->devices()) {
      devices_.push_back(std::make_unique<MqttDevice>(hub, d, v, ctx));
    }
    if (!devices_.empty()) static_cast<MqttDevice&>(*devices_.front()).set_first();
  }
  std::vector<std::unique_ptr<Source>> take_devices() override { return std::move(devices_); }

  // It is never read itself: the engine reads its devices.
  const std::string& device() const override { return none_; }
  const std::vector<std::string>& columns() const override { return no_columns_; }
  const std::string& header_text() const override { return none_; }
  std::string where() const override { return where_; }
  bool next(Chunk&) override {
    throw Error("an mqtt source stands for several devices: run it in a pipeline");
  }
  double sample_period() const override { return std::numeric_limits<double>::quiet_NaN(); }
  SourceFaults faults() const override { return {}; }

 private:
  std::string where_, none_;
  std::vector<std::string> no_columns_;
  std::vector<std::unique_ptr<Source>> devices_;
};

// A device template's placeholders: {topic}, or {topic[i]} with i a level the subscription's
// topics have (any level from a '#' on). Before, "{topic[5]}" on imu/+/gyro named no device,
// and every message was dropped as another topic's.
void check_device_template(const std::string& pattern, const std::string& topic) {
  const std::vector<std::string> level = mqtt::levels(topic);
  const auto hash = std::find(level.begin(), level.end(), "#");
  for (std::size_t i = pattern.find('{'); i != std::string::npos; i = pattern.find('{', i + 1)) {
    if (pattern.compare(i, 7, "{topic}") == 0) continue;
    const std::size_t close = pattern.find("]}", i);
    std::size_t k = 0;
    const bool indexed = pattern.compare(i, 7, "{topic[") == 0 && close != std::string::npos &&
                         close > i + 7 &&
                         std::all_of(pattern.begin() + static_cast<std::ptrdiff_t>(i + 7),
                                     pattern.begin() + static_cast<std::ptrdiff_t>(close),
                                     [](char c) { return c >= '0' && c <= '9'; }) &&
                         close - i - 7 <= 6;
    if (!indexed) {
      throw Error("device '" + excerpt(pattern) +
                  "': a template takes {topic} or {topic[i]} (i a level, from 0)");
    }
    k = std::stoul(pattern.substr(i + 7, close - i - 7));
    if (hash == level.end() && k >= level.size()) {
      throw Error("device '" + excerpt(pattern) + "': topic " + excerpt(topic) + " has " +
                  std::to_string(level.size()) + " levels, so {topic[" + std::to_string(k) +
                  "]} names none (levels count from 0)");
    }
  }
}

void check_source(const ParamValues& v, const StageCheck&) {
  mqtt::parse_broker(v.text(mqtt_params::broker));
  const std::string pattern = v.text(source_mqtt::device);
  const std::string topic = v.text(source_mqtt::topic);
  check_device_template(pattern, topic);
  if (!mqtt::names_from_topic(pattern)) {
    check_plain_name(pattern, "a device name");
    if (!v.list(source_mqtt::devices).empty()) {
      throw Error("devices names several devices, but device '" + pattern +
                  "' is one name: give device a template such as {topic[1]}");
    }
  }
  for (const std::string& d : v.list(source_mqtt::devices)) check_plain_name(d, "a device name");
  const std::vector<std::string> fields = fields_of(v);
  const std::string time = v.text(source_mqtt::time);
  if (!time.empty() && std::find(fields.begin(), fields.end(), time) == fields.end()) {
    throw Error("time '" + time + "' is not one of the fields (" + join(fields, ", ") + ")");
  }
  for (const std::string& c : v.list(source_mqtt::columns)) {
    if (c == time) throw Error("column '" + c + "' is the time field, not a lane");
    if (std::find(fields.begin(), fields.end(), c) == fields.end()) {
      throw Error("column '" + c + "' is not one of the fields (" + join(fields, ", ") + ")");
    }
  }
  if (v.text(mqtt_params::tls_cert).empty() != v.text(mqtt_params::tls_key).empty()) {
    throw Error("tls_cert and tls_key go together");
  }
}

}  // namespace

void register_mqtt_sink(Registry& r);

void builtin::register_mqtt(Registry& r) {
  StageType t;
  t.name = "mqtt";
  t.kind = StageKind::source;
  t.summary = "messages from an MQTT broker: one device per matching topic, one lane per column";
  t.details =
      "Subscribes to topic (wildcards allowed) in a clean session with a client id unique per "
      "run. A CSV payload is one or more lines of values in fields order; a JSON payload an "
      "object, or an array of objects, with those keys. Each device's messages wait in a queue "
      "of at most queue_limit messages (more are dropped and counted as overflow) and are read "
      "in order by the device's own thread. A payload that does not parse is skipped and "
      "counted under bad_rows. When the broker goes away, libmosquitto reconnects (after 1 s, "
      "then longer up to 30 s), counted as reconnects, with the time away and the samples lost "
      "(from the time "
      "stamps, or the time away in sample periods). Without devices, the devices are the topics "
      "heard within discover_s of the first message; messages on other topics are counted. Runs "
      "until stopped (Ctrl-C), or until each device sends nothing for idle_timeout_s while "
      "connected.";
  t.params.assign(std::begin(source_mqtt::all), std::end(source_mqtt::all));
  t.check = check_source;
  t.make_source = [](const ParamValues& v, const SourceContext& ctx) -> std::unique_ptr<Source> {
    return std::make_unique<MqttSet>(v, ctx);
  };
  r.add(std::move(t));
  register_mqtt_sink(r);
}

}  // namespace driftflow
