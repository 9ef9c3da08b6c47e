#include "run_progress.hpp"

#include <cmath>
#include <cstdio>

#include "app_util.hpp"

namespace driftflow::cli {

std::string unwritten_rows(const RunSummary& r) {
  std::uint64_t read = 0, written = 0;
  for (std::uint64_t n : r.rows_read) read += n;
  for (std::uint64_t n : r.rows_written) written += n;
  if (read <= written) return "";
  return " (" + std::to_string(read - written) + " of the " + std::to_string(read) +
         " rows read are not in the output: the run ended before they were written)";
}

std::string stopped_message(const RunSummary& r) {
  if (r.prior_incomplete) {
    return "stopped by a signal before any lane got past its prior window: nothing was "
           "compensated, so no output was written (files of those names are as they were)";
  }
  return "stopped by a signal; what was computed is written" + unwritten_rows(r);
}

std::function<void(const RunProgress&)> progress_printer(const std::string& label) {
  if (!is_terminal(stderr)) return {};
  return [label](const RunProgress& p) {
    const double rate = p.seconds > 0 ? static_cast<double>(p.samples) / p.seconds : 0;
    std::string left;
    if (std::isfinite(p.fraction) && p.fraction > 0 && p.fraction < 1) {
      left = ", " + fmt(p.seconds * (1 - p.fraction) / p.fraction, 2) + " s left";
    }
    const std::string done = std::isfinite(p.fraction) ? fmt(100 * p.fraction, 3) + "%  " : "";
    const double per_lane =
        p.lanes ? static_cast<double>(p.samples) / static_cast<double>(p.lanes) : 0;
    std::fprintf(stderr, "\r\033[K%s: %s%s samples (%s per lane), %s samples/s%s", label.c_str(),
                 done.c_str(), fmt(static_cast<double>(p.samples), 3).c_str(),
                 fmt(per_lane, 3).c_str(), fmt(rate, 3).c_str(), left.c_str());
    std::fflush(stderr);
  };
}

}  // namespace driftflow::cli
