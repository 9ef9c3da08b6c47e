// Phase-space store and exact l-nearest-neighbour search (paper eqs. 1, 18-20; spec section 4).
//
// The model keeps the newest `n_max` values of a lane (the oldest leave first) and the phase
// points P_i = [y_i, y_{i+tau}, ..., y_{i+span}], span = (m-1) tau, that they form. The current
// state X_k is the newest phase point; the library is every stored phase point whose successor
// P_{i+1} is stored too, i.e. all but the newest. nearest() returns the l library points
// closest to X_k in the Euclidean norm, nearest first and the older point first on equal
// distances, exactly: the KD-tree search returns the same list as a scan of every point.
//
// The index is updated incrementally (no rebuild per sample): new library points collect in a
// short tail that is scanned directly; when the tail is full it becomes a small KD-tree, and
// trees of similar size are merged into larger ones (the logarithmic method of Bentley and
// Saxe), dropping evicted points as they go. A query visits O(log n_max) trees, the ones with
// the most live points first, each insertion costs O(log^2 n_max) amortised, and memory stays
// proportional to m times the values stored (at most n_max; the store grows as values arrive,
// not up front). The trees are driftflow's own (leaves of 16 points stored dimension by
// dimension, stages/neighbours/kd_tree.hpp) or, with search = nanoflann, nanoflann's. In the
// steady state our trees reuse their buffers and nothing allocates; nanoflann's take a node
// pool with malloc for each tree they build (tests/test_allocations.cpp).
//
// Threading: a NeighbourModel is not thread-safe; one lane owns it and calls it from one thread
// at a time (different models are independent). Lifetime: the spans returned by nearest() stay
// valid until the next call of push() or nearest*().
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <string_view>
#include <variant>
#include <vector>

#include <Eigen/Core>

#include <driftflow/export.h>
#include <driftflow/params.hpp>

DRIFTFLOW_API_BEGIN

namespace driftflow {

struct Neighbour {
  std::uint64_t index;  // i of the library point P_i (the lane's sample index of its first value)
  double dist2;         // squared Euclidean distance to X_k
};

// kdtree: the incremental index over driftflow's own KD-tree (leaves stored dimension by
// dimension). nanoflann: the same incremental index over nanoflann's KD-tree. brute_force: the
// paper's "subtract all and take the l smallest" scan of every library point, in float64.
// scan: every library point too, but vectorised in float32 with an exact float64 check of the
// few candidates (stages/neighbours/scan_search.hpp). automatic ("auto", the default): scan or
// kdtree, whichever choose_search() names for the lane's m and n_max. All return the same
// neighbours; nanoflann and brute_force are there for checks and benchmarks.
enum class NeighbourSearch { kdtree, nanoflann, brute_force, scan, automatic };

// The search `automatic` stands for, from the measured crossover of the two exact searches
// (docs/PERFORMANCE.md, "Which search"): the scan while n_max is at most 15,000 / 25,000 /
// 40,000 / 75,000 for m = 2 / 3 / 4 / 5 with the AVX-512 kernel, 10,000 / 15,000 / 20,000 /
// 50,000 with AVX2, the KD-tree beyond; the KD-tree on CPUs without AVX2 and FMA, where the
// scan is not vectorised (scan_kernel()). Any other search is returned as it is.
NeighbourSearch choose_search(NeighbourSearch search, int m, int n_max);

// The vector kernel every scan of this process runs: "avx512vnni" (AVX-512 with VNNI: exact
// integer distances on a grid of the values, 16 points per instruction, while the values the
// query reaches lie within 4 of 0, else as "avx512"), "avx512" (float32, 16 points per
// instruction), "avx2" (AVX2 with FMA, 8) or "none" (plain loops; `automatic` then takes the
// KD-tree). The widest this CPU runs, at most the one the environment variable DRIFTFLOW_SIMD
// names (unset: no cap). Each keeps every point that can be among the neighbours and decides in
// float64, so the outputs are the same whichever runs. Read once, at the first call (or the
// first model that searches by scan); throws ArgumentError, then and at every later call, when
// DRIFTFLOW_SIMD names none of the four.
std::string_view scan_kernel();

namespace neighbour_params {
inline constexpr std::string_view search_choices[] = {"kdtree", "nanoflann", "brute_force", "scan",
                                                      "auto"};
inline constexpr ParamSpec tau{.name = "tau",
                               .type = ParamType::integer,
                               .unit = "samples",
                               .min = 1,
                               .max = 10000,
                               .default_value = 0,
                               .doc = "phase-space lag",
                               .has_special = true,
                               .special_value = 0,
                               .special_doc = "from cc_estimate"};
inline constexpr ParamSpec m{.name = "m",
                             .type = ParamType::integer,
                             .min = 2,
                             .max = 5,
                             .default_value = 0,
                             .doc = "embedding dimension (eq. 12)",
                             .has_special = true,
                             .special_value = 0,
                             .special_doc = "from cc_estimate"};
inline constexpr ParamSpec n_max{
    .name = "n_max",
    .type = ParamType::integer,
    .unit = "samples",
    .min = 500,
    .max = 1e8,
    .default_value = 0,
    .doc = "values kept in the phase-space store; the oldest leave first (>= n_min)",
    .has_special = true,
    .special_value = 0,
    .special_doc = "n_min"};
inline constexpr ParamSpec l{.name = "l",
                             .type = ParamType::integer,
                             .min = 3,
                             .max = 1000,
                             .default_value = 0,
                             .doc = "nearest neighbours of X_k used for the transition (l > m + 1)",
                             .has_special = true,
                             .special_value = 0,
                             .special_doc = "2m + 2"};
inline constexpr ParamSpec theiler{.name = "theiler",
                                   .type = ParamType::integer,
                                   .unit = "samples",
                                   .min = 0,
                                   .max = 1e6,
                                   .default_value = 0,
                                   .doc = "exclude library points P_i with k - i <= theiler"};
inline constexpr ParamSpec search{
    .name = "search",
    .type = ParamType::choice,
    .default_value = 4,
    .choices = search_choices,
    .doc =
        "neighbour search, all exact: auto (scan or kdtree by m and n_max), scan (vectorised "
        "float32 scan, float64 check), kdtree (incremental KD-tree), nanoflann, brute_force"};
inline constexpr const ParamSpec* all[] = {&tau, &m, &n_max, &l, &theiler, &search};
}  // namespace neighbour_params

template <int M>
class NeighbourModel {
  static_assert(M >= 2 && M <= 5, "the embedding dimension m is 2..5 (paper eq. 12)");

 public:
  using Point = Eigen::Matrix<double, M, 1>;
  static constexpr int kDimension = M;
  // Number of new library points collected before they become a tree.
  static constexpr int kDefaultTail = 32;

  // tau >= 1; n_max > (m-1) tau + 1 so that a library can exist; theiler >= 0.
  NeighbourModel(int tau, int n_max, int theiler = 0,
                 NeighbourSearch search = NeighbourSearch::automatic, int tail = kDefaultTail);
  ~NeighbourModel();
  NeighbourModel(NeighbourModel&&) noexcept;
  NeighbourModel& operator=(NeighbourModel&&) noexcept;
  NeighbourModel(const NeighbourModel&) = delete;
  NeighbourModel& operator=(const NeighbourModel&) = delete;

  // Appends the newest value y_k; evicts the oldest value beyond n_max.
  void push(double y);

  int tau() const { return tau_; }
  int theiler() const { return theiler_; }
  // The search in use (automatic resolved by choose_search()).
  NeighbourSearch search() const { return search_; }
  int span() const { return span_; }
  int n_max() const { return n_max_; }
  std::uint64_t values_pushed() const { return pushed_; }
  // A current state X_k exists once span + 1 values are stored.
  bool has_state() const { return pushed_ > static_cast<std::uint64_t>(span_); }
  // k: the index of X_k (its first value's sample index). Requires has_state().
  std::uint64_t state_index() const { return pushed_ - 1 - static_cast<std::uint64_t>(span_); }
  // The library: P_i for library_begin() <= i < library_end(), minus the Theiler window.
  std::uint64_t library_begin() const { return oldest_; }
  std::uint64_t library_end() const;
  // P_i for library_begin() <= i <= state_index().
  Eigen::Map<const Point> point(std::uint64_t i) const;
  Eigen::Map<const Point> state() const { return point(state_index()); }

  // The l library points nearest to X_k with the configured search. Requires has_state() and
  // at least l library points.
  std::span<const Neighbour> nearest(int l);
  // The same by scanning every library point, whatever the configured search.
  std::span<const Neighbour> nearest_brute_force(int l);
  // For measuring the scan: the points whose float64 distance it computed, summed over every
  // query so far (its candidates; about l + 1 per query on real recordings, every library
  // point for a query it scans in float64 alone). 0 when the search in use is not the scan.
  std::uint64_t scan_candidates() const;

 private:
  std::span<const Neighbour> nearest_scan(int l);
  struct Index;
  void grow();
  int tau_, span_, n_max_, theiler_;
  NeighbourSearch search_;
  std::uint64_t pushed_ = 0;    // values pushed so far; the newest value has index pushed_ - 1
  std::uint64_t oldest_ = 0;    // index of the oldest stored value (= oldest phase point)
  std::vector<double> recent_;  // the last span + 1 values, a ring
  std::vector<std::array<double, M>> points_;  // phase points, a ring of capacity mask_ + 1
  std::uint64_t mask_ = 0;
  std::vector<Neighbour> result_;
  std::unique_ptr<Index> index_;
};

extern template class NeighbourModel<2>;
extern template class NeighbourModel<3>;
extern template class NeighbourModel<4>;
extern template class NeighbourModel<5>;

// The paper's condition on the neighbours used per step: l > m + 1, so that the local
// transition fit is determined (eq. 20). Throws driftflow::Error naming both. The one place
// the rule is written; check_phase_space and the neighbours stage's YAML check call it.
void check_neighbour_count(int m, int l);

// The paper's conditions on a phase space of dimension m and lag tau over a window of `prior`
// values: m in 2..5, tau >= 1, l > m + 1, and at least l library points (phase points with a
// stored successor, outside the Theiler window). Throws driftflow::Error naming the value.
void check_phase_space(int m, int tau, int l, int theiler, std::size_t prior);

// A neighbour model of any dimension m = 2..5 (empty: none built yet).
using AnyNeighbourModel = std::variant<std::monostate, NeighbourModel<2>, NeighbourModel<3>,
                                       NeighbourModel<4>, NeighbourModel<5>>;

// An empty model of dimension m; throws driftflow::Error for m outside 2..5 and as the
// constructor does.
AnyNeighbourModel make_neighbour_model(int m, int tau, int n_max, int theiler = 0,
                                       NeighbourSearch search = NeighbourSearch::automatic);
// The dimension of a model, 0 when empty.
int dimension_of(const AnyNeighbourModel& model);

}  // namespace driftflow

DRIFTFLOW_API_END
