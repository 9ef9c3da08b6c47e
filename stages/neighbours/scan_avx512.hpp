// What the scan's two AVX-512 first passes share (scan_kernels.cpp: float32; scan_kernels_int.cpp:
// the integer pass). Only for those two sources, in functions compiled for AVX-512F.
//
// Threading: pure functions; any thread. Lifetime: nothing kept.
#pragma once

#include "scan_kernels.hpp"

#ifdef DRIFTFLOW_SCAN_X86
#include <immintrin.h>

namespace driftflow::detail {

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

}  // namespace driftflow::detail
#endif
