// Internals of NeighbourModel (include/driftflow/neighbour_model.hpp): search = scan, an exact
// l-nearest-neighbour search by a vectorised scan of every library point.
//
// Why a scan beside the KD-trees: in m = 4..5 dimensions the l nearest of a few thousand phase
// points lie in a ball so wide that a KD-tree query visits a large part of every tree (the
// known weakness of KD-trees as the dimension grows), and the incremental index adds the trees'
// builds. A scan touches every point, but in straight vector code with no branch per point and
// no index to maintain: one value in, one value out per sample.
//
// How it stays exact (docs/PERFORMANCE.md, "The scan"): a first pass computes every library
// point's squared distance in float32, 16 at a time with AVX-512F or 8 with AVX2 and FMA,
// whichever the CPU has (chosen at run time, kernel(); a plain loop elsewhere; the kernels are
// in scan_kernels.cpp and all give the same distances), from a float32 copy of the stored values
// (coordinate d of P_i is the value i + d tau, so one array serves every dimension), and keeps only
// minima: per run of 64 points, one per lane of 8. The l-th smallest of disjoint sets' minima, G,
// is no less than t, the l-th smallest float32 distance. limit() bounds, from G and the query's own
// magnitude, how far float32 can be from float64: every point whose float64 distance can be
// among the l smallest has a float32 distance within it. A second pass computes again the few
// runs with a minimum within it and keeps those points (about l + 1 on real recordings), whose
// float64 distances from distance2(), the same code and order as every other search, are ranked
// by (distance, index) as every search's KnnSet orders them (NeighbourModel::nearest_scan): the
// result is the full float64 scan's, bit for bit, ties included. A query too
// large for float32's range falls back to that float64 scan.
//
// The integer pass (kernel avx512vnni, a CPU with AVX-512 VNNI; docs/PERFORMANCE.md, "The
// integer pass"): while every value a query reaches, its own too, lies within kGridRange of 0
// (the model's values are normalised: its prior window spans -1 to 1), both passes run on the
// values rounded to a grid instead, grid_max(m) / kGridRange steps per unit. There a squared
// distance is an exact integer, |Y|^2 - 2 Q.Y + |Q|^2, from one VNNI multiply-add per pair of
// coordinates, with each point's |Y|^2 kept as it enters: at m = 5, 3 multiply-adds and an add
// per 16 points where float32 takes 5 differences and 5 (multiply-)adds. Its one error is the
// rounding of the values to the grid, at most sqrt(m) steps on the distance (limit_int()); G,
// the runs and the float64 check are as above, so the result is the same, bit for bit.
//
// Threading: none; a NeighbourModel owns one ScanIndex and uses it from one thread at a time.
// Lifetime: owns float32 copies of the values and, for the integer pass, their grid values in
// pairs and each point's |Y|^2 on the grid (8 bytes more per value held).
#pragma once

#include <cstdint>
#include <new>
#include <span>
#include <vector>

namespace driftflow::detail {

// The scan's vector kernels, narrowest first: a plain loop, AVX2 with FMA (8 points per vector),
// AVX-512F (16), AVX-512F with VNNI (16; the integer pass where the values are on its grid, else
// AVX-512F). The float32 ones compute the same distances in the same order; the integer pass
// others, exact on its grid, so its candidates may differ by a few. Each keeps every point that
// can be among the neighbours and float64 decides, so every output is the same whichever runs;
// only the time differs.
enum class ScanKernel { plain, avx2, avx512, avx512vnni };

// Storage on 64-byte boundaries: the integer pass loads its arrays a cache line at a time.
template <class T>
struct LineAligned {
  using value_type = T;
  LineAligned() = default;
  template <class U>
  explicit LineAligned(const LineAligned<U>&) {}
  T* allocate(std::size_t n) {
    return static_cast<T*>(::operator new (n * sizeof(T), std::align_val_t{64}));
  }
  void deallocate(T* p, std::size_t) { ::operator delete (p, std::align_val_t{64}); }
  friend bool operator==(const LineAligned&, const LineAligned&) { return true; }
};

class ScanIndex {
 public:
  // Points per run: the first pass keeps, per run, the minimum of each of its 8 lanes.
  static constexpr std::size_t kRun = 64;

  // The kernel every scan of this process runs: the widest this CPU has, at most the one the
  // environment variable DRIFTFLOW_SIMD names (avx512vnni, avx512, avx2 or none; for comparing
  // them, or to keep a CPU that slows its clock for AVX-512 at AVX2). Chosen at the first call;
  // throws ArgumentError there, and at every later call, for any other value.
  static ScanKernel kernel();
  static const char* kernel_name(ScanKernel k);
  // Whether the kernel is vectorised (AVX2 or wider); else plain loops, slower than the
  // KD-tree.
  static bool vectorised();

  // m, tau: the phase space; keep: the values the model stores (n_max).
  void reset(int m, int tau, std::size_t keep);
  // Appends the value with the next sample index (the model's push order).
  void push(double y);

  // Sets `out` to, in increasing order, every j < n for which the phase point P_{lo+j} may be
  // among the l nearest of the query q (its m coordinates, a stored phase point), and no point
  // that is not within limit() of it in float32; `out` is this index's buffer, valid until the
  // next call. Returns false, leaving `out` as it was, when q is beyond the range the bound
  // covers: the caller then scans in float64.
  bool candidates(const double* q, std::uint64_t lo, std::size_t n, int l,
                  std::span<const std::uint32_t>& out);

  // The float32 distance below which every point lies whose float64 distance is no greater
  // than that of some point with float32 distance g, for a query whose float32 coordinates
  // have squared norm qq, in m dimensions (the derivation is in the .cpp and in
  // docs/PERFORMANCE.md).
  static double limit(double g, double qq, int m);

  // The integer pass's counterpart of limit(): the grid distance below which every point lies
  // whose float64 distance is no greater than that of some point with grid distance g, on a grid
  // of `scale` steps per unit, in m dimensions (derived in the .cpp and in docs/PERFORMANCE.md).
  static std::uint32_t limit_int(std::uint32_t g, double scale, int m);
  // The integer pass's grid for m dimensions: values within kGridRange of 0 are on it, at
  // grid_max(m) / kGridRange steps per unit, so that every grid distance is below 2^30.
  static constexpr double kGridRange = 4;
  static std::int32_t grid_max(int m);

 private:
  void compact();
  // A value no less than the l-th smallest of x[0, count) (non-negative or +inf); pads x to
  // a whole number of vectors of 8, so x must have room for 7 more.
  static float kth_smallest(float* x, std::size_t count, int l);
  // The candidates into out_; returns their count.
  template <int M>
  std::size_t collect(const float* q32, double qq, std::uint64_t lo, std::size_t n, int l);
  template <int M>
  std::size_t collect_int(const std::int32_t* q, std::uint64_t lo, std::size_t n, int l);
  // The query's buffers sized for `runs` runs of n points (the two passes share them).
  void size_buffers(std::size_t runs, std::size_t n);
  // G from the first pass's minima of `runs` runs: no less than the l-th smallest distance.
  float first_bound(std::size_t runs, int l);
  void push_grid(double y, std::size_t at);
  // Whether y is on the grid; then g is its grid value.
  bool on_grid(double y, std::int32_t& g) const;
  int m_ = 2, tau_ = 1, span_ = 1;
  std::vector<float> values_;  // values [base_, end_), contiguous
  std::uint64_t base_ = 0, end_ = 0;
  std::size_t keep_ = 0;
  std::vector<float> lanes_;             // a query's lane minima, 8 per run
  std::vector<float> runs_;              // a query's minimum per run
  std::vector<std::uint64_t> selected_;  // a query's runs to pass again, a bit each
  std::vector<std::uint32_t> out_;       // a query's candidates, room for every point
  // The integer pass (.cpp, "The integer pass"), beside values_ and compacted with it:
  bool integer_ = false;
  std::int32_t grid_max_ = 0;
  double scale_ = 0;  // grid steps per unit of value
  // (grid value i, grid value i + tau), i in the low half; |Y_i|^2 on the grid, once P_i's last
  // value is in
  std::vector<std::int32_t, LineAligned<std::int32_t>> words_, norms_;
  std::uint64_t off_grid_end_ = 0;  // one past the newest value off the grid; 0: none
};

}  // namespace driftflow::detail
