#include "mqtt/mqtt_client.hpp"

#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mosquitto.h>
#include <random>
#include <unistd.h>

#include <driftflow/error.hpp>

#include "engine/table.hpp"
#include "mqtt/mqtt_params.hpp"

namespace driftflow::mqtt {

namespace {

using Clock = std::chrono::steady_clock;

void init_library() {
  // Once per process and never undone: libmosquitto's global state (its TLS library) must
  // outlive every connection, and mosquitto_lib_cleanup() is not safe beside other users.
  static const int rc = mosquitto_lib_init();
  if (rc != MOSQ_ERR_SUCCESS) throw IoError("libmosquitto: " + std::string(mosquitto_strerror(rc)));
}

std::string replace_all(std::string s, const std::string& key, const std::string& value) {
  for (std::size_t at = s.find(key); at != std::string::npos; at = s.find(key, at + value.size()))
    s.replace(at, key.size(), value);
  return s;
}

}  // namespace

BrokerAddress parse_broker(const std::string& text) {
  // A URL's scheme was once taken for part of the host (mqtt://mqtt://...).
  for (const char* scheme : {"mqtt://", "tcp://", "mqtts://", "ssl://", "ws://"}) {
    if (text.rfind(scheme, 0) == 0) {
      throw Error("broker '" + text + "': write host:port, without " + scheme +
                  " (TLS is tls_ca, tls_cert and tls_key)");
    }
  }
  std::size_t colon = text.rfind(':');
  BrokerAddress b;
  if (!text.empty() && text.front() == '[') {
    // An IPv6 address in brackets, as in a URL: [::1]:1883.
    const std::size_t close = text.find(']');
    if (close == std::string::npos || (close + 1 < text.size() && text[close + 1] != ':'))
      throw Error("broker '" + text + "': write [address]:port for an IPv6 address");
    b.host = text.substr(1, close - 1);
    colon = close + 1 < text.size() ? close + 1 : std::string::npos;
  } else {
    b.host = colon == std::string::npos ? text : text.substr(0, colon);
  }
  if (b.host.empty()) throw Error("broker '" + text + "' names no host: write host:port");
  if (colon != std::string::npos) {
    const std::string port = text.substr(colon + 1);
    char* end = nullptr;
    const long p = std::strtol(port.c_str(), &end, 10);
    if (port.empty() || *end != '\0' || p < 1 || p > 65535) {
      throw Error("broker '" + text + "': the port '" + port + "' is not a number from 1 to 65535");
    }
    b.port = static_cast<int>(p);
  }
  return b;
}

std::string expand_client_id(const std::string& pattern) {
  std::random_device rd;
  char random[9];
  std::snprintf(random, sizeof random, "%08x", static_cast<unsigned>(rd()));
  return replace_all(replace_all(pattern, "{pid}", std::to_string(::getpid())), "{random}", random);
}

ConnectionOptions connection_options(const ParamValues& v) {
  ConnectionOptions o;
  o.broker = parse_broker(v.text(mqtt_params::broker));
  o.client_id = expand_client_id(v.text(mqtt_params::client_id));
  o.keepalive = v.integer(mqtt_params::keepalive);
  o.connect_timeout_s = v.number(mqtt_params::connect_timeout);
  o.tls_ca = v.text(mqtt_params::tls_ca);
  o.tls_cert = v.text(mqtt_params::tls_cert);
  o.tls_key = v.text(mqtt_params::tls_key);
  o.status_topic = v.text(mqtt_params::status_topic);
  o.qos = v.integer(mqtt_params::qos);
  // Credentials never come from the YAML, which is often in a repository: a file, or the
  // environment.
  const std::string file = v.text(mqtt_params::credentials);
  if (!file.empty()) {
    std::error_code ec;
    if (std::filesystem::is_directory(file, ec))
      throw Error("credentials " + file + ": is a folder: give the file (user, then password)");
    std::ifstream in(file);
    if (!in) throw IoError("credentials " + file + ": cannot be read");
    std::getline(in, o.username);
    std::getline(in, o.password);
    // A file written on Windows ends its lines with \r\n: the \r is not part of either.
    for (std::string* s : {&o.username, &o.password})
      if (!s->empty() && s->back() == '\r') s->pop_back();
    if (o.username.empty()) throw Error("credentials " + file + ": the first line (user) is empty");
  } else if (const char* user = std::getenv("DRIFTFLOW_MQTT_USERNAME"); user && *user) {
    o.username = user;
    if (const char* pw = std::getenv("DRIFTFLOW_MQTT_PASSWORD")) o.password = pw;
  }
  return o;
}

Connection::Connection(ConnectionOptions options, MessageHandler on_message)
    : options_(std::move(options)), on_message_(std::move(on_message)) {
  init_library();
  client_ = mosquitto_new(options_.client_id.c_str(), true, this);
  if (!client_) throw IoError(where() + ": cannot make an MQTT client");
  auto fail = [&](const std::string& what, int rc) {
    mosquitto_destroy(client_);
    client_ = nullptr;
    throw IoError(where() + ": " + what + ": " + mosquitto_strerror(rc));
  };
  mosquitto_int_option(client_, MOSQ_OPT_PROTOCOL_VERSION, MQTT_PROTOCOL_V311);
  // libmosquitto says "Invalid function arguments provided" for a file it cannot read: named
  // here instead.
  for (const auto& [name, file] :
       {std::pair{"tls_ca", &options_.tls_ca}, std::pair{"tls_cert", &options_.tls_cert},
        std::pair{"tls_key", &options_.tls_key}}) {
    if (file->empty()) continue;
    std::error_code ec;
    if (!std::filesystem::is_regular_file(*file, ec) || !std::ifstream(*file)) {
      mosquitto_destroy(client_);
      client_ = nullptr;
      throw IoError(where() + ": " + name + " " + *file + ": not a file that can be read");
    }
  }
  if (!options_.tls_ca.empty() || !options_.tls_cert.empty()) {
    const char* cert = options_.tls_cert.empty() ? nullptr : options_.tls_cert.c_str();
    const char* key = options_.tls_key.empty() ? nullptr : options_.tls_key.c_str();
    const int rc =
        mosquitto_tls_set(client_, options_.tls_ca.empty() ? nullptr : options_.tls_ca.c_str(),
                          nullptr, cert, key, nullptr);
    if (rc != MOSQ_ERR_SUCCESS) fail("TLS files (tls_ca, tls_cert, tls_key)", rc);
  }
  if (!options_.username.empty()) {
    const int rc =
        mosquitto_username_pw_set(client_, options_.username.c_str(),
                                  options_.password.empty() ? nullptr : options_.password.c_str());
    if (rc != MOSQ_ERR_SUCCESS) fail("credentials", rc);
  }
  if (!options_.status_topic.empty()) {
    const int rc = mosquitto_will_set(client_, options_.status_topic.c_str(), 7, "offline",
                                      options_.qos, true);
    if (rc != MOSQ_ERR_SUCCESS) fail("status_topic " + options_.status_topic, rc);
  }
  mosquitto_connect_callback_set(client_, &Connection::on_connect);
  mosquitto_disconnect_callback_set(client_, &Connection::on_disconnect);
  mosquitto_message_callback_set(client_, &Connection::on_message);
  mosquitto_publish_callback_set(client_, &Connection::on_publish);
  mosquitto_subscribe_callback_set(client_, &Connection::on_subscribe);
  // Reconnecting waits 1 s, then longer each time (the square of the tries), up to 30 s.
  mosquitto_reconnect_delay_set(client_, 1, 30, true);
  // A refused first connect (no broker yet) is retried by the loop below, so the run may start
  // before its broker.
  const int first = mosquitto_connect_async(client_, options_.broker.host.c_str(),
                                            options_.broker.port, options_.keepalive);
  // Said if no connection comes: "Connection refused", or a host that does not resolve.
  const std::string first_error = first == MOSQ_ERR_SUCCESS ? std::string()
                                  : first == MOSQ_ERR_ERRNO
                                      ? std::string(std::strerror(errno))
                                      : std::string(mosquitto_strerror(first));
  const int rc = mosquitto_loop_start(client_);
  if (rc != MOSQ_ERR_SUCCESS) fail("cannot start its network thread", rc);
  std::unique_lock lock(mutex_);
  const auto deadline =
      Clock::now() + std::chrono::duration_cast<Clock::duration>(
                         std::chrono::duration<double>(options_.connect_timeout_s));
  // In steps, so that Ctrl-C ends the wait (it once lasted the whole connect_timeout_s).
  while (!connected_ && refused_ < 0 && Clock::now() < deadline && !stopped()) {
    changed_.wait_until(lock, std::min(deadline, Clock::now() + std::chrono::milliseconds(50)));
  }
  if (connected_) return;
  const bool interrupted = stopped();
  const std::string why =
      refused_ >= 0
          ? std::string("refused: ") + mosquitto_connack_string(refused_)
          : "no answer within connect_timeout_s " + fmt(options_.connect_timeout_s, 6) + " s" +
                (first_error.empty() ? "" : " (the first try: " + first_error + ")");
  lock.unlock();
  mosquitto_disconnect(client_);
  mosquitto_loop_stop(client_, true);
  mosquitto_destroy(client_);
  client_ = nullptr;
  if (interrupted) throw Interrupted();
  throw IoError("cannot connect to the MQTT broker " + where() + ": " + why);
}

Connection::~Connection() {
  if (!client_) return;
  if (!options_.status_topic.empty() && connected()) {
    publish(options_.status_topic, "offline", true);
    wait_unacknowledged(0, std::chrono::milliseconds(2000));
  }
  mosquitto_disconnect(client_);
  mosquitto_loop_stop(client_, false);
  mosquitto_destroy(client_);
}

std::string Connection::where() const {
  return "mqtt://" + options_.broker.host + ":" + std::to_string(options_.broker.port);
}

bool Connection::publish(const std::string& topic, const std::string& payload, bool retain) {
  return send(client_, topic, payload, retain);
}

// Every message goes through here, the status messages of the callbacks too, so that each
// acknowledgement (on_publish) has its message counted.
bool Connection::send(mosquitto* m, const std::string& topic, const std::string& payload,
                      bool retain) {
  {
    std::lock_guard lock(mutex_);
    ++sent_;
  }
  const int rc = mosquitto_publish(m, nullptr, topic.c_str(), static_cast<int>(payload.size()),
                                   payload.data(), options_.qos, retain);
  if (rc == MOSQ_ERR_SUCCESS) return true;
  std::lock_guard lock(mutex_);
  --sent_;
  return false;
}

std::uint64_t Connection::unacknowledged() const {
  std::lock_guard lock(mutex_);
  return sent_ - std::min(sent_, acknowledged_);
}

bool Connection::wait_unacknowledged(std::uint64_t limit, std::chrono::milliseconds timeout,
                                     bool watch_stop) {
  std::unique_lock lock(mutex_);
  // Measured from the last acknowledgement, not from the loss of the connection: a broker
  // that stops answering keeps its TCP connection up until keepalive runs out, and a run once
  // waited on it for as long as it was frozen, Ctrl-C or not.
  auto since = Clock::now();
  std::uint64_t acked = acknowledged_;
  while (sent_ - std::min(sent_, acknowledged_) > limit) {
    changed_.wait_for(lock, std::chrono::milliseconds(50));
    if (watch_stop && stopped()) return false;
    if (acknowledged_ != acked) {
      acked = acknowledged_;
      since = Clock::now();
    } else if (Clock::now() - since > timeout) {
      return false;
    }
  }
  return true;
}

bool Connection::stopped() const {
  return options_.stop && options_.stop->load(std::memory_order_relaxed);
}

bool Connection::connected() const {
  std::lock_guard lock(mutex_);
  return connected_;
}

Connection::Counts Connection::counts() const {
  std::lock_guard lock(mutex_);
  Counts c = counts_;
  if (ever_connected_ && !connected_)
    c.away_s += std::chrono::duration<double>(Clock::now() - lost_at_).count();
  return c;
}

void Connection::on_connect(mosquitto* m, void* self, int rc) {
  auto& c = *static_cast<Connection*>(self);
  {
    std::lock_guard lock(c.mutex_);
    if (rc != 0) {
      if (!c.ever_connected_) c.refused_ = rc;
      c.changed_.notify_all();
      return;
    }
    if (c.ever_connected_) {
      ++c.counts_.reconnects;
      // A qos 0 message still queued when the connection went is dropped without a callback.
      if (c.options_.qos == 0) {
        c.counts_.dropped += c.sent_ - std::min(c.sent_, c.acknowledged_);
        c.acknowledged_ = c.sent_;
      }
      c.counts_.away_s += std::chrono::duration<double>(Clock::now() - c.lost_at_).count();
    }
    c.ever_connected_ = true;
    c.connected_ = true;
  }
  // A clean session: the broker forgot our subscriptions with the connection.
  for (const std::string& s : c.options_.subscriptions)
    mosquitto_subscribe(m, nullptr, s.c_str(), c.options_.qos);
  if (c.options_.subscriptions.empty() && !c.options_.status_topic.empty())
    c.send(m, c.options_.status_topic, "online", true);
  c.changed_.notify_all();
}

void Connection::on_subscribe(mosquitto* m, void* self, int, int count, const int* granted) {
  auto& c = *static_cast<Connection*>(self);
  bool all = false;
  {
    std::lock_guard lock(c.mutex_);
    for (int i = 0; i < count; ++i) c.counts_.subscribed += granted[i] <= 2 ? 1 : 0;
    all = c.counts_.subscribed % std::max<std::size_t>(1, c.options_.subscriptions.size()) == 0;
  }
  // "online" once every subscription of this connection holds: a publisher that waits for it
  // loses nothing.
  if (all && !c.options_.status_topic.empty()) c.send(m, c.options_.status_topic, "online", true);
}

void Connection::on_disconnect(mosquitto*, void* self, int) {
  auto& c = *static_cast<Connection*>(self);
  std::lock_guard lock(c.mutex_);
  if (c.connected_) c.lost_at_ = Clock::now();
  c.connected_ = false;
  c.changed_.notify_all();
}

void Connection::on_message(mosquitto*, void* self, const mosquitto_message* m) {
  auto& c = *static_cast<Connection*>(self);
  if (!m || !m->topic || !c.on_message_) return;
  c.on_message_(m->topic, std::string(static_cast<const char*>(m->payload),
                                      static_cast<std::size_t>(std::max(0, m->payloadlen))));
}

void Connection::on_publish(mosquitto*, void* self, int) {
  auto& c = *static_cast<Connection*>(self);
  std::lock_guard lock(c.mutex_);
  ++c.acknowledged_;
  c.changed_.notify_all();
}

}  // namespace driftflow::mqtt
