// Compensates one gyro axis read from standard input, one number per line, and writes one
// compensated number per line: the smallest complete use of driftflow::Compensator.
#include <iostream>

#include <driftflow/driftflow.hpp>

int main() {
  driftflow::CompensatorOptions options;  // AKF-PSR; tau and m by the C-C method
  options.n_min = 2000;                   // the prior window: 20 s at 100 Hz
  driftflow::Compensator compensator(options);
  std::cout.precision(17);
  double raw;
  try {
    while (std::cin >> raw) std::cout << compensator.push(raw) << '\n';
  } catch (const driftflow::Error& e) {
    std::cerr << "error: " << e.what() << '\n';
    return 2;
  }
  if (compensator.ready()) {
    std::cerr << "tau " << compensator.tau() << ", m " << compensator.m() << ", l "
              << compensator.l() << ", q " << compensator.q() << ", r " << compensator.r() << '\n';
  }
  return 0;
}
