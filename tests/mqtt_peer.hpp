// A real MQTT broker for the tests (Debian's mosquitto, on 127.0.0.1 and a free port) and a
// small libmosquitto client that publishes and collects messages.
#pragma once

#include <chrono>
#include <condition_variable>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

struct mosquitto;

namespace test {

class Broker {
 public:
  // Starts mosquitto with `config` added to a listener on a free port (its own lines:
  // "listener PORT 127.0.0.1" comes first, then allow_anonymous true unless config says).
  explicit Broker(const std::string& config = "");
  ~Broker();
  Broker(const Broker&) = delete;
  Broker& operator=(const Broker&) = delete;
  // The broker's program, or nullopt when it is not installed.
  static std::optional<std::string> program();
  int port() const { return port_; }
  std::string address() const { return "127.0.0.1:" + std::to_string(port_); }
  const std::string& dir() const { return dir_; }
  void stop();   // SIGKILL: the broker is gone at once, as when its machine fails
  void start();  // again, on the same port
  // SIGSTOP / SIGCONT: a broker that hangs with its connections open, answering nothing.
  void freeze(bool frozen);

 private:
  std::string dir_, config_;
  int port_ = 0;
  int pid_ = -1;
};

class Peer {
 public:
  // Connects to 127.0.0.1:port (TLS with the CA and client files when `tls_dir` is given:
  // ca.crt, client.crt, client.key).
  explicit Peer(int port, const std::string& tls_dir = "");
  ~Peer();
  Peer(const Peer&) = delete;
  Peer& operator=(const Peer&) = delete;
  void subscribe(const std::string& topic);
  // False when libmosquitto refused it (not connected).
  bool publish(const std::string& topic, const std::string& payload, int qos = 1);
  // Waits until every message published is acknowledged, at most `seconds`.
  bool flushed(double seconds);
  // Waits until `count` messages came on topics matching `topic` (at most `seconds`), then
  // returns the messages of those topics in order.
  std::vector<std::string> messages(const std::string& topic, std::size_t count, double seconds);

 private:
  mosquitto* client_ = nullptr;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::vector<std::pair<std::string, std::string>> got_;
  std::uint64_t sent_ = 0, acked_ = 0;
};

// A CA, a server certificate for 127.0.0.1 and a client certificate, made with openssl in
// `dir`; false (and a message) when openssl fails.
bool make_test_certificates(const std::string& dir);

}  // namespace test
