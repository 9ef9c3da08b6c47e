// The serial source: comma-separated lines from a serial port (or anything that reads like
// one: a pseudo-terminal, a FIFO), one lane per field.
#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fcntl.h>
#include <optional>
#include <poll.h>
#include <sys/stat.h>
#include <termios.h>
#include <thread>
#include <unistd.h>

#include <driftflow/error.hpp>
#include <driftflow/pipeline.hpp>

#include "engine/builtin.hpp"
#include "engine/sample_guard.hpp"
#include "engine/table.hpp"
#include "engine/time_track.hpp"
#include "source_file/csv.hpp"
#include "source_params.hpp"
#include "source_serial/serial_lines.hpp"

namespace driftflow {

namespace {

namespace serial_params {
inline constexpr ParamSpec port{.name = "port",
                                .type = ParamType::text,
                                .doc = "the device, e.g. /dev/ttyUSB0 or a /dev/serial/by-id link",
                                .required = true};
inline constexpr ParamSpec device{.name = "device",
                                  .type = ParamType::text,
                                  .doc = "the device's name; lanes are named <device>.<column>",
                                  .required = true};
inline constexpr ParamSpec baud{.name = "baud",
                                .type = ParamType::integer,
                                .unit = "bit/s",
                                .min = 50,
                                .max = 4000000,
                                .default_value = 115200,
                                .doc = "line speed (a standard rate)"};
inline constexpr ParamSpec columns{
    .name = "columns",
    .type = ParamType::text_list,
    .doc = "names of the comma-separated fields of each line, in order (the time field too)",
    .required = true};
inline constexpr ParamSpec time{
    .name = "time",
    .type = ParamType::text,
    .doc =
        "the field holding the device's time stamp, one of columns (not a lane); none: each "
        "line gets its receive time, a column t_rx_s"};
inline constexpr const ParamSpec& scale = source_params::scale;
inline constexpr const ParamSpec& time_unit = source_params::time_unit;
inline constexpr const ParamSpec& rate = source_params::rate;
inline constexpr const ParamSpec& latency = source_params::latency;
inline constexpr ParamSpec max_samples{.name = "max_samples",
                                       .type = ParamType::integer,
                                       .unit = "samples",
                                       .min = 1,
                                       .max = 1e15,
                                       .default_value = 0,
                                       .doc = "stop after this many samples",
                                       .has_special = true,
                                       .special_value = 0,
                                       .special_doc = "run until stopped"};
inline constexpr ParamSpec reopen_timeout{
    .name = "reopen_timeout",
    .type = ParamType::real,
    .unit = "s",
    .min = 0.01,
    .max = 1e9,
    .default_value = 0,
    .doc = "when the device goes away, keep trying to reopen it for this long",
    .has_special = true,
    .special_value = 0,
    .special_doc = "forever"};
inline constexpr ParamSpec line_max{.name = "line_max",
                                    .type = ParamType::integer,
                                    .unit = "bytes",
                                    .min = 16,
                                    .max = 1e7,
                                    .default_value = 4096,
                                    .doc = "longer lines are garbage"};
inline constexpr const ParamSpec* all[] = {
    &port, &device,      &baud,           &columns,  &time,    &time_unit,          &scale,
    &rate, &max_samples, &reopen_timeout, &line_max, &latency, &max_excursion_param};
}  // namespace serial_params

speed_t speed_of(int baud) {
  static const std::pair<int, speed_t> rates[] = {
      {50, B50},           {75, B75},           {110, B110},         {134, B134},
      {150, B150},         {200, B200},         {300, B300},         {600, B600},
      {1200, B1200},       {1800, B1800},       {2400, B2400},       {4800, B4800},
      {9600, B9600},       {19200, B19200},     {38400, B38400},     {57600, B57600},
      {115200, B115200},   {230400, B230400},   {460800, B460800},   {500000, B500000},
      {576000, B576000},   {921600, B921600},   {1000000, B1000000}, {1152000, B1152000},
      {1500000, B1500000}, {2000000, B2000000}, {2500000, B2500000}, {3000000, B3000000},
      {3500000, B3500000}, {4000000, B4000000}};
  std::string list;
  for (const auto& [b, s] : rates) {
    if (b == baud) return s;
    list += (list.empty() ? "" : ", ") + std::to_string(b);
  }
  throw Error("baud " + std::to_string(baud) + " is not a standard rate: one of " + list);
}

using Clock = std::chrono::steady_clock;

class SerialSource final : public Source {
 public:
  SerialSource(const ParamValues& v, const SourceContext& ctx)
      : ctx_(ctx),
        port_(v.text(serial_params::port)),
        device_(v.text(serial_params::device)),
        fields_(v.list(serial_params::columns)),
        speed_(speed_of(v.integer(serial_params::baud))),
        scale_(v.number(serial_params::scale)),
        max_samples_(static_cast<std::uint64_t>(v.number(serial_params::max_samples))),
        reopen_timeout_(v.number(serial_params::reopen_timeout)),
        lines_(fields_.size(), static_cast<std::size_t>(v.integer(serial_params::line_max))),
        latency_(std::chrono::duration<double, std::milli>(v.number(serial_params::latency))) {
    const std::string time = v.text(serial_params::time);
    for (std::size_t i = 0; i < fields_.size(); ++i) {
      if (fields_[i] == time) {
        time_field_ = static_cast<int>(i);
      } else {
        columns_.push_back(fields_[i]);
        lane_field_.push_back(i);
      }
    }
    static constexpr double unit_seconds[] = {1, 1e-3, 1e-6, 1e-9};
    time_seconds_ = unit_seconds[v.choice(serial_params::time_unit)];
    // Without a stamp of the device's, each line is written with the time it was received.
    if (time_field_ < 0) header_ = "t_rx_s";
    for (const std::string& f : fields_) {
      if (!header_.empty()) header_ += ',';
      header_ += csv::quote(f);
    }
    if (v.number(serial_params::rate) > 0) rate_period_ = 1.0 / v.number(serial_params::rate);
    time_ = TimeTrack(rate_period_);
    faults_.lanes.resize(columns_.size());
    last_good_.assign(columns_.size(), 0.0);
    guard_ = SampleGuard(columns_.size(), v.number(max_excursion_param));
    std::string why;
    if (!open_port(why)) throw IoError("cannot open " + port_ + ": " + why);
  }
  ~SerialSource() override {
    if (fd_ >= 0) ::close(fd_);
  }

  const std::string& device() const override { return device_; }
  const std::vector<std::string>& columns() const override { return columns_; }
  const std::string& header_text() const override { return header_; }
  std::string where() const override { return port_; }
  bool live() const override { return true; }
  double sample_period() const override { return period(); }
  double scale() const override { return scale_; }
  SourceFaults faults() const override {
    SourceFaults f = faults_;
    // As the mqtt source counts them: from the device's stamps, else its time away in periods.
    f.lost_samples = time_field_ >= 0 ? time_.lost() : lost_while_away(f.away_s, period());
    // Cut lines, and what a stop left: the lines read and not parsed, and one begun.
    f.dropped_lines = lines_.cut_lines() + (lines_.pending() ? 1 : 0);
    if (in_at_ < in_.size())
      f.dropped_lines += lines_.endings(std::string_view(in_).substr(in_at_));
    return f;
  }

  bool next(Chunk& chunk) override {
    chunk.lanes.resize(columns_.size());
    const auto begun = Clock::now();
    const std::size_t rows = ctx_.rows_per_chunk(columns_.size());
    auto full = [&] { return (max_samples_ > 0 && rows_ >= max_samples_) || chunk.rows() >= rows; };
    while (true) {
      // Bytes read before but not yet taken: a chunk or max_samples may have stopped at a line
      // in the middle of a read.
      while (in_at_ < in_.size() && !full()) take(in_[in_at_++], chunk);
      if (stopped() || full()) break;
      if (chunk.rows() > 0 && Clock::now() - begun >= latency_) break;
      if (ended_) {
        // The end of a file or a pipe ends its last line too, newline or not.
        if (lines_.pending()) take('\n', chunk);
        break;
      }
      if (fd_ < 0 && !reopen()) {
        gone_ = true;
        break;
      }
      pollfd p{fd_, POLLIN, 0};
      const int ready = ::poll(&p, 1, 50);
      if (ready < 0 && errno != EINTR) {
        lost();
        continue;
      }
      if (ready <= 0) continue;
      in_.resize(4096);
      const ssize_t n = ::read(fd_, in_.data(), in_.size());
      in_at_ = 0;
      if (n > 0) {
        in_.resize(static_cast<std::size_t>(n));
        read_at_ = since_open();  // the receive time of every line this read completes
        ++reads_;
        continue;
      }
      in_.clear();
      if (n < 0 && (errno == EAGAIN || errno == EINTR)) continue;
      if (tty_) {
        lost();  // the device went away (EIO, or 0 on a pseudo-terminal whose other end closed)
      } else {
        ended_ = true;  // the end of a file or a pipe is the end of the input
      }
    }
    chunk.period = period();
    // The loop only ends without rows when the input is over (stopped, gone, or max_samples).
    return chunk.rows() > 0;
  }

 private:
  bool stopped() const { return ctx_.stop && ctx_.stop->load(std::memory_order_relaxed); }

  bool open_port(std::string& why) {
    // A FIFO is opened for reading only: holding a write end of our own, we would never see its
    // writer close, and the run would never end. (Until a writer comes, poll() reports nothing.)
    struct stat pst {};
    const bool fifo = ::stat(port_.c_str(), &pst) == 0 && S_ISFIFO(pst.st_mode);
    const int fd =
        ::open(port_.c_str(), (fifo ? O_RDONLY : O_RDWR) | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) {
      why = std::strerror(errno);
      return false;
    }
    tty_ = ::isatty(fd) == 1;
    if (tty_) {
      termios t{};
      if (::tcgetattr(fd, &t) != 0) {
        why = std::string("tcgetattr: ") + std::strerror(errno);
        ::close(fd);
        return false;
      }
      ::cfmakeraw(&t);
      t.c_cflag |= CLOCAL | CREAD;
      t.c_cc[VMIN] = 0;
      t.c_cc[VTIME] = 0;
      ::cfsetispeed(&t, speed_);
      ::cfsetospeed(&t, speed_);
      if (::tcsetattr(fd, TCSANOW, &t) != 0) {
        why = std::string("tcsetattr: ") + std::strerror(errno);
        ::close(fd);
        return false;
      }
    }
    fd_ = fd;
    // The first line read from a device or a pipe may have begun before we opened it; a
    // regular file starts at its beginning.
    struct stat st {};
    lines_.restart(!(::fstat(fd, &st) == 0 && S_ISREG(st.st_mode)));
    return true;
  }

  void lost() {
    ::close(fd_);
    fd_ = -1;
    lost_at_ = Clock::now();
  }

  // Seconds since the port was first opened (a steady clock: a change of the system's clock
  // does not move it).
  double since_open() const {
    return std::chrono::duration<double>(Clock::now() - opened_at_).count();
  }

  // The sample period: a given rate's, else the device's stamps', else the mean spacing of the
  // receive times. That mean leaves out the first read (a backlog the device sent before the
  // port opened arrives in it at once) and the time the device was away.
  double period() const {
    if (time_field_ >= 0 || rate_period_ > 0) return time_.period();
    if (rx_rows_ < 2) return std::numeric_limits<double>::quiet_NaN();
    const double span = rx_last_ - rx_first_ - (faults_.away_s - away_at_first_);
    return span > 0 ? span / static_cast<double>(rx_rows_ - 1)
                    : std::numeric_limits<double>::quiet_NaN();
  }

  // Tries to open the device again, waiting longer between tries (0.1 s up to 2 s), for
  // reopen_timeout seconds (0: forever). The lanes' filters go on where they were.
  bool reopen() {
    auto wait = std::chrono::milliseconds(100);
    while (!stopped()) {
      std::string why;
      if (open_port(why)) {
        ++faults_.reopens;
        faults_.away_s += std::chrono::duration<double>(Clock::now() - lost_at_).count();
        return true;
      }
      if (reopen_timeout_ > 0 &&
          std::chrono::duration<double>(Clock::now() - lost_at_).count() > reopen_timeout_) {
        // Gone for good: its time away counts up to here (it once stayed 0, as if the input
        // had simply ended).
        faults_.away_s += std::chrono::duration<double>(Clock::now() - lost_at_).count();
        return false;
      }
      const auto until = Clock::now() + wait;
      while (Clock::now() < until && !stopped())
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      wait = std::min(wait * 2, std::chrono::milliseconds(2000));
    }
    return false;
  }

  void take(char c, Chunk& chunk) {
    switch (lines_.take(c)) {
      case SerialLines::Got::nothing:
        return;
      case SerialLines::Got::garbage:
        ++faults_.garbage_lines;
        return;
      case SerialLines::Got::row:
        break;
    }
    const std::vector<double>& v = lines_.values();
    double t = read_at_;
    if (time_field_ >= 0) {
      // Seconds as sent; in ms, us or ns counted from the first stamp, as a device's counter
      // usually starts at its power-up.
      const double stamp = v[static_cast<std::size_t>(time_field_)];
      if (time_seconds_ == 1) {
        t = stamp;
      } else {
        if (!first_stamp_) first_stamp_ = stamp;
        t = (stamp - *first_stamp_) * time_seconds_;
      }
      chunk.lines.push_back(lines_.line());
    } else {
      char at[32];
      std::snprintf(at, sizeof at, "%.6f,", t);
      chunk.lines.push_back(at + lines_.line());
    }
    chunk.line_numbers.push_back(0);
    const bool in_prior = rows_ < ctx_.n_min;
    for (std::size_t k = 0; k < columns_.size(); ++k) {
      Sample s;
      s.raw = s.value = v[lane_field_[k]] / scale_;
      if (guard_.takes(k, s.raw, !in_prior)) {
        if (in_prior) guard_.prior(k, s.raw);
        last_good_[k] = s.raw;
      } else {
        // A value no filter can take (a garbled line that still parses): held at the lane's
        // last good value, as a file source's bad_rows: hold does, and counted. Inside the
        // prior window there is no last good value yet: the line is garbage.
        if (in_prior) {
          chunk.lines.pop_back();
          chunk.line_numbers.pop_back();
          for (std::size_t j = 0; j < k; ++j) chunk.lanes[j].pop_back();
          ++faults_.garbage_lines;
          return;
        }
        s.raw = s.value = last_good_[k];
        s.flags = Sample::held;
        ++faults_.lanes[k].bad_rows;
      }
      chunk.lanes[k].push_back(s);
    }
    chunk.time.push_back(t);
    ++rows_;
    if (time_field_ >= 0) {
      time_.stamp(t, rows_, faults_);  // a device's "line" is its row: it has no line numbers
    } else if (reads_ > 1) {
      if (rx_rows_ == 0) {
        rx_first_ = t;
        away_at_first_ = faults_.away_s;
      }
      rx_last_ = t;
      ++rx_rows_;
    }
  }

  SourceContext ctx_;
  std::string port_, device_;
  std::vector<std::string> fields_;   // every field of a line, in order
  std::vector<std::string> columns_;  // the lanes: the fields but the time
  std::vector<std::size_t> lane_field_;
  int time_field_ = -1;  // the device's stamp; -1: the receive time
  double time_seconds_ = 1;
  std::optional<double> first_stamp_;
  double rate_period_ = std::numeric_limits<double>::quiet_NaN();
  TimeTrack time_;
  Clock::time_point opened_at_ = Clock::now();
  double read_at_ = 0;       // the receive time of the bytes in in_
  std::uint64_t reads_ = 0;  // reads that brought bytes
  double rx_first_ = 0, rx_last_ = 0, away_at_first_ = 0;
  std::uint64_t rx_rows_ = 0;
  speed_t speed_;
  double scale_;
  std::uint64_t max_samples_;
  double reopen_timeout_;
  SerialLines lines_;
  std::chrono::duration<double, std::milli> latency_;
  std::string header_;
  int fd_ = -1;
  bool tty_ = false;    // a terminal: its end means the device went away, so it is reopened
  bool ended_ = false;  // a file or a pipe ended
  std::string in_;      // the last read
  std::size_t in_at_ = 0;
  bool gone_ = false;
  std::uint64_t rows_ = 0;
  SampleGuard guard_{columns_.size(), max_excursion_param.default_value};
  std::vector<double> last_good_;
  Clock::time_point lost_at_;
  SourceFaults faults_;
};

}  // namespace

void builtin::register_source_serial(Registry& r) {
  StageType t;
  t.name = "serial";
  t.kind = StageKind::source;
  t.summary = "comma-separated lines from a serial port: one lane per field";
  t.details =
      "Puts the port in raw mode at the given baud rate, discards the first (possibly partial) "
      "line, ends a line at \\n, \\r, \\r\\n or \\n\\r, and skips and counts lines that do not "
      "parse (a wrong number of fields, "
      "a field that is not a finite number, garbage bytes, a line longer than line_max). When "
      "the device goes away it is reopened with a growing wait, and the lanes' filters go on "
      "where they were. Runs until stopped (Ctrl-C), max_samples, or the device staying away "
      "longer than reopen_timeout.";
  t.params.assign(std::begin(serial_params::all), std::end(serial_params::all));
  t.check = [](const ParamValues& v, const StageCheck&) {
    check_plain_name(v.text(serial_params::device), "a device name");
    const std::string time = v.text(serial_params::time);
    const std::vector<std::string> fields = v.list(serial_params::columns);
    if (!time.empty() && std::find(fields.begin(), fields.end(), time) == fields.end()) {
      throw Error("time '" + time + "' is not one of the columns (" + join(fields, ", ") + ")");
    }
    if (fields.size() - (time.empty() ? 0 : 1) == 0) {
      throw Error("columns name no field to compensate besides the time");
    }
  };
  t.make_source = [](const ParamValues& v, const SourceContext& ctx) -> std::unique_ptr<Source> {
    return std::make_unique<SerialSource>(v, ctx);
  };
  r.add(std::move(t));
}

}  // namespace driftflow
