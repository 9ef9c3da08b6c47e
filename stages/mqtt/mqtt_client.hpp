// One connection to an MQTT broker over libmosquitto, shared by the mqtt source and sink.
//
// libmosquitto runs the connection on a thread of its own (mosquitto_loop_start): it sends,
// receives, keeps the connection alive and, when the broker goes away, reconnects, waiting
// 1 s, then longer (libmosquitto's backoff: 1, 4, 9 ... s) up to 30 s. Every connection is a clean
// session (the broker keeps nothing of ours between runs), and the client id is unique per run by
// default, so two runs never take each other's session. What the connection counts (reconnects, the
// time it was away) is read under a lock.
//
// Threading: the callbacks run on libmosquitto's thread; every other call may come from any
// thread. Lifetime: the destructor disconnects and joins libmosquitto's thread, so a callback
// never runs after it.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>
#include <string>
#include <vector>

#include <driftflow/params.hpp>

struct mosquitto;
struct mosquitto_message;

namespace driftflow::mqtt {

// "host:port" split; throws driftflow::Error for anything else.
struct BrokerAddress {
  std::string host;
  int port = 1883;
};
BrokerAddress parse_broker(const std::string& text);

// The client id with {pid} and {random} replaced.
std::string expand_client_id(const std::string& pattern);

struct ConnectionOptions {
  BrokerAddress broker;
  std::string client_id;
  int keepalive = 30;
  double connect_timeout_s = 10;
  std::string tls_ca, tls_cert, tls_key;   // empty: plain TCP
  std::string username, password;          // empty: none
  std::string status_topic;                // "" for none: "online" retained, "offline" as will
  std::vector<std::string> subscriptions;  // subscribed again on every connect
  int qos = 1;  // of every message this connection publishes and of its subscriptions
  // The run's stop flag: the first connect and wait_unacknowledged() end when it is set.
  const std::atomic<bool>* stop = nullptr;
};

// The connection options that the mqtt_params declarations in `v` give, the credentials read
// from their file or the environment. Throws driftflow::Error for a file it cannot read.
ConnectionOptions connection_options(const ParamValues& v);

class Connection {
 public:
  using MessageHandler = std::function<void(const std::string& topic, std::string payload)>;
  // Connects and waits for the broker's answer, up to connect_timeout_s. Throws IoError naming
  // the broker and the reason when it refuses or does not answer.
  Connection(ConnectionOptions options, MessageHandler on_message);
  ~Connection();
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;

  // Publishes one message at the connection's qos; false when libmosquitto would not queue it.
  bool publish(const std::string& topic, const std::string& payload, bool retain = false);
  // Messages handed to publish() and not yet written (qos 0) or acknowledged (qos 1).
  std::uint64_t unacknowledged() const;
  // Waits until at most `limit` messages are unacknowledged; false when `timeout` passes with
  // no acknowledgement (the broker away, or not answering), or, with `watch_stop`, when the
  // run is stopped.
  bool wait_unacknowledged(std::uint64_t limit, std::chrono::milliseconds timeout,
                           bool watch_stop = true);
  bool connected() const;

  struct Counts {
    std::uint64_t reconnects = 0;  // connections after the first
    double away_s = 0;             // time without a connection after the first
    std::uint64_t subscribed = 0;  // subscriptions the broker granted
    std::uint64_t dropped = 0;     // qos 0 messages queued when the connection went
  };
  Counts counts() const;
  const ConnectionOptions& options() const { return options_; }
  std::string where() const;  // "mqtt://host:port"

 private:
  bool send(mosquitto* m, const std::string& topic, const std::string& payload, bool retain);
  bool stopped() const;
  static void on_connect(mosquitto*, void* self, int rc);
  static void on_disconnect(mosquitto*, void* self, int rc);
  static void on_message(mosquitto*, void* self, const mosquitto_message* m);
  static void on_publish(mosquitto*, void* self, int mid);
  static void on_subscribe(mosquitto*, void* self, int mid, int count, const int* granted);

  ConnectionOptions options_;
  MessageHandler on_message_;
  mosquitto* client_ = nullptr;
  mutable std::mutex mutex_;
  std::condition_variable changed_;
  bool connected_ = false;
  bool ever_connected_ = false;
  int refused_ = -1;  // the broker's CONNACK code when it refused the first connection
  std::chrono::steady_clock::time_point lost_at_;
  std::uint64_t sent_ = 0, acknowledged_ = 0;
  Counts counts_;
};

}  // namespace driftflow::mqtt
