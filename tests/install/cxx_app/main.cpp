// Feeds the golden synthetic series through driftflow::Compensator in the paper's mode and
// compares every output with the golden values of an independent implementation.
//
//   golden_check INPUT.csv GOLDEN.csv     (synthetic_ar1.csv, akf_paper_synthetic_ar1.csv)
//
// Exit status 0 when every output is within 1e-9 of the golden value.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include <driftflow/driftflow.hpp>

// One column of a CSV with a header, by name.
static std::vector<double> column(const char* path, const std::string& name) {
  std::ifstream f(path);
  std::string line;
  std::getline(f, line);
  std::stringstream header(line);
  int index = -1;
  for (int i = 0; std::getline(header, line, ','); ++i) {
    if (line == name) index = i;
  }
  std::vector<double> out;
  while (std::getline(f, line)) {
    std::stringstream row(line);
    std::string cell;
    for (int i = 0; i <= index; ++i) std::getline(row, cell, ',');
    out.push_back(std::stod(cell));
  }
  return out;
}

int main(int argc, char** argv) {
  if (argc != 3) {
    std::cerr << "usage: golden_check INPUT.csv GOLDEN.csv\n";
    return 2;
  }
  const std::vector<double> x = column(argv[1], "x");
  const std::vector<double> rows = column(argv[2], "row");
  const std::vector<double> golden = column(argv[2], "akf_psr_paper");

  // The golden case: n_min = n_max = 2000, tau 5, m 2, l 6, clip applied to the stream.
  driftflow::CompensatorOptions o;
  o.n_min = 2000;
  o.n_max = 2000;
  o.tau = 5;
  o.m = 2;
  o.l = 6;
  o.transition = driftflow::Transition::paper;
  o.adaptive = driftflow::Adaptive::none;
  o.clip_apply = driftflow::ClipApply::stream;
  driftflow::Compensator c(o);

  double worst = 0;
  std::size_t g = 0;
  for (std::size_t k = 0; k < x.size() && g < golden.size(); ++k) {
    const double y = c.push(x[k]);
    if (static_cast<double>(k) != rows[g]) continue;
    worst = std::max(worst, std::abs(y - golden[g]));
    ++g;
  }
  std::printf("driftflow %s: %zu outputs compared, largest difference %.3g\n",
              driftflow::version_string, g, worst);
  return g == golden.size() && worst <= 1e-9 ? 0 : 1;
}
