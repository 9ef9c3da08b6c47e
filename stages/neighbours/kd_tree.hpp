// Internals of NeighbourModel (include/driftflow/neighbour_model.hpp): the exact l-best set and
// the static KD-tree each block of library points is searched with.
//
// Why a tree of our own beside nanoflann: a nanoflann query for 6 neighbours among 5,000 2-D
// points costs about 0.44 us on its own on the reference machine (docs/PERFORMANCE.md), close
// to the whole budget of an AKF-PSR step, and the incremental index searches several trees per
// step. This tree is built for the case at hand: m <= 5, leaves of 16 points stored
// dimension by dimension (the distances of a leaf are one loop the compiler vectorises), no
// index indirection in the leaves, and the same incremental cell distance as nanoflann (Arya
// and Mount) for pruning. nanoflann stays selectable (search: nanoflann) and the tests check
// both trees against a scan of every point.
//
// Threading: none of this is thread-safe; a NeighbourModel owns its trees and uses them from
// one thread at a time. Lifetime: a KdTree owns copies of its points.
#pragma once

#include <algorithm>
#include <array>
#include <bit>
#include <cstdint>
#include <cstring>
#include <limits>
#include <numeric>
#include <vector>

#include <driftflow/neighbour_model.hpp>

namespace driftflow::detail {

// Squared Euclidean distance summed in component order. Every search path uses this order, so
// equal distances are equal bit for bit and ties are broken the same way everywhere.
template <int M>
inline double distance2(const double* a, const double* b) {
  double s = 0;
  for (int d = 0; d < M; ++d) {
    const double diff = a[d] - b[d];
    s += diff * diff;
  }
  return s;
}

// The l best (distance, index) pairs seen, in lexicographic order: nearest first, the older
// (smaller index) first on equal distances. Points outside [lo, hi) are ignored, which is how
// evicted points, the Theiler window and not-yet-library points are kept out.
class KnnSet {
 public:
  KnnSet(Neighbour* out, int capacity, std::uint64_t lo, std::uint64_t hi)
      : out_(out), capacity_(capacity), lo_(lo), hi_(hi) {}

  int size() const { return count_; }
  bool full() const { return count_ == capacity_; }

  // Inlined into the searches: it is called tens of times per query.
  [[gnu::always_inline]] void offer(double dist2, std::uint64_t index) {
    if (count_ == capacity_ && !less(dist2, index, out_[count_ - 1])) return;
    if (index < lo_ || index >= hi_) return;
    int i = count_ < capacity_ ? count_++ : count_ - 1;
    while (i > 0 && less(dist2, index, out_[i - 1])) {
      out_[i] = out_[i - 1];
      --i;
    }
    out_[i] = {index, dist2};
    if (count_ == capacity_) {
      // The trees prune cells whose lower bound exceeds bound(). A bound a little above the
      // l-th distance lets points at exactly that distance through (they may win on age) and
      // absorbs rounding in the incremental cell bounds. Extra candidates are harmless:
      // offer() decides exactly. (The smallest subnormal keeps a zero distance's bound above
      // zero.)
      bound_ = out_[count_ - 1].dist2 * (1.0 + 1e-12) + std::numeric_limits<double>::denorm_min();
    }
  }

  double bound() const { return bound_; }

 private:
  static bool less(double d, std::uint64_t i, const Neighbour& n) {
    return d < n.dist2 || (d == n.dist2 && i < n.index);
  }
  Neighbour* out_;
  int capacity_;
  int count_ = 0;
  std::uint64_t lo_, hi_;
  double bound_ = std::numeric_limits<double>::infinity();
};

// A static KD-tree over the points of one block, indices base .. base + n - 1. Median splits
// on the dimension of largest spread, rounded so that every leaf but the last holds exactly
// kLeaf points; the last is padded with NaN points (never within any bound, not even an infinite
// one). A leaf is then one fixed loop of kLeaf distances, which the compiler vectorises, and the
// few points within the bound are picked from a bit mask: the branches that remain are the ones the
// data decide.
template <int M>
class KdTree {
 public:
  static constexpr int kLeaf = 16;

  // point(i) returns a pointer to the M coordinates of the point with index base + i, for
  // i < n. Reuses the capacity of a previous build.
  template <class PointAt>
  void build(std::uint64_t base, std::size_t n, PointAt point) {
    base_ = base;
    n_ = n;
    nodes_.clear();
    perm_.resize(n);
    std::iota(perm_.begin(), perm_.end(), std::uint32_t{0});
    const std::size_t padded = (n + kLeaf - 1) / kLeaf * kLeaf;
    coord_.assign(padded * M, std::numeric_limits<double>::quiet_NaN());
    index_.assign(padded, 0);
    lo_box_.fill(std::numeric_limits<double>::infinity());
    hi_box_.fill(-std::numeric_limits<double>::infinity());
    for (std::size_t i = 0; i < n; ++i) {
      const double* p = point(i);
      for (int d = 0; d < M; ++d) {
        lo_box_[d] = std::min(lo_box_[d], p[d]);
        hi_box_[d] = std::max(hi_box_[d], p[d]);
      }
    }
    if (n > 0) build_node(0, static_cast<std::uint32_t>(n), point);
    // Leaves store their points dimension by dimension, in tree order.
    for (std::size_t i = 0; i < n; ++i) {
      const double* p = point(perm_[i]);
      // Leaf l holds its kLeaf points at coord_[l kLeaf M ..]: first every x_0, then x_1, ...
      const std::size_t leaf = i / kLeaf, slot = i % kLeaf;
      for (int d = 0; d < M; ++d) coord_[(leaf * M + d) * kLeaf + slot] = p[d];
      index_[i] = perm_[i];
    }
  }

  std::uint64_t base() const { return base_; }
  // Points the buffers hold without growing.
  std::size_t capacity() const { return index_.capacity(); }
  std::uint64_t end() const { return base_ + n_; }

  // Offers to `set` every point of [lo, hi) that may be among its best, and all that are.
  // Leaves wholly outside [lo, hi) (evicted, or in the Theiler window) are skipped.
  void search(const double* q, KnnSet& set, std::uint64_t lo, std::uint64_t hi) const {
    if (n_ == 0) return;
    // The root cell is the bounding box: a block wholly farther than the l-th best is skipped.
    std::array<double, M> off{};
    double rd = 0;
    for (int d = 0; d < M; ++d) {
      // (Not a chained ?: — cppcheck 2.10 reads "q[d] < lo_box_[d] ... >" as a template.)
      double o = 0.0;
      if (q[d] < lo_box_[d]) {
        o = lo_box_[d] - q[d];
      } else if (q[d] > hi_box_[d]) {
        o = q[d] - hi_box_[d];
      }
      off[d] = o;
      rd += o * o;
    }
    if (rd > set.bound()) return;
    // Local indices: the leaf's points lie in [first, last].
    const std::uint32_t lo_local = lo > base_ ? static_cast<std::uint32_t>(lo - base_) : 0;
    const std::uint32_t hi_local =
        hi - base_ < n_ ? static_cast<std::uint32_t>(hi - base_) : static_cast<std::uint32_t>(n_);
    search_node(0, q, rd, off, set, lo_local, hi_local);
  }

 private:
  using V2 = double __attribute__((vector_size(16)));
  using V2L = long long __attribute__((vector_size(16)));

  // Internal: dim >= 0, split value, right child (the left child is the next node).
  // Leaf: dim = -1, points [a, b) of the tree order, local indices from first to last.
  struct Node {
    double split;
    std::int32_t dim;
    std::uint32_t a, b;  // internal: right child, unused; leaf: begin, end
    std::uint32_t first, last;
  };

  template <class PointAt>
  void build_node(std::uint32_t lo, std::uint32_t hi, PointAt& point) {
    const std::size_t self = nodes_.size();
    nodes_.push_back({});
    if (hi - lo <= static_cast<std::uint32_t>(kLeaf)) {
      const auto [f, l] = std::minmax_element(perm_.begin() + lo, perm_.begin() + hi);
      nodes_[self] = {0.0, -1, lo, hi, *f, *l};
      return;
    }
    std::array<double, M> mn, mx;
    mn.fill(std::numeric_limits<double>::infinity());
    mx.fill(-std::numeric_limits<double>::infinity());
    for (std::uint32_t i = lo; i < hi; ++i) {
      const double* p = point(perm_[i]);
      for (int d = 0; d < M; ++d) {
        mn[d] = std::min(mn[d], p[d]);
        mx[d] = std::max(mx[d], p[d]);
      }
    }
    int dim = 0;
    for (int d = 1; d < M; ++d) {
      if (mx[d] - mn[d] > mx[dim] - mn[dim]) dim = d;
    }
    // About the median, on a multiple of kLeaf from lo: the left part's leaves are all full.
    const std::uint32_t half = (hi - lo + 1) / 2;
    const std::uint32_t mid = lo + (half + kLeaf - 1) / kLeaf * kLeaf;
    std::nth_element(
        perm_.begin() + lo, perm_.begin() + mid, perm_.begin() + hi,
        [&](std::uint32_t x, std::uint32_t y) { return point(x)[dim] < point(y)[dim]; });
    // [lo, mid) <= split <= [mid, hi) on dim.
    const double split = point(perm_[mid])[dim];
    build_node(lo, mid, point);
    const auto right = static_cast<std::uint32_t>(nodes_.size());
    build_node(mid, hi, point);
    nodes_[self] = {split, dim, right, 0, 0, 0};
  }

  // Depth-first, the nearer child first, with an explicit stack of the farther children and
  // their cell distances (a recursion would make a call per node). rd: squared distance from q
  // to the node's cell, a lower bound for its points; off: its parts per dimension.
  void search_node(std::uint32_t root, const double* q, double rd, std::array<double, M> off,
                   KnnSet& set, std::uint32_t lo, std::uint32_t hi) const {
    std::array<V2, M> qv;
    for (int d = 0; d < M; ++d) qv[d] = V2{q[d], q[d]};
    struct Pending {
      std::uint32_t node;
      double rd;
      std::array<double, M> off;
    };
    Pending stack[64];  // the depth of a median-split tree of < 2^32 points is below 32
    int top = 0;
    std::uint32_t node = root;
    for (;;) {
      const Node& nd = nodes_[node];
      if (nd.dim >= 0) {
        const int d = nd.dim;
        const double diff = q[d] - nd.split;
        const std::uint32_t near = diff < 0 ? node + 1 : nd.a;
        const std::uint32_t far = diff < 0 ? nd.a : node + 1;
        // The far cell lies beyond the split on d: at least |diff| away along d.
        const double rd_far = rd - off[d] * off[d] + diff * diff;
        // Written always, kept only if within the bound: no branch on it.
        Pending& p = stack[top];
        p.node = far;
        p.rd = rd_far;
        p.off = off;
        p.off[d] = diff < 0 ? -diff : diff;
        top += rd_far <= set.bound();
        node = near;
        continue;
      }
      if (nd.last >= lo && nd.first < hi) {
        // Two points per vector operation (the baseline's SSE2; written with the compiler's
        // vector types because at -O2 GCC leaves such loops scalar). The arithmetic and its
        // order are those of distance2(), so the distances are the same bit for bit.
        const double* c = coord_.data() + static_cast<std::size_t>(nd.a) * M;
        const double bound = set.bound();
        const V2 bv = {bound, bound};
        alignas(16) double d2[kLeaf];
        std::uint32_t mask = 0;
        for (int k = 0; k < kLeaf; k += 2) {
          V2 s2 = {0.0, 0.0};
          for (int d = 0; d < M; ++d) {
            V2 x;
            std::memcpy(&x, c + d * kLeaf + k, sizeof x);
            const V2 diff = qv[d] - x;
            s2 += diff * diff;
          }
          std::memcpy(d2 + k, &s2, sizeof s2);
          const V2L le = s2 <= bv;  // -1 where within the bound, NaN padding never
          mask |= static_cast<std::uint32_t>(le[0] & 1) << k | static_cast<std::uint32_t>(le[1] & 1)
                                                                   << (k + 1);
        }
        while (mask != 0) {  // NaN padding compares false: never in the mask
          const int i = std::countr_zero(mask);
          mask &= mask - 1;
          if (d2[i] <= set.bound()) set.offer(d2[i], base_ + index_[nd.a + i]);
        }
      }
      // The next pending cell still within the bound (which may have shrunk since).
      for (;;) {
        if (top == 0) return;
        const Pending& p = stack[--top];
        if (p.rd <= set.bound()) {
          node = p.node;
          rd = p.rd;
          off = p.off;
          break;
        }
      }
    }
  }

  std::uint64_t base_ = 0;
  std::size_t n_ = 0;
  std::vector<Node> nodes_;
  std::vector<std::uint32_t> perm_;
  std::vector<double> coord_;  // by leaf, then dimension, then slot
  std::vector<std::uint32_t> index_;
  std::array<double, M> lo_box_{}, hi_box_{};
};

}  // namespace driftflow::detail
