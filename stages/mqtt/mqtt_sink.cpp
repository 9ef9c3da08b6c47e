// The mqtt sink: publishes each compensated chunk, per device (or per lane), in order.
#include <algorithm>
#include <chrono>
#include <memory>

#include <nlohmann/json.hpp>

#include <driftflow/error.hpp>
#include <driftflow/pipeline.hpp>

#include "engine/builtin.hpp"
#include "mqtt/mqtt_client.hpp"
#include "mqtt/mqtt_params.hpp"
#include "mqtt/mqtt_payload.hpp"
#include "source_file/csv.hpp"

namespace driftflow {

namespace {

namespace sink_mqtt {
inline constexpr ParamSpec topic{
    .name = "topic",
    .type = ParamType::text,
    .doc =
        "where each chunk goes: {topic} (the topic its rows came on; a file's device name), "
        "{device}, {pipeline}; with {lane}, one message per lane",
    .default_string = "{topic}/comp"};
inline constexpr ParamSpec queue_limit{
    .name = "queue_limit",
    .type = ParamType::integer,
    .unit = "messages",
    .min = 1,
    .max = 1e6,
    .default_value = 64,
    .doc =
        "messages published and not yet acknowledged at most; the run waits for the broker "
        "beyond it"};
inline constexpr ParamSpec send_timeout{
    .name = "send_timeout_s",
    .type = ParamType::real,
    .unit = "s",
    .min = 0.1,
    .max = 1e6,
    .default_value = 30,
    .doc =
        "with the queue full and no acknowledgement for this long (the broker away, or not "
        "answering), messages are dropped and counted"};
inline constexpr const ParamSpec* all[] = {&mqtt_params::broker,
                                           &topic,
                                           &mqtt_params::format,
                                           &mqtt_params::qos,
                                           &queue_limit,
                                           &send_timeout,
                                           &mqtt_params::client_id,
                                           &mqtt_params::credentials,
                                           &mqtt_params::tls_ca,
                                           &mqtt_params::tls_cert,
                                           &mqtt_params::tls_key,
                                           &mqtt_params::keepalive,
                                           &mqtt_params::connect_timeout,
                                           &mqtt_params::status_topic};
}  // namespace sink_mqtt

class MqttSink final : public Sink {
 public:
  MqttSink(const ParamValues& v, const SinkContext& ctx)
      : values_(v),
        pattern_(v.text(sink_mqtt::topic)),
        json_(v.choice(mqtt_params::format) == 1),
        per_lane_(pattern_.find("{lane}") != std::string::npos),
        limit_(static_cast<std::uint64_t>(v.integer(sink_mqtt::queue_limit))),
        timeout_(std::chrono::milliseconds(
            static_cast<long long>(v.number(sink_mqtt::send_timeout) * 1000))),
        pipeline_(ctx.pipeline) {}

  std::vector<std::filesystem::path> outputs_for(const RunInfo&) const override { return {}; }

  void begin(const RunInfo& run) override {
    mqtt::ConnectionOptions o = mqtt::connection_options(values_);
    o.stop = run.stop;
    connection_ = std::make_unique<mqtt::Connection>(std::move(o), nullptr);
    run_ = run;
  }

  void write(const Chunk& chunk, std::span<const LaneModel* const> models) override {
    const Source& src = *run_.sources[chunk.source];
    const auto* bus = dynamic_cast<const builtin::TopicOf*>(&src);
    std::string base = mqtt::expand_topic(pattern_, "pipeline", pipeline_);
    base = mqtt::expand_topic(base, "device", src.device());
    base = mqtt::expand_topic(base, "topic", bus ? bus->topic() : src.device());
    if (!per_lane_) {
      send(base, payload(chunk, models, src, -1), chunk.rows());
      return;
    }
    // A chunk's rows are counted once, not once per lane's message (600 rows once read as
    // "3 messages (1800 rows)").
    for (std::size_t k = 0; k < chunk.lanes.size(); ++k) {
      send(mqtt::expand_topic(base, "lane", src.columns()[k]),
           payload(chunk, models, src, static_cast<int>(k)), k == 0 ? chunk.rows() : 0);
    }
  }

  void finish(const RunSummary&) override {
    if (!connection_) return;
    // What was published goes out before the connection closes; after Ctrl-C, for 2 s at most.
    const bool stopped = run_.stop && run_.stop->load();
    connection_->wait_unacknowledged(
        0, stopped ? std::min(timeout_, std::chrono::milliseconds(2000)) : timeout_, false);
    unacknowledged_ = connection_->unacknowledged();
    counts_ = connection_->counts();
    where_ = connection_->where();
    connection_.reset();
  }

  std::string summary() const override {
    std::string s = "mqtt: " + std::to_string(messages_) + " messages (" + std::to_string(rows_) +
                    " rows) published to " + where_;
    if (unsent_ || unacknowledged_ || counts_.dropped) {
      s += "; " + std::to_string(unsent_ + counts_.dropped) +
           " not sent while the broker was away, " + std::to_string(unacknowledged_) +
           " not acknowledged at the end";
    }
    if (counts_.reconnects) s += "; reconnected " + std::to_string(counts_.reconnects) + " times";
    return s;
  }

 private:
  // The rows as the csv sink writes them (each row as read, then <column>_comp per lane), or
  // one lane's <column>_comp alone; JSON: an array of objects with the same names.
  std::string payload(const Chunk& chunk, std::span<const LaneModel* const> models,
                      const Source& src, int lane) const {
    const double scale = src.scale();
    auto comp = [&](std::size_t k, std::size_t i) {
      const double v = output_of(chunk.lanes[k][i], models[k]);
      return scale == 1.0 ? v : v * scale;
    };
    auto append = [&](std::string& out, double v) {
      if (scale == 1.0) {
        csv::append_number(out, v);
      } else {
        csv::append_number(out, v, 15);
      }
    };
    const std::size_t k0 = lane < 0 ? 0 : static_cast<std::size_t>(lane);
    const std::size_t k1 = lane < 0 ? chunk.lanes.size() : k0 + 1;
    if (json_) {
      nlohmann::json rows = nlohmann::json::array();
      for (std::size_t i = 0; i < chunk.rows(); ++i) {
        nlohmann::json o;
        if (!chunk.time.empty()) o["time"] = chunk.time[i];
        for (std::size_t k = k0; k < k1; ++k) {
          const Sample& s = chunk.lanes[k][i];
          // The cell as read: a bad one (held at the last good value, or missing) is null, as
          // the csv sink writes the row's text (it once showed the value held, or 0).
          if (lane < 0) {
            if (s.flags & (Sample::held | Sample::missing | Sample::skipped)) {
              o[src.columns()[k]] = nullptr;
            } else {
              o[src.columns()[k]] = s.raw * scale;
            }
          }
          if (s.flags & Sample::skipped) {
            o[src.columns()[k] + "_comp"] = nullptr;
          } else {
            o[src.columns()[k] + "_comp"] = comp(k, i);  // NaN becomes null
          }
        }
        rows.push_back(std::move(o));
      }
      return rows.dump();
    }
    std::string out;
    for (std::size_t i = 0; i < chunk.rows(); ++i) {
      if (lane < 0) out += chunk.lines[i];
      for (std::size_t k = k0; k < k1; ++k) {
        if (lane < 0) out += src.delimiter();
        if (!(chunk.lanes[k][i].flags & Sample::skipped)) append(out, comp(k, i));
      }
      out += '\n';
    }
    return out;
  }

  void send(const std::string& topic, const std::string& payload, std::size_t rows) {
    // Back-pressure: no more than queue_limit messages on their way; with no acknowledgement
    // for send_timeout_s (the broker away, or frozen), or the run stopped, the message is
    // dropped and counted.
    if (!connection_->wait_unacknowledged(limit_ > 0 ? limit_ - 1 : 0, timeout_) ||
        !connection_->publish(topic, payload)) {
      ++unsent_;
      return;
    }
    ++messages_;
    rows_ += rows;
  }

  ParamValues values_;
  std::string pattern_;
  bool json_, per_lane_;
  std::uint64_t limit_;
  std::chrono::milliseconds timeout_;
  std::string pipeline_;
  RunInfo run_;
  std::unique_ptr<mqtt::Connection> connection_;
  std::uint64_t messages_ = 0, rows_ = 0, unsent_ = 0, unacknowledged_ = 0;
  mqtt::Connection::Counts counts_;
  std::string where_;
};

}  // namespace

void register_mqtt_sink(Registry& r) {
  StageType t;
  t.name = "mqtt";
  t.kind = StageKind::sink;
  t.summary =
      "publishes each compensated chunk to an MQTT broker, per device or per lane, in order";
  t.details =
      "A CSV payload holds the chunk's rows as the csv sink writes them (each row as read, then "
      "<column>_comp per lane, in the input's unit), without the header; with {lane} in the "
      "topic, one message per lane holding its <column>_comp values alone. A JSON payload is an "
      "array of objects with the same names (and time when the source has one; NaN as null). "
      "At most queue_limit messages are on their way at a time: the run waits for the broker's "
      "acknowledgements beyond it, so a slow broker slows the run (a live source's queue then "
      "fills and counts its overflow) instead of growing memory.";
  t.params.assign(std::begin(sink_mqtt::all), std::end(sink_mqtt::all));
  t.check = [](const ParamValues& v, const StageCheck&) {
    mqtt::parse_broker(v.text(mqtt_params::broker));
    // A topic published to is one name: a wildcard or an empty level makes every publish fail
    // at the broker (once: each message counted as "not sent", the run status 0).
    const std::string topic = v.text(sink_mqtt::topic);
    if (topic.empty()) throw Error("topic is empty: give the topic to publish to");
    if (topic.find_first_of("+#") != std::string::npos) {
      throw Error("topic '" + topic +
                  "': a topic published to holds no wildcard (+, #); use {topic}, {device}, "
                  "{pipeline} or {lane} for the parts that vary");
    }
    if (v.text(mqtt_params::tls_cert).empty() != v.text(mqtt_params::tls_key).empty()) {
      throw Error("tls_cert and tls_key go together");
    }
  };
  t.make_sink = [](const ParamValues& v, const SinkContext& ctx) -> std::unique_ptr<Sink> {
    return std::make_unique<MqttSink>(v, ctx);
  };
  r.add(std::move(t));
}

}  // namespace driftflow
