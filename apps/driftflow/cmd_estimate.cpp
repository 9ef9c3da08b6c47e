// driftflow estimate: the clip, normalisation and C-C method on the prior window of one column.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include <driftflow/cc_estimate.hpp>
#include <driftflow/compensator.hpp>
#include <driftflow/error.hpp>
#include <driftflow/normaliser.hpp>
#include <driftflow/outlier_clip.hpp>
#include <driftflow/pipeline.hpp>
#include <driftflow/registry.hpp>

#include "analysis/prior_estimate.hpp"
#include "analysis/svg_plot.hpp"
#include "app_util.hpp"
#include "commands.hpp"
#include "engine/output_file.hpp"
#include "source_file/file_source.hpp"

namespace driftflow::cli {

using plot::Panel;
using plot::render_svg;

namespace {

// A text chart of two curves over t = 1..T, `height` rows; '*' for the first, 'o' for the
// second, '#' where both fall; '|' columns mark given lags.
std::string text_chart(const std::vector<double>& a, const std::vector<double>& b, int height,
                       const std::vector<int>& marks) {
  const int T = static_cast<int>(a.size());
  const int width = std::min(T, 100);
  double hi = 0;
  for (int t = 0; t < T; ++t) hi = std::max({hi, a[t], b[t]});
  if (!(hi > 0)) return {};
  std::vector<std::string> grid(static_cast<std::size_t>(height), std::string(width, ' '));
  auto col = [&](int t) { return static_cast<int>(static_cast<long long>(t) * width / T); };
  for (int m : marks) {
    if (m < 1 || m > T) continue;
    for (auto& row : grid) row[static_cast<std::size_t>(col(m - 1))] = '|';
  }
  auto put = [&](const std::vector<double>& v, char ch) {
    for (int t = 0; t < T; ++t) {
      const int r = height - 1 - static_cast<int>(std::lround(v[t] / hi * (height - 1)));
      char& c = grid[static_cast<std::size_t>(std::clamp(r, 0, height - 1))]
                    [static_cast<std::size_t>(col(t))];
      c = (c == '*' || c == 'o') && c != ch ? '#' : ch;
    }
  };
  put(a, '*');
  put(b, 'o');
  std::string out;
  for (int r = 0; r < height; ++r) {
    const std::string label = r == 0 ? fmt(hi, 2) : (r == height - 1 ? "0" : "");
    out += std::string(8 - std::min<std::size_t>(8, label.size()), ' ') + label + " |" +
           grid[static_cast<std::size_t>(r)] + "\n";
  }
  out += "         +" + std::string(width, '-') + "\n";
  out += "          t = 1" + std::string(std::max(0, width - 10), ' ') + std::to_string(T) + "\n";
  return out;
}

}  // namespace

void EstimateCommand::setup(CLI::App& app) {
  app.description(
      "Estimate the phase-space lag tau and dimension m of one column with the C-C method, on "
      "its first n-min rows after the 3-sigma clip and the [-1, 1] normalisation (the paper's "
      "eqs. 3-17; docs/ALGORITHM.md, \"The steps\").\n\nExample:\n  driftflow estimate "
      "pipelines/data/mpu6050_static_test.csv "
      "--column gx_lsb --json");
  app.add_option("file", file_, "CSV file with a header line")->required()->type_name("FILE.csv");
  app.add_option("--column", column_, "the column to estimate, by header name")
      ->required()
      ->type_name("NAME");
  flags_.add(app, compensator_params::n_min);
  flags_.add_all(app, cc_params::all);
  flags_.add(app, outlier_clip_params::k_sigma);
  app.add_flag("--json", json_,
               "print one JSON object: tau, tau_w, m, m_unclamped, t, s_bar, ds_bar, s_cor, "
               "warnings, and the inputs of the estimate");
  app.add_option("--plot", plot_, "also draw the curves S_bar, dS_bar and S_cor to this SVG file")
      ->type_name("FILE.svg");
  flags_.add(app, tool_params::threads);
}

int EstimateCommand::run() {
  const int n_min = flags_.integer(compensator_params::n_min);
  CcOptions cc;
  cc.tau_rule = flags_.choice_as<TauRule>(cc_params::tau_rule);
  cc.m_rule = flags_.choice_as<MRule>(cc_params::m_rule);
  cc.m_max = flags_.integer(cc_params::m_max);
  const double k_sigma = flags_.number(outlier_clip_params::k_sigma);
  std::string note;
  cc.t_max = t_max_for(n_min,
                       flags_.given(cc_params::t_max)
                           ? std::optional<int>(flags_.integer(cc_params::t_max))
                           : std::nullopt,
                       Spelling::flags, note);
  if (!note.empty()) std::cerr << "driftflow: note: " << note << "\n";
  if (!plot_.empty()) check_output_path(plot_, "--plot", file_);

  std::vector<double> y =
      read_column(file_, column_, 1.0, static_cast<std::uint64_t>(n_min), "none").values;
  if (y.size() < static_cast<std::size_t>(n_min)) {
    throw Error(file_ + ": " + std::to_string(y.size()) + " data rows, fewer than --n-min " +
                std::to_string(n_min) + "; lower --n-min (at least " +
                std::to_string(CcEstimate::kMinSamples) + ")");
  }
  const PriorEstimate e =
      estimate_prior(std::move(y), cc, k_sigma, flags_.integer(tool_params::threads),
                     file_ + ": column '" + column_ + "'");
  const CcResult& r = e.cc;

  if (!plot_.empty()) {
    std::vector<double> t(r.curves.s_bar.size());
    for (std::size_t i = 0; i < t.size(); ++i) t[i] = static_cast<double>(i + 1);
    Panel p;
    p.title = "C-C statistics of " + column_ + " (tau = " + std::to_string(r.tau) +
              ", tau_w = " + std::to_string(r.tau_w) + ", m = " + std::to_string(r.m) + ")";
    p.x_label = "lag t (samples)";
    p.y_label = "statistic";
    p.series = {{"S_bar", t, r.curves.s_bar, "#1f77b4"},
                {"dS_bar", t, r.curves.ds_bar, "#d62728"},
                {"S_cor", t, r.curves.s_cor, "#2ca02c"}};
    p.markers = {static_cast<double>(r.tau), static_cast<double>(r.tau_w)};
    make_parent_dirs(plot_);
    AtomicFile f(plot_);
    f.write(render_svg(file_ + ", first " + std::to_string(n_min) + " rows", {p}));
    f.commit();
  }

  if (json_) {
    nlohmann::json j = to_json(e);
    j["file"] = file_;
    j["column"] = column_;
    std::cout << j.dump() << "\n";
    return 0;
  }

  const char* rule = cc.tau_rule == TauRule::ds_bar_min ? "first local minimum of dS_bar"
                                                        : "first zero crossing of S_bar";
  std::cout << "C-C estimate: " << file_ << ", column " << column_ << ", first " << r.n << " rows\n"
            << "  prior: " << e.clipped << " samples clipped to mean +- " << fmt(k_sigma, 3)
            << " sigma = [" << fmt(e.clip_lower, 6) << ", " << fmt(e.clip_upper, 6)
            << "], normalised from [" << fmt(e.norm_lo, 6) << ", " << fmt(e.norm_hi, 6)
            << "] to [-1, 1]\n\n"
            << "  tau   = " << r.tau << "   (" << rule << "; local minimum of dS_bar at t = "
            << (r.tau_localmin_ds ? std::to_string(r.tau_localmin_ds) : "none")
            << ", zero crossing of S_bar at t = "
            << (r.tau_zero_s ? std::to_string(r.tau_zero_s) : "none") << ")\n"
            << "  tau_w = " << r.tau_w << "   (global minimum of S_cor over t = 1.." << cc.t_max
            << ")\n"
            << "  m     = " << r.m << "   (" << (cc.m_rule == MRule::round ? "round" : "floor")
            << "(" << r.tau_w << " / " << r.tau << ") + 1 = " << r.m_unclamped
            << ", clamped to [2, " << cc.m_max << "])\n";
  for (const std::string& w : r.warnings) std::cout << "  warning: " << w << "\n";
  std::cout << "  (the statistics took " << fmt(e.seconds, 3) << " s on " << e.threads
            << (e.threads == 1 ? " thread" : " threads") << ")\n";
  std::cout << "\n  dS_bar (*) and S_cor (o) over the lags; | marks tau and tau_w\n"
            << text_chart(r.curves.ds_bar, r.curves.s_cor, 10, {r.tau, r.tau_w});
  return 0;
}

}  // namespace driftflow::cli
