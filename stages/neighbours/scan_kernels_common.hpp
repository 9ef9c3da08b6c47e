// What the scan's two kernel sources share (scan_kernels.cpp: the float32 passes;
// scan_kernels_int.cpp: the integer pass): their constants, the x86 intrinsics and, for
// AVX-512F, the fold of a run's 16 lane minima. Only for those two sources.
//
// Threading: pure functions; any thread. Lifetime: nothing kept.
#pragma once

#include <cstddef>
#include <limits>

#include "scan_kernels.hpp"
#include "scan_search.hpp"

#ifdef DRIFTFLOW_SCAN_X86
#include <immintrin.h>
#endif

namespace driftflow::detail {

// (constexpr: each source has its own, internal linkage.)
constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr std::size_t kRun = ScanIndex::kRun;

#ifdef DRIFTFLOW_SCAN_X86
// A run's 16 lane minima folded into the 8 the selection reads (element e of a vector that
// starts at a multiple of 16 is lane e % 8), stored at `lanes`. The extracts are the masked
// forms with every lane set: the plain ones start from an "undefined" vector that GCC 12 warns
// of as uninitialised.
__attribute__((target("avx512f"))) inline void store_folded_avx512(__m512 low, float* lanes) {
  const __m512d both = _mm512_castps_pd(low);
  const __m256 folded = _mm256_min_ps(
      _mm256_castpd_ps(_mm512_mask_extractf64x4_pd(_mm256_setzero_pd(), 0xf, both, 0)),
      _mm256_castpd_ps(_mm512_mask_extractf64x4_pd(_mm256_setzero_pd(), 0xf, both, 1)));
  _mm256_storeu_ps(lanes, folded);
}
#endif

}  // namespace driftflow::detail
