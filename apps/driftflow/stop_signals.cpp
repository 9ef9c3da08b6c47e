#include "stop_signals.hpp"

#include <csignal>
#include <signal.h>
#include <thread>

namespace driftflow::cli {

namespace {

std::atomic<int> last_signal{0};

}  // namespace

std::atomic<bool>& stop_flag() {
  static std::atomic<bool> flag{false};
  return flag;
}

void install_stop_handlers() {
  // The signals are taken by a thread of their own with sigwait(), not by a handler: every
  // other thread blocks them (threads made later inherit the mask). A handler runs on whichever
  // thread the kernel picks, which may be a worker blocked inside oneTBB, where the interrupted
  // wait simply resumes; under ThreadSanitizer it may never run at all. The sources wait in
  // short steps and look at the stop flag, so they see the stop without being interrupted.
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  ::pthread_sigmask(SIG_BLOCK, &set, nullptr);
  std::thread([set] {
    int sig = 0;
    while (::sigwait(&set, &sig) == 0) {
      if (!stop_flag().load()) {
        last_signal.store(sig);
        stop_flag().store(true);
        continue;
      }
      // A second signal: end now, as killed by it.
      ::signal(sig, SIG_DFL);
      sigset_t one;
      sigemptyset(&one);
      sigaddset(&one, sig);
      ::pthread_sigmask(SIG_UNBLOCK, &one, nullptr);
      ::raise(sig);
    }
  }).detach();
}

int stop_status() {
  return 128 + (last_signal.load() ? last_signal.load() : SIGINT);
}

}  // namespace driftflow::cli
