#pragma once
/// \file
/// Centralised task assignment on a plain cost matrix: the `optimal` and `greedy` allocators
/// of the fleet (issue 3) and the yardstick for the auction of Phase 1 (SYSTEM.md, Eq. 4/9;
/// the same cost terms as Eq. 13). Pure functions: no actors, no runtime.
///
/// The optimum is a minimum-cost flow on the bipartite network
///
///     source --(cap_r, 0)--> robot r --(1, cost(r,t))--> task t --(1, 0)--> sink
///
/// solved exactly with LEMON's network simplex (primal network simplex with block-search
/// pivoting; B. Dezso, A. Juttner, P. Kovacs, "LEMON - an Open Source C++ Graph Template
/// Library", Electronic Notes in Theoretical Computer Science 264(5), 2011; P. Kovacs,
/// "Minimum-cost flow algorithms: an experimental evaluation", Optimization Methods and
/// Software 30(1), 2015). The flow value is first maximised with LEMON's preflow
/// (Goldberg-Tarjan push-relabel), so the number of assigned tasks is maximum before the
/// cost is minimised. No hand-written Hungarian algorithm.

#include <cstddef>
#include <cstdint>
#include <expected>
#include <limits>
#include <span>
#include <string_view>
#include <vector>

namespace hac::fleet {

/// Why an assignment could not be computed. No exception (ours, the standard library's or
/// LEMON's) leaves these functions.
enum class AssignmentError : std::uint8_t {
  capacity_size,      ///< `capacity` is neither empty nor one entry per robot
  task_order,         ///< `task_order` holds an index out of range or one index twice
  bad_options,        ///< `resolution` is not finite and positive
  cost_out_of_range,  ///< scaled to integers at `resolution`, the cost range would overflow
  too_large,          ///< more robots, tasks or pairs than LEMON's `int` indices can hold
  out_of_memory,      ///< an allocation failed
  internal,           ///< LEMON did not report an optimum, or the result failed its checks
};

/// A stable lower-case name, e.g. "cost_out_of_range", for logs and test messages.
std::string_view to_string(AssignmentError error);

/// The cost of robot r doing task t, for every pair; a pair may be infeasible (payload,
/// battery, robot class), and every pair starts infeasible until set().
///
/// Dense, row-major (robots x tasks doubles). Costs may be negative (bids of Eq. 4/9 can be).
/// Thread contract: plain value type; concurrent reads are safe, writes are owner-only.
class CostMatrix {
 public:
  /// A 0 x 0 matrix.
  CostMatrix() = default;
  /// `robots` x `tasks`, every pair infeasible. Allocates like std::vector (std::bad_alloc
  /// on exhaustion, the one exception of this header).
  CostMatrix(std::size_t robots, std::size_t tasks);

  std::size_t robots() const { return robots_; }
  std::size_t tasks() const { return tasks_; }

  /// Sets the cost of (r, t). A cost that is not finite (infinity, NaN) makes the pair
  /// infeasible. Returns false, changing nothing, if r or t is out of range.
  bool set(std::size_t r, std::size_t t, double cost);
  /// Makes (r, t) infeasible. Returns false, changing nothing, if r or t is out of range.
  bool forbid(std::size_t r, std::size_t t);

  /// Whether (r, t) is in range and feasible.
  bool feasible(std::size_t r, std::size_t t) const {
    return r < robots_ && t < tasks_ && costs_[r * tasks_ + t] < infeasible;
  }
  /// The cost of (r, t); +infinity if infeasible or out of range.
  double cost(std::size_t r, std::size_t t) const {
    return r < robots_ && t < tasks_ ? costs_[r * tasks_ + t] : infeasible;
  }
  /// Robot r's costs, one per task (+infinity = infeasible). Precondition: r < robots().
  std::span<const double> row(std::size_t r) const { return {costs_.data() + r * tasks_, tasks_}; }

  /// The value stored for infeasible pairs.
  static constexpr double infeasible = std::numeric_limits<double>::infinity();

 private:
  std::size_t robots_ = 0;
  std::size_t tasks_ = 0;
  std::vector<double> costs_;  ///< robots_ x tasks_, row-major
};

/// Who does what. `robot_of_task` is the primary record; the rest is derived from it.
struct Assignment {
  std::vector<std::int32_t> robot_of_task;   ///< per task: its robot, or -1 (unassigned)
  std::vector<std::int32_t> task_of_robot;   ///< per robot: its task, -1 if none; the
                                             ///< lowest-index one if it took several
  std::vector<std::uint32_t> load_of_robot;  ///< per robot: how many tasks it took
  double total_cost = 0.0;                   ///< sum of the matrix costs of the pairs
  std::size_t assigned = 0;                  ///< tasks with a robot

  bool operator==(const Assignment&) const = default;
};

/// The tasks of robot `r` in increasing task order (empty if none or r is out of range).
std::vector<std::uint32_t> tasks_of_robot(const Assignment& assignment, std::size_t r);

/// Tuning of optimal_assignment(). The defaults give the exact optimum of the rounded costs.
struct OptimalOptions {
  /// Costs are rounded to the nearest multiple of `resolution` (half away from zero) and
  /// solved in int64. The result minimises the rounded total, so its true total exceeds the
  /// true optimum by at most `assigned * resolution`. 1e-6 s with travel times in seconds.
  double resolution = 1e-6;
  /// 0: every feasible pair is an arc (dense). k > 0: column generation. Start from the k
  /// cheapest feasible robots of each task and the k cheapest feasible tasks of each robot
  /// (ties: lower index), plus the pairs of a maximum flow over every pair if these cannot
  /// carry as many tasks; after each solve, price the pairs left out with the solver's node
  /// potentials, add for each task its (at most k) pairs of most negative reduced cost, and
  /// solve again, until no reduced cost is negative. The potentials then prove the result
  /// optimal over the full matrix: exact for every k, which only trades network size
  /// against rounds. About 32 is 3-4x faster than dense at 1000 x 1000 and above.
  std::size_t candidates_per_task = 0;
};

/// What optimal_assignment() did, for benchmarks and tuning.
struct OptimalStats {
  std::size_t arcs = 0;            ///< robot-task arcs in the last network solved
  std::size_t pricing_rounds = 0;  ///< network simplex runs (1 when dense)
  bool full_max_flow = false;      ///< the cardinality had to be computed on every pair
};

/// The minimum-cost assignment among those assigning the most tasks: each robot r takes at
/// most `capacity[r]` tasks (empty span: 1 each), each task at most one robot, infeasible
/// pairs never. First the number of assigned tasks is maximised (a greedy flow, augmented
/// by LEMON's preflow unless it already meets the obvious upper bound), then the total cost
/// is minimised among maximum assignments (LEMON's network simplex, int64 costs at
/// `options.resolution`).
///
/// Deterministic: the network is built in a fixed order and neither LEMON algorithm draws
/// random numbers, so the same matrix, capacities and options give the same assignment on
/// every run, machine and thread. Among several optimal assignments the one returned is
/// fixed but not specified (it may change with `candidates_per_task`).
///
/// Cost (bench/actors/assignment_bench.cpp, travel-time costs, 2 cores): 1000 x 1000 in
/// 0.12-0.2 s dense, 0.05-0.1 s with candidates_per_task = 32 (load-dependent).
/// Errors: capacity_size, bad_options, cost_out_of_range, too_large, out_of_memory,
/// internal. `stats`, if not null, is filled on success.
std::expected<Assignment, AssignmentError> optimal_assignment(
    const CostMatrix& costs, std::span<const std::uint32_t> capacity = {},
    const OptimalOptions& options = {}, OptimalStats* stats = nullptr);

/// The greedy baseline: the tasks in `task_order` (empty span: 0, 1, ..., e.g. sort by
/// priority first), each to the feasible robot of least cost that still has capacity
/// (`capacity[r]`, empty span: 1 each), ties to the lower robot index; a task with no such
/// robot stays unassigned, as do tasks missing from `task_order`. With travel time as the
/// cost this is the "nearest idle robot" rule. O(robots x tasks), exact double comparisons.
/// Errors: capacity_size, task_order, out_of_memory.
std::expected<Assignment, AssignmentError> greedy_assignment(
    const CostMatrix& costs, std::span<const std::uint32_t> task_order = {},
    std::span<const std::uint32_t> capacity = {});

/// The total cost of `assignment` under `costs`, from its `robot_of_task` only (so an
/// auction's awards can be scored by filling just that vector), summed in task order.
/// +infinity if `robot_of_task` does not have one entry per task, names a robot out of
/// range, or uses an infeasible pair.
double assignment_cost(const CostMatrix& costs, const Assignment& assignment);

}  // namespace hac::fleet
