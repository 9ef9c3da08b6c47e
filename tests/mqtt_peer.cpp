#include "mqtt_peer.hpp"

#include <arpa/inet.h>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <fcntl.h>
#include <filesystem>
#include <mosquitto.h>
#include <netinet/in.h>
#include <pwd.h>
#include <stdexcept>
#include <sys/socket.h>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>

#include "support.hpp"

namespace test {

namespace {

int free_port() {
  const int s = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = 0;
  socklen_t len = sizeof a;
  if (::bind(s, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 ||
      ::getsockname(s, reinterpret_cast<sockaddr*>(&a), &len) != 0) {
    ::close(s);
    throw std::runtime_error("no free port");
  }
  ::close(s);
  return ntohs(a.sin_port);
}

bool accepts(int port) {
  const int s = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  const bool ok = ::connect(s, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
  ::close(s);
  return ok;
}

}  // namespace

std::optional<std::string> Broker::program() {
  for (const char* p : {"/usr/sbin/mosquitto", "/usr/bin/mosquitto", "/usr/local/sbin/mosquitto"}) {
    if (::access(p, X_OK) == 0) return std::string(p);
  }
  return std::nullopt;
}

Broker::Broker(const std::string& config) : dir_(temp_dir("mqtt-broker")), port_(free_port()) {
  std::string conf = "listener " + std::to_string(port_) + " 127.0.0.1\n";
  if (config.find("allow_anonymous") == std::string::npos) conf += "allow_anonymous true\n";
  // Nothing on disk; queued messages for a persistent session without a limit. Run as root,
  // mosquitto would become the user mosquitto, who cannot read the test's files.
  conf += "persistence false\nmax_queued_messages 0\n";
  if (const passwd* me = ::getpwuid(::getuid())) conf += std::string("user ") + me->pw_name + "\n";
  conf += config;
  config_ = dir_ + "/mosquitto.conf";
  write_file(config_, conf);
  start();
}

Broker::~Broker() {
  if (pid_ > 0) stop();
  std::filesystem::remove_all(dir_);
}

void Broker::start() {
  const std::optional<std::string> exe = program();
  if (!exe) throw std::runtime_error("mosquitto is not installed");
  std::fflush(nullptr);  // else the child's exit could write the test's buffered output again
  pid_ = ::fork();
  if (pid_ == 0) {
    const std::string log = dir_ + "/broker.log";
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    ::dup2(fd, 1);
    ::dup2(fd, 2);
    ::execl(exe->c_str(), exe->c_str(), "-c", config_.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  for (int i = 0; i < 500 && !accepts(port_); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  if (!accepts(port_))
    throw std::runtime_error("mosquitto did not start: " + read_file(dir_ + "/broker.log"));
}

void Broker::stop() {
  ::kill(pid_, SIGKILL);
  int status = 0;
  ::waitpid(pid_, &status, 0);
  pid_ = -1;
}

void Broker::freeze(bool frozen) {
  ::kill(pid_, frozen ? SIGSTOP : SIGCONT);
}

Peer::Peer(int port, const std::string& tls_dir) {
  mosquitto_lib_init();
  client_ = mosquitto_new(nullptr, true, this);
  mosquitto_int_option(client_, MOSQ_OPT_PROTOCOL_VERSION, MQTT_PROTOCOL_V311);
  if (!tls_dir.empty()) {
    mosquitto_tls_set(client_, (tls_dir + "/ca.crt").c_str(), nullptr,
                      (tls_dir + "/client.crt").c_str(), (tls_dir + "/client.key").c_str(),
                      nullptr);
  }
  mosquitto_message_callback_set(client_, [](mosquitto*, void* self, const mosquitto_message* m) {
    auto& p = *static_cast<Peer*>(self);
    std::lock_guard lock(p.mutex_);
    p.got_.emplace_back(m->topic, std::string(static_cast<const char*>(m->payload),
                                              static_cast<std::size_t>(m->payloadlen)));
    p.cv_.notify_all();
  });
  mosquitto_publish_callback_set(client_, [](mosquitto*, void* self, int) {
    auto& p = *static_cast<Peer*>(self);
    std::lock_guard lock(p.mutex_);
    ++p.acked_;
    p.cv_.notify_all();
  });
  mosquitto_reconnect_delay_set(client_, 1, 2, false);
  if (mosquitto_connect(client_, "127.0.0.1", port, 30) != MOSQ_ERR_SUCCESS)
    throw std::runtime_error("the test's MQTT client cannot connect");
  mosquitto_loop_start(client_);
}

Peer::~Peer() {
  mosquitto_disconnect(client_);
  mosquitto_loop_stop(client_, false);
  mosquitto_destroy(client_);
}

void Peer::subscribe(const std::string& topic) {
  mosquitto_subscribe(client_, nullptr, topic.c_str(), 1);
}

bool Peer::publish(const std::string& topic, const std::string& payload, int qos) {
  {
    std::lock_guard lock(mutex_);
    ++sent_;
  }
  const int rc = mosquitto_publish(client_, nullptr, topic.c_str(),
                                   static_cast<int>(payload.size()), payload.data(), qos, false);
  if (rc == MOSQ_ERR_SUCCESS) return true;
  std::lock_guard lock(mutex_);
  --sent_;
  return false;
}

bool Peer::flushed(double seconds) {
  std::unique_lock lock(mutex_);
  return cv_.wait_for(lock, std::chrono::duration<double>(seconds),
                      [&] { return acked_ >= sent_; });
}

std::vector<std::string> Peer::messages(const std::string& topic, std::size_t count,
                                        double seconds) {
  std::unique_lock lock(mutex_);
  auto of_topic = [&] {
    std::vector<std::string> out;
    for (const auto& [t, p] : got_) {
      bool match = false;
      mosquitto_topic_matches_sub(topic.c_str(), t.c_str(), &match);
      if (match) out.push_back(p);
    }
    return out;
  };
  cv_.wait_for(lock, std::chrono::duration<double>(seconds),
               [&] { return of_topic().size() >= count; });
  return of_topic();
}

bool make_test_certificates(const std::string& dir) {
  const std::string d = "'" + dir + "'";
  const std::string cmd =
      "cd " + d +
      " && openssl req -x509 -newkey rsa:2048 -nodes -days 2 -subj /CN=driftflow-test-ca"
      " -keyout ca.key -out ca.crt"
      " && openssl req -newkey rsa:2048 -nodes -subj /CN=127.0.0.1 -keyout server.key -out "
      "server.csr"
      " && printf 'subjectAltName=IP:127.0.0.1\\n' > san.ext"
      " && openssl x509 -req -in server.csr -CA ca.crt -CAkey ca.key -CAcreateserial -days 2"
      " -extfile san.ext -out server.crt"
      " && openssl req -newkey rsa:2048 -nodes -subj /CN=driftflow-test-client -keyout client.key"
      " -out client.csr"
      " && openssl x509 -req -in client.csr -CA ca.crt -CAkey ca.key -CAcreateserial -days 2"
      " -out client.crt";
  const int rc = std::system(("(" + cmd + ") > " + d + "/openssl.log 2>&1").c_str());
  if (rc != 0) std::printf("openssl failed:\n%s\n", read_file(dir + "/openssl.log").c_str());
  return rc == 0;
}

}  // namespace test
