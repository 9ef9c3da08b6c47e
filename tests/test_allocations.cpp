// No allocation per sample: counts calls of the global operator new and of malloc while a
// filter runs in its steady state. This is its own executable because it replaces both for the
// whole program (malloc through glibc's __libc_malloc). operator new must never be called; malloc
// is called only by nanoflann for the node pool of a tree it builds. A tree is built every 32
// samples (the tail becomes a tree) and merges add at most as many again (a binary counter:
// 1/2 + 1/4 + ... < 1 merge per flush), each needing one pool block for trees this small, so the
// bound is 2 per 32 samples.
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <new>
#include <vector>

#include <driftflow/compensator.hpp>

namespace {
std::atomic<long> allocations{0};
std::atomic<long> mallocs{0};
}  // namespace

extern "C" void* __libc_malloc(std::size_t);
extern "C" void* malloc(std::size_t n) {
  mallocs.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(n);
}

void* operator new(std::size_t n) {
  allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}

int main() {
  int failures = 0;
  for (auto transition : {driftflow::Transition::paper, driftflow::Transition::local_linear}) {
    for (int m = 2; m <= 5; ++m) {
      driftflow::CompensatorOptions o;
      o.n_min = 2000;
      o.tau = 3;
      o.m = m;
      o.transition = transition;
      o.adaptive = driftflow::Adaptive::sage_husa;
      driftflow::Compensator c(o);
      std::uint64_t s = 12345;
      auto noise = [&s] {
        s = s * 6364136223846793005ULL + 1442695040888963407ULL;
        return static_cast<double>(s >> 11) * 0x1.0p-53 - 0.5;
      };
      for (int i = 0; i < 6000; ++i) c.push(std::sin(0.01 * i) + noise());  // prior, warm-up
      const long before = allocations.load(), before_malloc = mallocs.load();
      if (before == 0 || before_malloc == 0) {
        std::printf("the counters saw no allocation while the model was built: not counting\n");
        return 1;
      }
      for (int i = 6000; i < 16000; ++i) c.push(std::sin(0.01 * i) + noise());
      const long n = allocations.load() - before, nm = mallocs.load() - before_malloc;
      std::printf("m = %d, %-12s: %ld calls of operator new, %ld of malloc in 10,000 samples\n", m,
                  transition == driftflow::Transition::paper ? "paper" : "local_linear", n, nm);
      failures += n != 0 || nm > 10000 * 2 / 32;
    }
  }
  return failures == 0 ? 0 : 1;
}
