// The parameters the mqtt source and the mqtt sink share, declared once: YAML validation,
// `driftflow stages mqtt` and docs/PIPELINES.md read them from here.
//
// Threading and lifetime: constexpr data.
#pragma once

#include <string_view>

#include <driftflow/params.hpp>

#include "engine/sample_guard.hpp"
#include "source_params.hpp"

namespace driftflow::mqtt_params {

inline constexpr ParamSpec broker{.name = "broker",
                                  .type = ParamType::text,
                                  .doc = "the broker as host:port (1883 plain, 8883 with tls_ca)",
                                  .default_string = "127.0.0.1:1883"};
inline constexpr ParamSpec qos{.name = "qos",
                               .type = ParamType::integer,
                               .min = 0,
                               .max = 1,
                               .default_value = 1,
                               .doc = "MQTT quality of service: 0 at most once, 1 at least once"};
inline constexpr ParamSpec client_id{
    .name = "client_id",
    .type = ParamType::text,
    .doc = "the MQTT client id; {pid} is replaced by the process id",
    .default_string = "driftflow-{pid}-{random}"};
inline constexpr ParamSpec credentials{
    .name = "credentials",
    .type = ParamType::text,
    .doc =
        "a file of two lines, user name then password; without it the environment's "
        "DRIFTFLOW_MQTT_USERNAME and DRIFTFLOW_MQTT_PASSWORD, if set"};
inline constexpr ParamSpec tls_ca{.name = "tls_ca",
                                  .type = ParamType::text,
                                  .doc =
                                      "TLS: the CA certificate (PEM) the broker's is checked "
                                      "against; YAML may write tls: {ca, cert, key}"};
inline constexpr ParamSpec tls_cert{.name = "tls_cert",
                                    .type = ParamType::text,
                                    .doc =
                                        "TLS: this client's certificate (PEM), for a broker "
                                        "that asks for one"};
inline constexpr ParamSpec tls_key{.name = "tls_key",
                                   .type = ParamType::text,
                                   .doc = "TLS: the key of tls_cert (PEM, not encrypted)"};
inline constexpr ParamSpec keepalive{.name = "keepalive",
                                     .type = ParamType::integer,
                                     .unit = "s",
                                     .min = 5,
                                     .max = 65535,
                                     .default_value = 30,
                                     .doc =
                                         "the MQTT keep-alive: a broker silent this long "
                                         "is taken as gone"};
inline constexpr ParamSpec connect_timeout{
    .name = "connect_timeout_s",
    .type = ParamType::real,
    .unit = "s",
    .min = 0.1,
    .max = 1e6,
    .default_value = 10,
    .doc = "the broker must accept the first connection within this time"};
inline constexpr std::string_view format_choices[] = {"csv", "json"};
inline constexpr ParamSpec format{.name = "format",
                                  .type = ParamType::choice,
                                  .default_value = 0,
                                  .choices = format_choices,
                                  .doc = "payload: csv lines, or a JSON object or array of them"};
inline constexpr ParamSpec status_topic{
    .name = "status_topic",
    .type = ParamType::text,
    .doc =
        "optional: \"online\" is published there (retained) once connected and subscribed, "
        "and \"offline\" as the last will when the connection is lost"};

}  // namespace driftflow::mqtt_params

namespace driftflow {
// The mqtt source's own.
namespace source_mqtt {
inline constexpr ParamSpec topic{.name = "topic",
                                 .type = ParamType::text,
                                 .doc =
                                     "the subscription; + and # wildcards give one device per "
                                     "matching topic",
                                 .required = true};
inline constexpr ParamSpec device{
    .name = "device",
    .type = ParamType::text,
    .doc =
        "the device's name, or a template: {topic} (the topic, / as _), {topic[i]} (level i "
        "from 0)",
    .default_string = "{topic}"};
inline constexpr ParamSpec devices{
    .name = "devices",
    .type = ParamType::text_list,
    .doc =
        "the devices to expect; without it, the devices heard within discover_s of the "
        "first message"};
inline constexpr ParamSpec discover{.name = "discover_s",
                                    .type = ParamType::real,
                                    .unit = "s",
                                    .min = 0,
                                    .max = 1e6,
                                    .default_value = 2,
                                    .doc =
                                        "without devices: how long after the first message "
                                        "new topics become devices"};
inline constexpr ParamSpec columns{.name = "columns",
                                   .type = ParamType::text_list,
                                   .doc = "the fields to compensate, one lane each",
                                   .required = true};
inline constexpr ParamSpec time{
    .name = "time",
    .type = ParamType::text,
    .doc =
        "the field holding the time stamp (not a lane); none: each row gets its receive "
        "time, a column t_rx_s"};
inline constexpr ParamSpec fields{
    .name = "fields",
    .type = ParamType::text_list,
    .doc = "the names of a CSV payload's values in order; default: time, then columns"};
inline constexpr const ParamSpec& time_unit = source_params::time_unit;
inline constexpr const ParamSpec& rate = source_params::rate;
inline constexpr const ParamSpec& latency = source_params::latency;
inline constexpr ParamSpec idle_timeout{
    .name = "idle_timeout_s",
    .type = ParamType::real,
    .unit = "s",
    .min = 0.01,
    .max = 1e9,
    .default_value = 0,
    .doc = "a device that sends nothing this long while connected ends",
    .has_special = true,
    .special_value = 0,
    .special_doc = "run until stopped"};
inline constexpr ParamSpec queue_limit{
    .name = "queue_limit",
    .type = ParamType::integer,
    .unit = "messages",
    .min = 16,
    .max = 1e8,
    .default_value = 65536,
    .doc = "messages waiting per device at most; more are dropped and counted (overflow)"};
inline constexpr const ParamSpec* all[] = {&mqtt_params::broker,
                                           &topic,
                                           &device,
                                           &devices,
                                           &discover,
                                           &mqtt_params::format,
                                           &columns,
                                           &time,
                                           &fields,
                                           &time_unit,
                                           &source_params::scale,
                                           &rate,
                                           &mqtt_params::qos,
                                           &idle_timeout,
                                           &queue_limit,
                                           &latency,
                                           &mqtt_params::client_id,
                                           &mqtt_params::credentials,
                                           &mqtt_params::tls_ca,
                                           &mqtt_params::tls_cert,
                                           &mqtt_params::tls_key,
                                           &mqtt_params::keepalive,
                                           &mqtt_params::connect_timeout,
                                           &mqtt_params::status_topic,
                                           &max_excursion_param};
}  // namespace source_mqtt
}  // namespace driftflow
