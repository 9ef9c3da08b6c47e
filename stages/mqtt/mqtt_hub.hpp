// The mqtt source's connection and the queues of its devices: libmosquitto's thread puts each
// message into its device's inbox, each device's own thread takes them out in order.
//
// Threading: receive() runs on libmosquitto's thread, the rest on the devices' and the run's;
// all under one lock. Lifetime: the devices share the hub; its connection (and so
// libmosquitto's thread) ends first when it goes.
#pragma once

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <driftflow/error.hpp>
#include <driftflow/pipeline.hpp>

#include "engine/text.hpp"
#include "mqtt/mqtt_client.hpp"
#include "mqtt/mqtt_params.hpp"
#include "mqtt/mqtt_payload.hpp"

namespace driftflow::mqtt {

using Clock = std::chrono::steady_clock;

// The fields of a payload: `fields`, or the time field then the columns.
inline std::vector<std::string> fields_of(const ParamValues& v) {
  std::vector<std::string> f = v.list(source_mqtt::fields);
  if (!f.empty()) return f;
  const std::string time = v.text(source_mqtt::time);
  if (!time.empty()) f.push_back(time);
  for (const std::string& c : v.list(source_mqtt::columns)) f.push_back(c);
  return f;
}

// The messages of one device, filled by libmosquitto's thread, read by the device's.
struct Inbox {
  struct Message {
    std::string payload;
    double rx = 0;  // seconds since the connection was made
  };
  std::deque<Message> messages;
  std::string topic;           // the first topic heard for it: the only one it takes
  std::uint64_t overflow = 0;  // messages dropped
  Clock::time_point last = Clock::now();
};

// One connection and the inboxes of its devices.
class Hub {
 public:
  Hub(const ParamValues& v, const SourceContext& ctx)
      : pattern_(v.text(source_mqtt::device)),
        limit_(static_cast<std::size_t>(v.integer(source_mqtt::queue_limit))),
        stop_(ctx.stop) {
    for (const std::string& d : v.list(source_mqtt::devices)) inbox_[d];
    fixed_ = !inbox_.empty();
    if (!names_from_topic(pattern_) && !fixed_) {
      inbox_[pattern_];
      fixed_ = true;
    }
    ConnectionOptions o = connection_options(v);
    o.subscriptions = {v.text(source_mqtt::topic)};
    o.stop = ctx.stop;
    connection_ = std::make_unique<Connection>(
        std::move(o), [this](const std::string& t, std::string p) { receive(t, std::move(p)); });
  }
  ~Hub() { connection_.reset(); }  // libmosquitto's thread ends before the inboxes go

  // Without a device list: waits for the first message, then discover_s more, and fixes the
  // devices heard by then. False when stopped (or idle) before any message came. Throws
  // driftflow::Error when two topics heard gave one device name (two sensors in one filter).
  bool discover(double discover_s, double idle_s) {
    std::unique_lock lock(mutex_);
    const auto start = Clock::now();
    while (inbox_.empty()) {
      arrived_.wait_for(lock, std::chrono::milliseconds(50));
      if (stopped()) return false;
      if (idle_s > 0 && Clock::now() - start > std::chrono::duration<double>(idle_s)) return false;
    }
    const auto until = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                          std::chrono::duration<double>(discover_s));
    while (Clock::now() < until && !stopped()) arrived_.wait_until(lock, until);
    fixed_ = true;
    if (!clash_.empty()) throw Error(clash_);
    return !inbox_.empty();
  }

  // Messages that named no device, and the first of them: "on imu/x/y (device template
  // '{topic[5]}' gives no name for it)", or "" when there was none.
  std::string unnamed() const {
    std::lock_guard lock(mutex_);
    return first_other_;
  }

  std::vector<std::string> devices() const {
    std::lock_guard lock(mutex_);
    std::vector<std::string> out;
    for (const auto& [name, box] : inbox_) out.push_back(name);
    return out;
  }

  // Takes the device's waiting messages, waiting up to `wait` for one.
  std::deque<Inbox::Message> take(const std::string& device, std::chrono::milliseconds wait,
                                  Clock::time_point& last, std::uint64_t& overflow) {
    std::unique_lock lock(mutex_);
    Inbox& box = inbox_.at(device);
    if (box.messages.empty()) arrived_.wait_for(lock, wait);
    std::deque<Inbox::Message> out;
    out.swap(box.messages);
    last = box.last;
    overflow = box.overflow;
    return out;
  }
  // The rows of the device's messages still waiting (a CSV message's lines, a JSON message as
  // one): what a stopped run read and did not take.
  std::uint64_t waiting_rows(const std::string& device) const {
    std::lock_guard lock(mutex_);
    std::uint64_t n = 0;
    for (const Inbox::Message& m : inbox_.at(device).messages) n += rows_in(m.payload);
    return n;
  }
  static std::uint64_t rows_in(const std::string& payload) {
    const auto lines = static_cast<std::uint64_t>(std::count(payload.begin(), payload.end(), '\n'));
    return lines + (!payload.empty() && payload.back() != '\n' ? 1 : 0);
  }
  std::string topic_of(const std::string& device) const {
    std::lock_guard lock(mutex_);
    return inbox_.at(device).topic;
  }
  std::uint64_t other_topics() const {
    std::lock_guard lock(mutex_);
    return other_;
  }
  Connection::Counts counts() const { return connection_->counts(); }
  bool connected() const { return connection_->connected(); }
  std::string where() const { return connection_->where(); }

 private:
  bool stopped() const { return stop_ && stop_->load(std::memory_order_relaxed); }

  // A message that names no device of the run: counted, the first one kept for the message.
  void other(const std::string& topic, const std::string& why) {
    if (other_++ == 0) first_other_ = "on " + excerpt(topic) + " (" + why + ")";
  }

  void receive(const std::string& topic, std::string payload) {
    const double rx = std::chrono::duration<double>(Clock::now() - opened_).count();
    const std::string name = device_of_topic(pattern_, topic);
    std::lock_guard lock(mutex_);
    const std::string& key = names_from_topic(pattern_) ? name : pattern_;
    auto it = inbox_.find(key);
    if (it == inbox_.end()) {
      if (fixed_ || name.empty()) {
        other(topic, name.empty() ? "the device template '" + pattern_ + "' gives it no name"
                                  : "device '" + name + "' is not one of the run's");
        return;
      }
      it = inbox_.emplace(key, Inbox{}).first;
    }
    Inbox& box = it->second;
    if (box.topic.empty()) box.topic = topic;
    if (box.topic != topic) {
      // A device is one topic: two sensors' samples in one filter would be neither's. While
      // the devices are being found it fails the run before it begins; later the messages are
      // counted as other topics'.
      if (!fixed_ && clash_.empty()) {
        clash_ = "topics " + excerpt(box.topic) + " and " + excerpt(topic) + " both give device '" +
                 key + "' (device: " + pattern_ +
                 "): give device a template that tells them apart, such as {topic[1]}";
      }
      other(topic, "device '" + key + "' takes " + excerpt(box.topic) + " only");
      return;
    }
    box.last = Clock::now();
    if (box.messages.size() >= limit_) {
      ++box.overflow;
      return;
    }
    box.messages.push_back({std::move(payload), rx});
    arrived_.notify_all();
  }

  std::string pattern_;
  std::size_t limit_;
  const std::atomic<bool>* stop_;
  const Clock::time_point opened_ = Clock::now();
  mutable std::mutex mutex_;
  std::condition_variable arrived_;
  std::map<std::string, Inbox> inbox_;
  bool fixed_ = false;
  std::uint64_t other_ = 0;
  std::string first_other_, clash_;
  std::unique_ptr<Connection> connection_;  // last: made once the rest is ready
};

}  // namespace driftflow::mqtt
