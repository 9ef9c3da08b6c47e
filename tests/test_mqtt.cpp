// The mqtt source and sink against a real broker (Debian's mosquitto, started by each test on
// 127.0.0.1 and a free port). Skipped, saying so, where mosquitto is not installed.
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <fcntl.h>
#include <filesystem>
#include <sys/stat.h>
#include <thread>
#include <unistd.h>

#include <doctest/doctest.h>

#include <driftflow/pipeline.hpp>

#include "mqtt_peer.hpp"
#include "support.hpp"

using namespace driftflow;

namespace {

bool need_broker() {
  if (test::Broker::program()) return true;
  std::printf(
      "SKIPPED: mosquitto (the MQTT broker) is not installed; "
      "bash scripts/install-deps.sh installs it\n");
  return false;
}

// The shipped MPU-6050 recording's rows (no header), and its header.
std::vector<std::string> mpu_rows(std::string* header = nullptr) {
  std::vector<std::string> lines = test::lines_of(test::read_file(test::kMpu));
  if (header) *header = lines.front();
  lines.erase(lines.begin());
  while (!lines.empty() && lines.back().empty()) lines.pop_back();
  return lines;
}

const char* kStages = R"(
stages:
  - {type: outlier_clip}
  - {type: normalise}
  - {type: cc_estimate}
  - {type: neighbours}
  - {type: akf}
)";

// Runs a pipeline on a thread of its own (the live source waits for messages).
class Background {
 public:
  explicit Background(PipelineSpec spec) : spec_(std::move(spec)) {
    thread_ = std::thread([this] {
      try {
        summary_ = run_pipeline(spec_);
      } catch (const std::exception& e) {
        error_ = e.what();
      }
      done_ = true;
    });
  }
  ~Background() {
    if (thread_.joinable()) thread_.join();
  }
  const RunSummary& wait() {
    thread_.join();
    if (!error_.empty()) FAIL("the run threw: " << error_);
    return summary_;
  }
  // The run's error: what it threw, or the summary's error ("" for a run that did not fail).
  std::string error() {
    thread_.join();
    return !error_.empty() ? error_ : summary_.error;
  }

 private:
  PipelineSpec spec_;
  RunSummary summary_;
  std::string error_;
  std::atomic<bool> done_{false};
  std::thread thread_;
};

// Waits for the source's "online" on its status topic: subscribed, so nothing published after
// it is lost.
void wait_online(test::Peer& watcher, const std::string& topic) {
  const std::vector<std::string> m = watcher.messages(topic, 1, 20);
  REQUIRE_MESSAGE(!m.empty(), "the mqtt source never said online on " << topic);
  CHECK(m.front() == "online");
}

}  // namespace

TEST_CASE(
    "mqtt: a recording published line by line comes out of the mqtt and csv sinks equal "
    "bit for bit to driftflow run on the file") {
  if (!need_broker()) return;
  test::Broker broker;
  const std::string dir = test::temp_dir("mqtt-bitwise");
  const std::string file = test::kMpu;
  const PipelineSpec from_file = load_pipeline_text(
      "pipeline: f\nprior: 5000\nsources:\n  - {type: file, device: mpu, path: '" + file +
          "', time: t_s, columns: [gx_lsb, gy_lsb, gz_lsb]}\n" + kStages +
          "sinks:\n  - {type: csv, path: '" + dir + "/file.csv'}\n",
      dir + "/f.yaml", dir, builtin_stages());
  const RunSummary want = run_pipeline(from_file);
  REQUIRE(want.status == RunSummary::Status::complete);

  test::Peer peer(broker.port());
  peer.subscribe("imu/mpu/gyro/comp");
  peer.subscribe("test/status");
  Background run(load_pipeline_text(
      "pipeline: m\nprior: 5000\nsources:\n  - {type: mqtt, broker: '" + broker.address() +
          "', topic: imu/mpu/gyro, device: mpu, time: t_s, columns: [gx_lsb, gy_lsb, gz_lsb], "
          "idle_timeout_s: 3, status_topic: test/status}\n" +
          kStages + "sinks:\n  - {type: csv, path: '" + dir +
          "/mqtt.csv'}\n  - {type: mqtt, broker: '" + broker.address() +
          "', topic: '{topic}/comp'}\n",
      dir + "/m.yaml", dir, builtin_stages()));
  wait_online(peer, "test/status");
  const std::vector<std::string> rows = mpu_rows();
  for (const std::string& r : rows) REQUIRE(peer.publish("imu/mpu/gyro", r));
  REQUIRE(peer.flushed(30));
  const RunSummary& got = run.wait();
  REQUIRE(got.status == RunSummary::Status::complete);
  REQUIRE(got.rows_written.size() == 1);
  CHECK(got.rows_written[0] == rows.size());
  // The csv sink's file, byte for byte: the same rows and the same compensated values.
  CHECK(test::read_file(dir + "/mqtt.csv") == test::read_file(dir + "/file.csv"));
  // The mqtt sink's messages, in order, are the csv sink's rows without the header.
  std::string published;
  for (const std::string& m : peer.messages("imu/mpu/gyro/comp", 1, 10)) published += m;
  std::string file_rows = test::read_file(dir + "/file.csv");
  file_rows.erase(0, file_rows.find('\n') + 1);
  CHECK(published == file_rows);
}

TEST_CASE("mqtt: a wildcard subscription gives one device per topic") {
  if (!need_broker()) return;
  test::Broker broker;
  const std::string dir = test::temp_dir("mqtt-wildcard");
  test::Peer peer(broker.port());
  peer.subscribe("test/status");
  Background run(load_pipeline_text(
      "pipeline: w\nprior: 500\nsources:\n  - {type: mqtt, broker: '" + broker.address() +
          "', topic: imu/+/gyro, device: '{topic[1]}', columns: [gx], time: t, discover_s: 1, "
          "idle_timeout_s: 2, status_topic: test/status, format: json}\n" +
          kStages + "sinks:\n  - {type: csv, path: '" + dir + "/{device}.csv'}\n",
      dir + "/w.yaml", dir, builtin_stages()));
  wait_online(peer, "test/status");
  test::Noise noise(7);
  for (int i = 0; i < 900; ++i) {
    for (const char* d : {"a", "b", "c"}) {
      char json[96];
      std::snprintf(json, sizeof json, "{\"t\": %.2f, \"gx\": %.9f}", i * 0.01, noise.normal());
      REQUIRE(peer.publish(std::string("imu/") + d + "/gyro", json));
    }
  }
  REQUIRE(peer.flushed(30));
  const RunSummary& got = run.wait();
  REQUIRE(got.status == RunSummary::Status::complete);
  CHECK(got.lanes == std::vector<std::string>{"a.gx", "b.gx", "c.gx"});
  CHECK(got.rows_written == std::vector<std::uint64_t>{900, 900, 900});
  for (const char* d : {"a", "b", "c"}) {
    CHECK(test::read_column(dir + "/" + d + ".csv", "gx_comp").size() == 900);
  }
}

TEST_CASE("mqtt: a broker stopped and restarted mid-stream is survived, the loss counted") {
  if (!need_broker()) return;
  test::Broker broker;
  const std::string dir = test::temp_dir("mqtt-restart");
  test::Peer watcher(broker.port());
  watcher.subscribe("test/status");
  Background run(load_pipeline_text(
      "pipeline: r\nprior: 500\nsources:\n  - {type: mqtt, broker: '" + broker.address() +
          "', topic: imu/r/gyro, device: r, columns: [gx], time: t, idle_timeout_s: 4, "
          "status_topic: test/status}\n" +
          kStages + "sinks:\n  - {type: csv, path: '" + dir +
          "/r.csv'}\n  - {type: report, path: '" + dir + "'}\n",
      dir + "/r.yaml", dir, builtin_stages()));
  wait_online(watcher, "test/status");
  // A publisher of its own that reconnects too; what it could not publish while the broker was
  // away, and what the broker lost when it was killed, the source must count as lost.
  const int rows = 3200;
  {
    test::Peer publisher(broker.port());
    test::Noise noise(3);
    for (int i = 0; i < rows; ++i) {
      if (i == 600) {
        broker.stop();
        std::this_thread::sleep_for(std::chrono::milliseconds(1500));
        broker.start();
      }
      char line[64];
      std::snprintf(line, sizeof line, "%.2f,%.9f", i * 0.01, noise.normal());
      publisher.publish("imu/r/gyro", line, 0);
      std::this_thread::sleep_for(std::chrono::microseconds(2500));
    }
    publisher.flushed(10);
  }
  const RunSummary& got = run.wait();
  REQUIRE(got.status == RunSummary::Status::complete);
  REQUIRE(got.faults.size() == 1);
  const SourceFaults& f = got.faults[0];
  MESSAGE("written " << got.rows_written[0] << ", lost " << f.lost_samples << ", reconnects "
                     << f.reconnects << ", away " << f.away_s << " s");
  CHECK(f.reconnects >= 1);
  CHECK(f.away_s > 1.0);
  CHECK(f.lost_samples > 0);
  // Every row published is either written or counted as lost.
  CHECK(got.rows_written[0] + f.lost_samples == rows);
  CHECK(test::read_file(dir + "/report.json").find("\"reconnects\": ") != std::string::npos);
}

TEST_CASE("mqtt: malformed payloads are counted under bad_rows and skipped") {
  if (!need_broker()) return;
  test::Broker broker;
  const std::string dir = test::temp_dir("mqtt-malformed");
  test::Peer peer(broker.port());
  peer.subscribe("test/status");
  Background run(load_pipeline_text(
      "pipeline: b\nprior: 500\nsources:\n  - {type: mqtt, broker: '" + broker.address() +
          "', topic: imu/b, device: b, columns: [gx, gy], time: t, idle_timeout_s: 2, "
          "status_topic: test/status}\n" +
          kStages + "sinks:\n  - {type: csv, path: '" + dir + "/b.csv'}\n",
      dir + "/b.yaml", dir, builtin_stages()));
  wait_online(peer, "test/status");
  test::Noise noise(5);
  int good = 0;
  for (int i = 0; i < 800; ++i) {
    char line[96];
    std::snprintf(line, sizeof line, "%.2f,%.9f,%.9f", i * 0.01, noise.normal(), noise.normal());
    REQUIRE(peer.publish("imu/b", line));
    ++good;
    if (i == 100) REQUIRE(peer.publish("imu/b", "abc"));       // not numbers, wrong count
    if (i == 400) REQUIRE(peer.publish("imu/b", "4.01,0.5"));  // a value missing
    if (i == 500) REQUIRE(peer.publish("imu/b", std::string("\x01\xff,\x02,", 6)));  // bytes
    if (i == 600) REQUIRE(peer.publish("imu/b", ""));  // no line: once counted nowhere
  }
  REQUIRE(peer.flushed(30));
  const RunSummary& got = run.wait();
  REQUIRE(got.status == RunSummary::Status::complete);
  // "abc" and "4.01,0.5" have the wrong number of fields: no row. The bytes are three fields
  // that are no numbers: a row, held at each lane's last good value after the prior window,
  // with its time unreadable. The empty message gives no row. One bad row on each lane for each.
  CHECK(got.rows_written[0] == static_cast<std::uint64_t>(good) + 1);
  CHECK(got.faults[0].time_unreadable == 1);
  REQUIRE(got.faults[0].lanes.size() == 2);
  CHECK(got.faults[0].lanes[0].bad_rows == 4);
  CHECK(got.faults[0].lanes[1].bad_rows == 4);
}

TEST_CASE("mqtt: two topics that give one device name fail the run before it begins") {
  // imu/r1/gyro and imu/r1_gyro are both device imu_r1_gyro under {topic}: their samples once
  // went into one filter, interleaved.
  if (!need_broker()) return;
  test::Broker broker;
  const std::string dir = test::temp_dir("mqtt-clash");
  test::Peer peer(broker.port());
  peer.subscribe("test/status");
  Background run(load_pipeline_text(
      "pipeline: c\nprior: 500\nsources:\n  - {type: mqtt, broker: '" + broker.address() +
          "', topic: 'imu/#', columns: [gx], discover_s: 1, idle_timeout_s: 2, "
          "status_topic: test/status}\n" +
          kStages + "sinks:\n  - {type: csv, path: '" + dir + "/{device}.csv'}\n",
      dir + "/c.yaml", dir, builtin_stages()));
  wait_online(peer, "test/status");
  for (int i = 0; i < 20; ++i) {
    REQUIRE(peer.publish("imu/r1/gyro", std::to_string(i)));
    REQUIRE(peer.publish("imu/r1_gyro", std::to_string(i)));
  }
  REQUIRE(peer.flushed(30));
  const std::string error = run.error();
  CHECK(error.find("topics imu/r1/gyro and imu/r1_gyro both give device 'imu_r1_gyro'") !=
        std::string::npos);
  CHECK_FALSE(std::filesystem::exists(dir + "/imu_r1_gyro.csv"));
}

TEST_CASE("mqtt: a device template's level the topic lacks, a sink topic with a wildcard") {
  // Both were accepted: every message was then dropped as another topic's, or every publish
  // failed at the broker, with status 0.
  const auto problem = [](const std::string& source, const std::string& sink) {
    try {
      (void)load_pipeline_text("pipeline: t\nsources:\n  - {type: mqtt, topic: imu/+/gyro, " +
                                   source + "columns: [gx]}\nsinks:\n  - {type: mqtt, " + sink +
                                   "}\n",
                               "t.yaml", ".", builtin_stages());
    } catch (const std::exception& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  CHECK(problem("device: '{topic[5]}', ", "")
            .find("topic imu/+/gyro has 3 levels, so {topic[5]} names none") != std::string::npos);
  CHECK(problem("device: '{nope}', ", "").find("a template takes {topic} or {topic[i]}") !=
        std::string::npos);
  CHECK(problem("", "") == "");  // the defaults are fine
  CHECK(problem("", "topic: 'out/#'").find("a topic published to holds no wildcard") !=
        std::string::npos);
  CHECK(problem("", "topic: ''").find("topic is empty") != std::string::npos);
}

TEST_CASE("mqtt: TLS with a test certificate, the client's too, written as tls: {ca, cert, key}") {
  if (!need_broker()) return;
  const std::string certs = test::temp_dir("mqtt-tls-certs");
  REQUIRE(test::make_test_certificates(certs));
  test::Broker broker("cafile " + certs + "/ca.crt\ncertfile " + certs + "/server.crt\nkeyfile " +
                      certs + "/server.key\nrequire_certificate true\n");
  const std::string dir = test::temp_dir("mqtt-tls");
  test::Peer peer(broker.port(), certs);
  peer.subscribe("test/status");
  Background run(load_pipeline_text(
      "pipeline: t\nprior: 500\nsources:\n  - type: mqtt\n    broker: '" + broker.address() +
          "'\n    topic: imu/t\n    device: t\n    columns: [gx]\n    idle_timeout_s: 2\n"
          "    status_topic: test/status\n    tls: {ca: '" +
          certs + "/ca.crt', cert: '" + certs + "/client.crt', key: '" + certs + "/client.key'}\n" +
          kStages + "sinks:\n  - {type: csv, path: '" + dir + "/t.csv'}\n",
      dir + "/t.yaml", dir, builtin_stages()));
  wait_online(peer, "test/status");
  test::Noise noise(11);
  for (int i = 0; i < 700; ++i) REQUIRE(peer.publish("imu/t", std::to_string(noise.normal())));
  REQUIRE(peer.flushed(30));
  const RunSummary& got = run.wait();
  REQUIRE(got.status == RunSummary::Status::complete);
  CHECK(got.rows_written[0] == 700);
  // Without the CA the broker's certificate is not trusted: a clear error, before any row.
  const PipelineSpec untrusted = load_pipeline_text(
      "pipeline: u\nprior: 500\nsources:\n  - {type: mqtt, broker: '" + broker.address() +
          "', topic: imu/t, device: t, columns: [gx], connect_timeout_s: 3}\n" + kStages +
          "sinks:\n  - {type: csv, path: '" + dir + "/u.csv'}\n",
      dir + "/u.yaml", dir, builtin_stages());
  CHECK_THROWS_WITH_AS(run_pipeline(untrusted),
                       doctest::Contains("cannot connect to the MQTT broker"), IoError);
}

TEST_CASE("mqtt: mosquitto_sub | driftflow filter - --output - gives the outputs of the file") {
  if (!need_broker()) return;
  if (std::system("command -v mosquitto_sub > /dev/null && command -v mosquitto_pub > /dev/null") !=
      0) {
    std::printf(
        "SKIPPED: mosquitto_sub and mosquitto_pub (mosquitto-clients) are not installed; "
        "bash scripts/install-deps.sh installs them\n");
    return;
  }
  test::Broker broker;
  const std::string dir = test::temp_dir("mqtt-pipe");
  const std::string file = test::kMpu;
  const std::string port = std::to_string(broker.port());
  const std::size_t lines = mpu_rows().size() + 1;
  // A persistent session subscribed first (-c -E), so that the broker keeps every line that
  // mosquitto_pub -l sends for it; the second mosquitto_sub takes them over and ends after the
  // last (-C), header and rows.
  const std::string sub =
      "mosquitto_sub -h 127.0.0.1 -p " + port + " -q 1 -c -i driftflow-pipe -t imu/gyro";
  REQUIRE(std::system((sub + " -E").c_str()) == 0);
  REQUIRE(std::system(
              ("mosquitto_pub -h 127.0.0.1 -p " + port + " -q 1 -t imu/gyro -l < '" + file + "'")
                  .c_str()) == 0);
  const test::Run piped = test::driftflow(
      "--version > /dev/null && " + sub + " -C " + std::to_string(lines) + " | " + test::cli() +
      " filter - --columns gx_lsb,gy_lsb,gz_lsb --time t_s --output -");
  const test::Run direct =
      test::driftflow("filter '" + file + "' --columns gx_lsb,gy_lsb,gz_lsb --time t_s --output -");
  REQUIRE(direct.status == 0);
  CHECK(piped.status == 0);
  CHECK(piped.out.size() > 9000 * 30);
  CHECK(piped.out == direct.out);
  // Messages of rows alone, with the header put in front as the README says.
  const std::string rows_only = dir + "/rows.csv";
  std::string header;
  test::write_file(rows_only, test::joined(mpu_rows(&header)));
  REQUIRE(std::system((sub + " -E").c_str()) == 0);
  REQUIRE(std::system(("mosquitto_pub -h 127.0.0.1 -p " + port + " -q 1 -t imu/gyro -l < '" +
                       rows_only + "'")
                          .c_str()) == 0);
  const test::Run echoed = test::driftflow(
      "--version > /dev/null && (echo " + header + "; " + sub + " -C " + std::to_string(lines - 1) +
      ") | " + test::cli() + " filter - --columns gx_lsb,gy_lsb,gz_lsb --time t_s --output -");
  CHECK(echoed.status == 0);
  CHECK(echoed.out == direct.out);
}

TEST_CASE("mqtt: pipelines/mqtt_example.yaml runs against a broker, as the README says") {
  if (!need_broker()) return;
  test::Broker broker;
  const std::string dir = test::temp_dir("mqtt-example");
  std::filesystem::copy(test::repo("pipelines/mqtt_example.yaml"), dir + "/mqtt_example.yaml");
  test::Peer peer(broker.port());
  peer.subscribe("imu/+/gyro/comp");
  peer.subscribe("driftflow/mqtt-example/status");
  // As printed, with the test broker's port and an end when the data stop.
  test::Process run(
      {"run", dir + "/mqtt_example.yaml", "--set", "sources[0].broker=" + broker.address(), "--set",
       "sinks[0].broker=" + broker.address(), "--set", "sources[0].idle_timeout_s=3"});
  wait_online(peer, "driftflow/mqtt-example/status");
  // The MPU-6050 recording as its serial line sends it: gx,gy,gz.
  std::size_t rows = 0;
  for (const std::string& r : mpu_rows()) {
    REQUIRE(peer.publish("imu/robot1/gyro", r.substr(r.find(',') + 1)));
    ++rows;
  }
  REQUIRE(peer.flushed(30));
  REQUIRE(run.wait_or_kill(120) == 0);
  std::size_t got = 0;
  for (const std::string& m : peer.messages("imu/robot1/gyro/comp", 1, 10))
    got += test::lines_of(m).size();
  CHECK(got == rows);
  const std::string report = test::read_file(dir + "/out/mqtt-example/report.json");
  CHECK(report.find("\"robot1.gx\"") != std::string::npos);
}

TEST_CASE("mqtt: Ctrl-C ends the wait for a broker that is not there, at once") {
  // It once waited the whole connect_timeout_s (here 60 s), the signal or not.
  const std::string dir = test::temp_dir("mqtt-connect-sigint");
  test::write_file(dir + "/p.yaml",
                   "pipeline: c\nprior: 500\nsources:\n  - {type: mqtt, broker: '127.0.0.1:9', "
                   "topic: imu/x, device: x, columns: [gx], connect_timeout_s: 60}\n" +
                       std::string(kStages) + "sinks:\n  - {type: csv, path: x.csv}\n");
  test::Process p({"run", dir + "/p.yaml", "--quiet"});
  std::this_thread::sleep_for(std::chrono::milliseconds(1000));
  const auto sent = std::chrono::steady_clock::now();
  p.signal(SIGINT);
  CHECK(p.wait_or_kill(30) == 128 + SIGINT);
  CHECK(std::chrono::steady_clock::now() - sent < std::chrono::seconds(10));
}

TEST_CASE("mqtt: a sink broker that hangs does not hold the run: Ctrl-C ends it") {
  // A broker that stops answering keeps its connection up: the sink once waited on it for as
  // long as it hung, Ctrl-C or not.
  if (!need_broker()) return;
  test::Broker broker;
  const std::string dir = test::temp_dir("mqtt-frozen-sink");
  const std::string fifo = dir + "/in.csv";
  REQUIRE(::mkfifo(fifo.c_str(), 0644) == 0);
  test::write_file(
      dir + "/p.yaml",
      "pipeline: z\nprior: 500\nsources:\n  - {type: file, path: in.csv, device: z}\n" +
          std::string(kStages) + "sinks:\n  - {type: mqtt, broker: '" + broker.address() +
          "', topic: out/z, queue_limit: 2}\n");
  test::Process p({"run", dir + "/p.yaml", "--quiet"});
  std::string header;
  const std::vector<std::string> rows = mpu_rows(&header);
  std::signal(SIGPIPE, SIG_IGN);  // the run's end of the FIFO closes while it is written
  const int fd = ::open(fifo.c_str(), O_WRONLY);  // opens when the run opens its end
  REQUIRE(fd >= 0);
  const auto put = [fd](const std::string& text) {
    for (std::size_t at = 0; at < text.size();) {
      const ssize_t n = ::write(fd, text.data() + at, text.size() - at);
      if (n <= 0) return;
      at += static_cast<std::size_t>(n);
    }
  };
  std::string first = header + "\n", rest;
  for (std::size_t i = 0; i < 2000; ++i) first += rows[i] + "\n";
  for (std::size_t i = 2000; i < 6000; ++i) rest += rows[i] + "\n";
  put(first);
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  broker.freeze(true);
  // On a thread: with the sink held up, the run may stop reading, and the FIFO fills.
  std::thread writer([&] { put(rest); });
  std::this_thread::sleep_for(std::chrono::milliseconds(1000));
  const auto sent = std::chrono::steady_clock::now();
  p.signal(SIGINT);
  const int status = p.wait_or_kill(60);
  writer.join();  // the run's end is closed by now: the write ends (EPIPE)
  ::close(fd);
  broker.freeze(false);
  CHECK(status == 128 + SIGINT);
  CHECK(std::chrono::steady_clock::now() - sent < std::chrono::seconds(10));
}

TEST_CASE("mqtt: a credentials file with Windows line ends works, and a folder is named as one") {
  // The \r was once sent as part of the user and the password ("Malformed UTF-8").
  if (!need_broker()) return;
  const std::string dir = test::temp_dir("mqtt-credentials");
  test::write_file(dir + "/passwd", "");
  REQUIRE(std::system(("mosquitto_passwd -b '" + dir + "/passwd' robot 's3cret' >/dev/null 2>&1")
                          .c_str()) == 0);
  test::Broker broker("allow_anonymous false\npassword_file " + dir + "/passwd\n");
  test::write_file(dir + "/cred.txt", "robot\r\ns3cret\r\n");
  const auto pipeline = [&](const std::string& credentials) {
    return "pipeline: k\nprior: 500\nsources:\n  - {type: file, path: '" + test::kMpu +
           "', device: k, columns: [gx_lsb]}\n" + std::string(kStages) +
           "sinks:\n  - {type: mqtt, broker: '" + broker.address() + "', topic: out/k, " +
           "credentials: '" + credentials + "', connect_timeout_s: 5}\n";
  };
  const RunSummary ok = run_pipeline(
      load_pipeline_text(pipeline(dir + "/cred.txt"), dir + "/k.yaml", dir, builtin_stages()));
  CHECK_MESSAGE(ok.status == RunSummary::Status::complete, ok.error);
  // Refused as the run begins ("the first line (user) is empty" before).
  try {
    (void)run_pipeline(load_pipeline_text(pipeline(dir), dir + "/k.yaml", dir, builtin_stages()));
    FAIL("no error");
  } catch (const std::exception& e) {
    CHECK(std::string(e.what()).find("is a folder") != std::string::npos);
  }
  // A URL's scheme is refused when the pipeline is checked, not taken for the host.
  try {
    (void)load_pipeline_text(
        "pipeline: u\nsources:\n  - {type: mqtt, broker: 'mqtt://127.0.0.1:1883', topic: a, "
        "device: a, columns: [gx]}\nsinks: []\n",
        dir + "/u.yaml", dir, builtin_stages());
    FAIL("no error");
  } catch (const std::exception& e) {
    CHECK(std::string(e.what()).find("without mqtt://") != std::string::npos);
  }
}

TEST_CASE("mqtt: a sink that cannot start leaves no output of the sinks before it") {
  // The csv sink of a live source writes its file in place from the start: it was once left
  // holding its header when the mqtt sink after it found no broker.
  if (!need_broker()) return;
  test::Broker broker;
  const std::string dir = test::temp_dir("mqtt-sink-start");
  test::Peer peer(broker.port());
  peer.subscribe("test/status");
  Background run(load_pipeline_text(
      "pipeline: s\nprior: 500\nsources:\n  - {type: mqtt, broker: '" + broker.address() +
          "', topic: imu/+/gyro, device: '{topic[1]}', columns: [gx], discover_s: 0.5, "
          "idle_timeout_s: 2, status_topic: test/status}\n" +
          kStages + "sinks:\n  - {type: csv, path: '" + dir +
          "/{device}.csv'}\n  - {type: mqtt, broker: '127.0.0.1:9', topic: out/s, "
          "connect_timeout_s: 1}\n",
      dir + "/s.yaml", dir, builtin_stages()));
  wait_online(peer, "test/status");
  for (int i = 0; i < 50; ++i) REQUIRE(peer.publish("imu/r1/gyro", std::to_string(i % 7)));
  REQUIRE(peer.flushed(30));
  const std::string error = run.error();
  CHECK(error.find("cannot connect to the MQTT broker mqtt://127.0.0.1:9") != std::string::npos);
  CHECK_FALSE(std::filesystem::exists(dir + "/r1.csv"));
}

TEST_CASE("mqtt: the JSON sink writes a bad cell as null, not as the value held") {
  // The csv sink writes the row as read; the JSON sink once wrote the last good value (held)
  // for a cell that was no number, and 0 for an empty one.
  if (!need_broker()) return;
  test::Broker broker;
  const std::string dir = test::temp_dir("mqtt-json-null");
  test::Peer peer(broker.port());
  peer.subscribe("test/status");
  peer.subscribe("imu/j/comp");
  Background run(load_pipeline_text(
      "pipeline: j\nprior: 500\nsources:\n  - {type: mqtt, broker: '" + broker.address() +
          "', topic: imu/j, device: j, columns: [gx, gy], idle_timeout_s: 2, "
          "status_topic: test/status}\n" +
          kStages + "sinks:\n  - {type: mqtt, broker: '" + broker.address() +
          "', topic: '{topic}/comp', format: json}\n",
      dir + "/j.yaml", dir, builtin_stages()));
  wait_online(peer, "test/status");
  test::Noise noise(11);
  for (int i = 0; i < 600; ++i) {
    const std::string row =
        i == 550 ? "abc," + std::to_string(noise.normal())
                 : std::to_string(noise.normal()) + "," + std::to_string(noise.normal());
    REQUIRE(peer.publish("imu/j", row));
  }
  REQUIRE(peer.flushed(30));
  const RunSummary& got = run.wait();
  REQUIRE(got.status == RunSummary::Status::complete);
  std::size_t nulls = 0;
  for (const std::string& m : peer.messages("imu/j/comp", 1, 10)) {
    nulls += m.find("\"gx\":null") != std::string::npos ? 1 : 0;
  }
  CHECK(nulls == 1);
}

TEST_CASE("mqtt: a refused connection says so, and a TLS file that cannot be read is named") {
  // Both once waited out connect_timeout_s to say "no answer", or said "Invalid function
  // arguments provided".
  const std::string dir = test::temp_dir("mqtt-refused");
  const auto error = [&](const std::string& extra) {
    try {
      (void)run_pipeline(load_pipeline_text(
          "pipeline: r\nprior: 500\nsources:\n  - {type: mqtt, broker: '127.0.0.1:9', topic: a, "
          "device: a, columns: [gx], connect_timeout_s: 1" +
              extra + "}\nstages: [{type: ar1_kf}]\nsinks: [{type: csv, path: a.csv}]\n",
          dir + "/r.yaml", dir, builtin_stages()));
    } catch (const std::exception& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  CHECK(error("").find("(the first try: Connection refused)") != std::string::npos);
  CHECK(error(", tls_ca: " + dir + "/none.crt")
            .find("tls_ca " + dir + "/none.crt: not a file that can be read") != std::string::npos);
}
