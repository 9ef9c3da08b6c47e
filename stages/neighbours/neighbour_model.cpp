#include <algorithm>
#include <bit>
#include <cmath>
#include <deque>
#include <limits>
#include <string>

#include <nanoflann.hpp>

#include <driftflow/error.hpp>
#include <driftflow/neighbour_model.hpp>

#include "kd_tree.hpp"
#include "scan_search.hpp"

namespace driftflow {

using detail::distance2;
using detail::KnnSet;

namespace {

// Offers the ring's phase points i in [from, to) to `set`, each by its distance to q: the scan
// of the tail, and of the whole library for search = brute_force.
template <int M>
void scan(const std::vector<std::array<double, M>>& points, std::uint64_t mask, const double* q,
          std::uint64_t from, std::uint64_t to, KnnSet& set) {
  for (std::uint64_t i = from; i < to; ++i) {
    const double d2 = distance2<M>(q, points[i & mask].data());
    if (d2 <= set.bound()) set.offer(d2, i);
  }
}

// The most candidates the scan's ranking takes (about l + 1 come on real recordings); more,
// from a wide tie or a small library, go through a KnnSet.
constexpr std::size_t kRanked = 64;

// The result set of a query for the l nearest of the library points [lo, hi), in `result`
// (sized for them); throws when the library holds fewer than l.
KnnSet query_set(std::vector<Neighbour>& result, int l, std::uint64_t lo, std::uint64_t hi) {
  if (l < 1 || hi - lo < static_cast<std::uint64_t>(l)) {
    throw Error("the library holds " + std::to_string(hi - lo) +
                " phase points, fewer than l = " + std::to_string(l));
  }
  result.resize(static_cast<std::size_t>(l));
  return KnnSet(result.data(), l, lo, hi);
}

}  // namespace

template <int M>
struct NeighbourModel<M>::Index {
  // A block: the library points with indices [base, base + count). nanoflann indexes a copy of
  // them (pts, filled only for search: nanoflann); our tree copies them into its own layout.
  struct Block {
    std::uint64_t base = 0;
    std::size_t count = 0;
    std::vector<std::array<double, M>> pts;
    int level = 0;

    // nanoflann dataset interface
    std::size_t kdtree_get_point_count() const { return pts.size(); }
    double kdtree_get_pt(std::uint32_t i, std::size_t d) const { return pts[i][d]; }
    template <class Box>
    bool kdtree_get_bbox(Box&) const {
      return false;
    }

    std::uint64_t end() const { return base + count; }
  };

  struct Metric {
    using ElementType = double;
    using DistanceType = double;
    const Block& block;
    explicit Metric(const Block& b) : block(b) {}
    double evalMetric(const double* a, std::uint32_t i, std::size_t) const {
      return distance2<M>(a, block.pts[i].data());
    }
    double accum_dist(double a, double b, std::size_t) const { return (a - b) * (a - b); }
  };

  using Tree = nanoflann::KDTreeSingleIndexAdaptor<Metric, Block, M, std::uint32_t>;

  // A block and its tree live together at a fixed address: the tree keeps a reference to the
  // block (nanoflann's adaptors never own their data).
  struct Node {
    Block block;
    Tree tree{M, block,
              nanoflann::KDTreeSingleIndexAdaptorParams(
                  8, nanoflann::KDTreeSingleIndexAdaptorFlags::SkipInitialBuildIndex)};
    detail::KdTree<M> kd;
  };

  // Result-set adaptor handed to nanoflann for one tree: translates local to sample indices.
  struct TreeResult {
    KnnSet& set;
    std::uint64_t base;
    double worstDist() const { return set.bound(); }
    bool full() const { return set.full(); }
    bool addPoint(double dist2, std::uint32_t i) {
      set.offer(dist2, base + i);
      return true;
    }
  };

  std::deque<std::unique_ptr<Node>> blocks;  // oldest first; contiguous, adjacent index ranges
  std::vector<std::unique_ptr<Node>> spare;  // recycled nodes keep their vectors' capacity
  std::vector<std::pair<std::uint64_t, const Node*>> order;  // nearest(): (live points, block)
  detail::ScanIndex scan;             // search = scan: the float32 copy and its buffers
  std::uint64_t scan_candidates = 0;  // search = scan: float64 distances computed, all queries
  std::uint64_t tail_begin = 0;       // first library point not yet in a block
  int tail = NeighbourModel<M>::kDefaultTail;
  std::size_t max_block = 0;  // merges stop at this size

  // A recycled node, the one whose buffers fit `size` points most tightly if any does (so the
  // buffers reach their steady sizes and stop growing), else the largest.
  std::unique_ptr<Node> take(std::size_t size) {
    if (spare.empty()) return std::make_unique<Node>();
    std::size_t best = 0;
    for (std::size_t i = 1; i < spare.size(); ++i) {
      const std::size_t c = spare[i]->kd.capacity(), b = spare[best]->kd.capacity();
      if (b < size ? c > b : (c >= size && c < b)) best = i;
    }
    std::swap(spare[best], spare.back());
    auto n = std::move(spare.back());
    spare.pop_back();
    return n;
  }
  void give(std::unique_ptr<Node> n) {
    n->block.pts.clear();
    n->block.count = 0;
    spare.push_back(std::move(n));
  }
};

template <int M>
NeighbourModel<M>::NeighbourModel(int tau, int n_max, int theiler, NeighbourSearch search, int tail)
    : tau_(tau),
      span_((M - 1) * tau),
      n_max_(n_max),
      theiler_(theiler),
      search_(choose_search(search, M, n_max)) {
  if (tau < 1) throw ArgumentError("tau = " + std::to_string(tau) + " must be at least 1");
  if (static_cast<long long>(n_max) < static_cast<long long>(span_) + 3) {
    throw ArgumentError(
        "n_max = " + std::to_string(n_max) + " is too small for m = " + std::to_string(M) +
        ", tau = " + std::to_string(tau) + ": the store must hold more than (m-1) tau + 2 values");
  }
  if (theiler < 0) throw ArgumentError("theiler = " + std::to_string(theiler) + " must be >= 0");
  if (tail < 1) throw ArgumentError("tail must be at least 1");
  recent_.assign(static_cast<std::size_t>(span_) + 1, 0.0);
  // The ring starts small and doubles as the store fills, up to bit_ceil(n_max): a large n_max
  // costs memory only once that many values have arrived.
  points_.resize(std::min<std::uint64_t>(1024, std::bit_ceil(static_cast<std::uint64_t>(n_max))));
  mask_ = points_.size() - 1;
  index_ = std::make_unique<Index>();
  index_->tail = tail;
  if (search_ == NeighbourSearch::scan) index_->scan.reset(M, tau, static_cast<std::size_t>(n_max));
  index_->max_block =
      std::max<std::size_t>(static_cast<std::size_t>(tail), static_cast<std::size_t>(n_max) / 2);
}

template <int M>
NeighbourModel<M>::~NeighbourModel() = default;
template <int M>
NeighbourModel<M>::NeighbourModel(NeighbourModel&&) noexcept = default;
template <int M>
NeighbourModel<M>& NeighbourModel<M>::operator=(NeighbourModel&&) noexcept = default;

template <int M>
std::uint64_t NeighbourModel<M>::library_end() const {
  if (!has_state()) return oldest_;
  // Library points have a stored successor: i < k. The Theiler window removes k - i <= w.
  const std::uint64_t k = state_index();
  const auto w = static_cast<std::uint64_t>(theiler_);
  return k > w ? std::max(oldest_, k - w) : oldest_;
}

template <int M>
Eigen::Map<const typename NeighbourModel<M>::Point> NeighbourModel<M>::point(
    std::uint64_t i) const {
  return Eigen::Map<const Point>(points_[i & mask_].data());
}

template <int M>
void NeighbourModel<M>::push(double y) {
  const std::uint64_t k = pushed_++;
  recent_[k % recent_.size()] = y;
  if (pushed_ > static_cast<std::uint64_t>(n_max_)) ++oldest_;  // the oldest value leaves
  if (search_ == NeighbourSearch::scan) index_->scan.push(y);
  if (!has_state()) return;
  // The new phase point P_{k - span} = [y_{k-span}, y_{k-span+tau}, ..., y_k].
  const std::uint64_t i = k - static_cast<std::uint64_t>(span_);
  if (i - oldest_ + 1 > points_.size()) grow();
  auto& p = points_[i & mask_];
  for (int d = 0; d < M; ++d) {
    p[d] = recent_[(i + static_cast<std::uint64_t>(d * tau_)) % recent_.size()];
  }

  Index& ix = *index_;
  // Blocks wholly evicted go first; the front block may stay partly evicted (the search skips
  // indices below library_begin()).
  while (!ix.blocks.empty() && ix.blocks.front()->block.end() <= oldest_) {
    ix.give(std::move(ix.blocks.front()));
    ix.blocks.pop_front();
  }
  if (ix.tail_begin < oldest_) ix.tail_begin = oldest_;
  if (search_ == NeighbourSearch::brute_force || search_ == NeighbourSearch::scan) return;
  // Library points are i' < state_index() (before the Theiler window, which the search
  // applies): flush the tail into a tree when it is full.
  const std::uint64_t lib_end = i;
  if (lib_end - ix.tail_begin < static_cast<std::uint64_t>(ix.tail)) return;
  const bool nf = search_ == NeighbourSearch::nanoflann;
  auto node = ix.take(static_cast<std::size_t>(lib_end - ix.tail_begin));
  node->block.base = ix.tail_begin;
  node->block.count = static_cast<std::size_t>(lib_end - ix.tail_begin);
  node->block.level = 0;
  if (nf) {
    for (std::uint64_t j = ix.tail_begin; j < lib_end; ++j)
      node->block.pts.push_back(points_[j & mask_]);
  }
  ix.tail_begin = lib_end;
  // Merge while the previous block is no larger than the new one, within the size cap.
  while (!ix.blocks.empty()) {
    auto& prev = ix.blocks.back();
    const std::uint64_t prev_live_begin = std::max(prev->block.base, oldest_);
    const std::size_t prev_live = static_cast<std::size_t>(prev->block.end() - prev_live_begin);
    if (prev_live > node->block.count || prev_live + node->block.count > ix.max_block) break;
    auto merged = ix.take(prev_live + node->block.count);
    merged->block.base = prev_live_begin;
    merged->block.count = prev_live + node->block.count;
    merged->block.level = std::max(prev->block.level, node->block.level) + 1;
    if (nf) {
      const auto& pp = prev->block.pts;
      merged->block.pts.insert(
          merged->block.pts.end(),
          pp.begin() + static_cast<std::ptrdiff_t>(prev_live_begin - prev->block.base), pp.end());
      merged->block.pts.insert(merged->block.pts.end(), node->block.pts.begin(),
                               node->block.pts.end());
    }
    ix.give(std::move(node));
    ix.give(std::move(prev));
    ix.blocks.pop_back();
    node = std::move(merged);
  }
  if (nf) {
    node->tree.buildIndex();
  } else {
    // Every point of a block is still in the ring (the block holds no evicted point).
    const std::uint64_t base = node->block.base;
    node->kd.build(base, node->block.count,
                   [&](std::size_t j) { return points_[(base + j) & mask_].data(); });
  }
  ix.blocks.push_back(std::move(node));
}

template <int M>
void NeighbourModel<M>::grow() {
  std::vector<std::array<double, M>> bigger(points_.size() * 2);
  const std::uint64_t new_mask = bigger.size() - 1;
  const std::uint64_t end = pushed_ - 1 - static_cast<std::uint64_t>(span_);  // the new point
  for (std::uint64_t j = oldest_; j < end; ++j) bigger[j & new_mask] = points_[j & mask_];
  points_ = std::move(bigger);
  mask_ = new_mask;
}

template <int M>
std::span<const Neighbour> NeighbourModel<M>::nearest_brute_force(int l) {
  const std::uint64_t lo = library_begin(), hi = library_end();
  KnnSet set = query_set(result_, l, lo, hi);
  const double* q = points_[state_index() & mask_].data();
  scan<M>(points_, mask_, q, lo, hi, set);
  return {result_.data(), static_cast<std::size_t>(set.size())};
}

template <int M>
std::span<const Neighbour> NeighbourModel<M>::nearest_scan(int l) {
  const std::uint64_t lo = library_begin(), hi = library_end();
  KnnSet set = query_set(result_, l, lo, hi);
  const double* q = points_[state_index() & mask_].data();
  Index& ix = *index_;
  // Every point whose float64 distance can be among the l smallest (scan_search.hpp), in
  // index order, gets its float64 distance; the ranking below (or the set) decides exactly.
  std::span<const std::uint32_t> cand;
  if (!ix.scan.candidates(q, lo, static_cast<std::size_t>(hi - lo), l, cand)) {
    scan<M>(points_, mask_, q, lo, hi, set);  // a query beyond float32's range: float64 only
    ix.scan_candidates += hi - lo;
    return {result_.data(), static_cast<std::size_t>(set.size())};
  }
  ix.scan_candidates += cand.size();
  if (cand.size() > kRanked) {
    for (std::uint32_t j : cand) {
      const std::uint64_t i = lo + j;
      const double d2 = distance2<M>(q, points_[i & mask_].data());
      if (d2 <= set.bound()) set.offer(d2, i);
    }
    return {result_.data(), static_cast<std::size_t>(set.size())};
  }
  // The l smallest by (distance, index), in that order, as the set would keep them, but without
  // its insertion sort, whose branches the data decide (about half of this function's time at
  // m = 5): each candidate's rank among all of them is counted, with no branch, and the first l
  // go to their places. The candidates come in increasing index, so of two at equal distances
  // the earlier ranks first, as in the set; a NaN distance, which the set never takes, neither
  // counts nor is placed.
  double d[kRanked];
  const std::size_t c = cand.size();
  for (std::size_t k = 0; k < c; ++k)
    d[k] = distance2<M>(q, points_[(lo + cand[k]) & mask_].data());
  const auto want = static_cast<std::size_t>(l);
  Neighbour placed[kRanked + 1];
  std::size_t numbers = 0;
  for (std::size_t k = 0; k < c; ++k) {
    std::size_t rank = 0;
    for (std::size_t j = 0; j < k; ++j) rank += d[j] <= d[k];
    for (std::size_t j = k + 1; j < c; ++j) rank += d[j] < d[k];
    const bool number = !std::isnan(d[k]);
    numbers += number;
    placed[number ? std::min(rank, want) : kRanked] = {lo + cand[k], d[k]};
  }
  const std::size_t count = std::min(numbers, want);
  std::copy_n(placed, count, result_.begin());
  return {result_.data(), count};
}

template <int M>
std::uint64_t NeighbourModel<M>::scan_candidates() const {
  return index_ ? index_->scan_candidates : 0;  // 0 for a model moved from
}

template <int M>
std::span<const Neighbour> NeighbourModel<M>::nearest(int l) {
  if (search_ == NeighbourSearch::brute_force) return nearest_brute_force(l);
  if (search_ == NeighbourSearch::scan) return nearest_scan(l);
  const std::uint64_t lo = library_begin(), hi = library_end();
  KnnSet set = query_set(result_, l, lo, hi);
  const double* q = points_[state_index() & mask_].data();
  Index& ix = *index_;
  // The trees with the most live points first, so the bound is tight early and prunes the
  // rest (the oldest tree is partly evicted: its dead points tighten nothing); then the tail
  // of the newest points.
  const nanoflann::SearchParams params;
  auto& order = ix.order;  // reused: no allocation once it has held every block
  order.clear();
  for (const auto& node : ix.blocks) {
    const std::uint64_t b = std::max(node->block.base, lo), e = std::min(node->block.end(), hi);
    if (e > b) order.emplace_back(e - b, node.get());
  }
  std::sort(order.begin(), order.end(),
            [](const auto& x, const auto& y) { return x.first > y.first; });
  for (std::size_t j = 0; j < order.size(); ++j) {
    const auto& node = *order[j].second;
    if (search_ == NeighbourSearch::nanoflann) {
      typename Index::TreeResult res{set, node.block.base};
      node.tree.findNeighbors(res, q, params);
    } else {
      node.kd.search(q, set, lo, hi);
    }
  }
  scan<M>(points_, mask_, q, std::max(ix.tail_begin, lo), hi, set);
  return {result_.data(), static_cast<std::size_t>(set.size())};
}

template class NeighbourModel<2>;
template class NeighbourModel<3>;
template class NeighbourModel<4>;
template class NeighbourModel<5>;

NeighbourSearch choose_search(NeighbourSearch search, int m, int n_max) {
  if (search != NeighbourSearch::automatic) return search;
  if (!detail::ScanIndex::vectorised()) return NeighbourSearch::kdtree;
  // Where the scan's step, per kernel and m, was as slow as the KD-tree's, rounded down to a
  // multiple of 5,000 (scripts/crossover.sh, docs/PERFORMANCE.md, "Which search"): the
  // scan's cost grows with n_max, the KD-tree's with about log n_max, and the KD-tree prunes the
  // less the more dimensions. The AVX2 row is from a CPU whose widest kernel it is (an AMD Zen 3):
  // the earliest crossover of the real lanes' searches, the lane with motion and the synthetic
  // series' steps, but 10,000 at m = 2, where the synthetic series was 1.02 at its smallest
  // n_max, 10,000, and the real lane 0.84: the real lane keeps the scan.
  constexpr int kAvx2UpTo[] = {0, 0, 10000, 15000, 20000, 50000};
  constexpr int kAvx512UpTo[] = {0, 0, 15000, 25000, 40000, 75000};
  const int* up_to =
      detail::ScanIndex::kernel() >= detail::ScanKernel::avx512 ? kAvx512UpTo : kAvx2UpTo;
  return n_max <= up_to[std::clamp(m, 2, 5)] ? NeighbourSearch::scan : NeighbourSearch::kdtree;
}

std::string_view scan_kernel() {
  return detail::ScanIndex::kernel_name(detail::ScanIndex::kernel());
}

void check_neighbour_count(int m, int l) {
  if (l <= m + 1) {
    throw ArgumentError("l = " + std::to_string(l) + " must be greater than m + 1 = " +
                        std::to_string(m + 1) + " (the paper's condition on the neighbours)");
  }
}

void check_phase_space(int m, int tau, int l, int theiler, std::size_t prior) {
  if (m < 2 || m > 5) {
    throw ArgumentError("m = " + std::to_string(m) + " is outside 2..5 (the paper's eq. 12)");
  }
  if (tau < 1) throw ArgumentError("tau = " + std::to_string(tau) + " must be at least 1");
  check_neighbour_count(m, l);
  check_param(neighbour_params::l, l);
  check_param(neighbour_params::theiler, theiler);
  const long long span = static_cast<long long>(m - 1) * tau;
  const long long library = static_cast<long long>(prior) - span - 1 - theiler;
  if (library < l) {
    throw Error("the prior window of " + std::to_string(prior) + " samples gives only " +
                std::to_string(std::max(0LL, library)) +
                " library phase points for m = " + std::to_string(m) +
                ", tau = " + std::to_string(tau) + "; l = " + std::to_string(l) + " are needed");
  }
}

AnyNeighbourModel make_neighbour_model(int m, int tau, int n_max, int theiler,
                                       NeighbourSearch search) {
  switch (m) {
    case 2:
      return NeighbourModel<2>(tau, n_max, theiler, search);
    case 3:
      return NeighbourModel<3>(tau, n_max, theiler, search);
    case 4:
      return NeighbourModel<4>(tau, n_max, theiler, search);
    case 5:
      return NeighbourModel<5>(tau, n_max, theiler, search);
    default:
      throw ArgumentError("m = " + std::to_string(m) + " is outside 2..5 (the paper's eq. 12)");
  }
}

int dimension_of(const AnyNeighbourModel& model) {
  return model.index() == 0 ? 0 : static_cast<int>(model.index()) + 1;
}

}  // namespace driftflow
