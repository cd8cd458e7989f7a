/// \file
/// Centralised assignment (see assignment.hpp): LEMON preflow for the cardinality, LEMON
/// network simplex for the cost, optional column generation over the pairs left out.
#include "hac/fleet/assignment.hpp"

#include <lemon/network_simplex.h>
#include <lemon/preflow.h>
#include <lemon/static_graph.h>

#include <algorithm>
#include <climits>
#include <cmath>
#include <memory>
#include <new>
#include <numeric>
#include <optional>
#include <utility>

namespace hac::fleet {

std::string_view to_string(AssignmentError error) {
  switch (error) {
    case AssignmentError::capacity_size:
      return "capacity_size";
    case AssignmentError::task_order:
      return "task_order";
    case AssignmentError::bad_options:
      return "bad_options";
    case AssignmentError::cost_out_of_range:
      return "cost_out_of_range";
    case AssignmentError::too_large:
      return "too_large";
    case AssignmentError::out_of_memory:
      return "out_of_memory";
    case AssignmentError::internal:
      return "internal";
  }
  return "unknown";
}

CostMatrix::CostMatrix(std::size_t robots, std::size_t tasks)
    : robots_(robots), tasks_(tasks), costs_(robots * tasks, infeasible) {}

bool CostMatrix::set(std::size_t r, std::size_t t, double cost) {
  if (r >= robots_ || t >= tasks_) return false;
  costs_[r * tasks_ + t] = std::isfinite(cost) ? cost : infeasible;
  return true;
}

bool CostMatrix::forbid(std::size_t r, std::size_t t) {
  if (r >= robots_ || t >= tasks_) return false;
  costs_[r * tasks_ + t] = infeasible;
  return true;
}

std::vector<std::uint32_t> tasks_of_robot(const Assignment& assignment, std::size_t r) {
  std::vector<std::uint32_t> out;
  for (std::size_t t = 0; t < assignment.robot_of_task.size(); ++t) {
    if (assignment.robot_of_task[t] >= 0 &&
        static_cast<std::size_t>(assignment.robot_of_task[t]) == r) {
      out.push_back(static_cast<std::uint32_t>(t));
    }
  }
  return out;
}

double assignment_cost(const CostMatrix& costs, const Assignment& assignment) {
  if (assignment.robot_of_task.size() != costs.tasks()) return CostMatrix::infeasible;
  double total = 0.0;
  for (std::size_t t = 0; t < costs.tasks(); ++t) {
    const std::int32_t r = assignment.robot_of_task[t];
    if (r < 0) continue;
    if (!costs.feasible(static_cast<std::size_t>(r), t)) return CostMatrix::infeasible;
    total += costs.cost(static_cast<std::size_t>(r), t);
  }
  return total;
}

namespace {

using Graph = lemon::StaticDigraph;
using Cost = std::int64_t;
using Simplex = lemon::NetworkSimplex<Graph, int, Cost>;
using MaxFlow = lemon::Preflow<Graph, Graph::ArcMap<int>>;

/// Marks an infeasible pair in the scaled costs (rounded costs stay within +-2^61).
constexpr Cost no_arc = std::numeric_limits<Cost>::min();

/// A robot-task pair that is an arc of the network.
struct Pair {
  std::uint32_t robot;
  std::uint32_t task;
};

/// The integer problem: rounded costs shifted to start at 0, effective capacities.
struct Problem {
  std::size_t robots = 0;
  std::size_t tasks = 0;
  std::vector<Cost> scaled;        ///< task-major (index()), no_arc if infeasible
  std::vector<std::uint32_t> cap;  ///< min(capacity, feasible tasks of the robot)
  std::size_t feasible_pairs = 0;
  std::size_t upper_bound = 0;  ///< min(sum of cap, tasks with a feasible robot)

  /// Pair (r, t) in `scaled` and in the masks: task-major, so that the per-task scans
  /// (candidates, pricing) read memory in order.
  std::size_t index(std::size_t r, std::size_t t) const { return t * robots + r; }
  Cost at(std::size_t r, std::size_t t) const { return scaled[index(r, t)]; }
};

Assignment empty_assignment(std::size_t robots, std::size_t tasks) {
  Assignment a;
  a.robot_of_task.assign(tasks, -1);
  a.task_of_robot.assign(robots, -1);
  a.load_of_robot.assign(robots, 0);
  return a;
}

/// Fills task_of_robot, load_of_robot, assigned and total_cost from robot_of_task.
void finish(const CostMatrix& costs, Assignment& a) {
  a.assigned = 0;
  for (std::size_t t = 0; t < a.robot_of_task.size(); ++t) {
    const std::int32_t r = a.robot_of_task[t];
    if (r < 0) continue;
    const auto ru = static_cast<std::size_t>(r);
    if (a.task_of_robot[ru] < 0) a.task_of_robot[ru] = static_cast<std::int32_t>(t);
    ++a.load_of_robot[ru];
    ++a.assigned;
  }
  a.total_cost = assignment_cost(costs, a);
}

/// Capacities as given, or 1 each; capacity_size if the span has the wrong length.
std::expected<std::vector<std::uint32_t>, AssignmentError> capacities(
    std::size_t robots, std::span<const std::uint32_t> capacity) {
  if (capacity.empty()) return std::vector<std::uint32_t>(robots, 1);
  if (capacity.size() != robots) return std::unexpected(AssignmentError::capacity_size);
  return std::vector<std::uint32_t>(capacity.begin(), capacity.end());
}

/// Rounds the costs to multiples of `resolution` and checks that LEMON's int64 arithmetic
/// cannot overflow: the network simplex's artificial arcs cost (W + 1) * nodes for a cost
/// range W, and its potentials stay within twice that, so (W + 1) * nodes * 8 must fit.
std::expected<Problem, AssignmentError> make_problem(const CostMatrix& costs,
                                                     std::vector<std::uint32_t> capacity,
                                                     double resolution) {
  Problem p;
  p.robots = costs.robots();
  p.tasks = costs.tasks();
  const std::size_t nodes = p.robots + p.tasks + 2;
  if (p.robots > INT_MAX / 2 || p.tasks > INT_MAX / 2 || nodes > INT_MAX) {
    return std::unexpected(AssignmentError::too_large);
  }
  constexpr double max_scaled = 0x1p61;  // |rounded cost| <= 2^61, so max - min fits
  p.scaled.assign(p.robots * p.tasks, no_arc);
  std::vector<std::uint32_t> robots_of_task(p.tasks, 0);
  std::vector<std::uint32_t> degree(p.robots, 0);
  Cost lo = std::numeric_limits<Cost>::max();
  Cost hi = std::numeric_limits<Cost>::min();
  // Transposes the row-major matrix in blocks of robots, so that reads and writes both
  // stay within a few cache lines per step.
  constexpr std::size_t block = 32;
  for (std::size_t r0 = 0; r0 < p.robots; r0 += block) {
    const std::size_t r1 = std::min(p.robots, r0 + block);
    for (std::size_t t = 0; t < p.tasks; ++t) {
      for (std::size_t r = r0; r < r1; ++r) {
        const double c = costs.row(r)[t];
        if (!(c < CostMatrix::infeasible)) continue;
        const double q = c / resolution;
        if (!(std::fabs(q) <= max_scaled)) {
          return std::unexpected(AssignmentError::cost_out_of_range);
        }
        const Cost s = std::llround(q);
        p.scaled[p.index(r, t)] = s;
        lo = std::min(lo, s);
        hi = std::max(hi, s);
        ++degree[r];
        ++robots_of_task[t];
      }
    }
  }
  for (std::size_t r = 0; r < p.robots; ++r) {
    p.feasible_pairs += degree[r];
    capacity[r] = std::min(capacity[r], degree[r]);
  }
  if (p.robots + p.tasks + p.feasible_pairs > INT_MAX) {
    return std::unexpected(AssignmentError::too_large);
  }
  if (p.feasible_pairs > 0) {
    const Cost range = hi - lo;
    if (range > std::numeric_limits<Cost>::max() / (8 * static_cast<Cost>(nodes)) - 1) {
      return std::unexpected(AssignmentError::cost_out_of_range);
    }
    for (Cost& s : p.scaled) {
      if (s != no_arc) s -= lo;
    }
  }
  std::size_t total_cap = 0;
  for (const std::uint32_t c : capacity) total_cap += c;
  const auto coverable = static_cast<std::size_t>(
      std::count_if(robots_of_task.begin(), robots_of_task.end(), [](auto n) { return n > 0; }));
  p.upper_bound = std::min(total_cap, coverable);
  p.cap = std::move(capacity);
  return p;
}

/// The network source -> robots -> tasks -> sink over a subset of the pairs. Nodes: source
/// 0, robot r at 1 + r, task t at 1 + R + t, sink R + T + 1. Arcs, in source order as
/// StaticDigraph needs: source->robot (R), then the pairs in (robot, task) order, then
/// task->sink (T); so the arc of pairs[i] has index R + i.
class Network {
 public:
  Network(const Problem& p, const std::vector<Pair>& pairs) : p_(p), pairs_(pairs) {
    std::vector<std::pair<int, int>> arcs;
    arcs.reserve(p.robots + pairs.size() + p.tasks);
    for (std::size_t r = 0; r < p.robots; ++r) arcs.emplace_back(0, robot_node(r));
    for (const Pair& e : pairs) arcs.emplace_back(robot_node(e.robot), task_node(e.task));
    for (std::size_t t = 0; t < p.tasks; ++t) arcs.emplace_back(task_node(t), sink_node());
    graph_.build(sink_node() + 1, arcs.begin(), arcs.end());
    upper_ = std::make_unique<Graph::ArcMap<int>>(graph_, 1);
    cost_ = std::make_unique<Graph::ArcMap<Cost>>(graph_, 0);
    for (std::size_t r = 0; r < p.robots; ++r) {
      (*upper_)[graph_.arc(static_cast<int>(r))] = static_cast<int>(p.cap[r]);
    }
    for (std::size_t i = 0; i < pairs.size(); ++i) {
      (*cost_)[pair_arc(i)] = p.at(pairs[i].robot, pairs[i].task);
    }
  }

  /// A maximum flow, as the pairs it uses. Starts from a greedy first-fit flow (pairs in
  /// (robot, task) order, each taken while its robot has capacity and its task is free);
  /// if that reaches `upper_bound` it is maximum already, otherwise LEMON's preflow
  /// augments it (both phases, so that the flow itself is known). Nothing if LEMON rejects
  /// the starting flow (a bug).
  std::optional<std::vector<Pair>> max_flow(std::size_t upper_bound) {
    std::vector<std::uint32_t> left(p_.cap);
    std::vector<char> taken(p_.tasks, 0);
    std::vector<std::size_t> start;
    for (std::size_t i = 0; i < pairs_.size(); ++i) {
      const Pair& e = pairs_[i];
      if (left[e.robot] == 0 || taken[e.task]) continue;
      --left[e.robot];
      taken[e.task] = 1;
      start.push_back(i);
    }
    std::vector<Pair> used;
    if (start.size() < upper_bound) {
      Graph::ArcMap<int> flow0(graph_, 0);
      for (const std::size_t i : start) {
        flow0[pair_arc(i)] = 1;
        flow0[graph_.arc(static_cast<int>(pairs_[i].robot))] += 1;
        flow0[task_arc(pairs_[i].task)] = 1;
      }
      MaxFlow flow(graph_, *upper_, graph_.node(0), graph_.node(sink_node()));
      if (!flow.init(flow0)) return std::nullopt;
      flow.startFirstPhase();
      flow.startSecondPhase();
      for (std::size_t i = 0; i < pairs_.size(); ++i) {
        if (flow.flow(pair_arc(i)) > 0) used.push_back(pairs_[i]);
      }
    } else {
      for (const std::size_t i : start) used.push_back(pairs_[i]);
    }
    return used;
  }

  /// A minimum-cost flow of exactly `k` units; false unless LEMON reports OPTIMAL.
  bool min_cost_flow(int k) {
    simplex_ = std::make_unique<Simplex>(graph_);
    simplex_->upperMap(*upper_).costMap(*cost_).stSupply(graph_.node(0), graph_.node(sink_node()),
                                                         k);
    return simplex_->run(Simplex::BLOCK_SEARCH) == Simplex::OPTIMAL;
  }

  /// After min_cost_flow(): whether pairs[i] carries flow.
  bool uses(std::size_t i) const { return simplex_->flow(pair_arc(i)) > 0; }
  /// After min_cost_flow(): the node potentials of the robots and of the tasks. The reduced
  /// cost of pair (r, t) is c(r, t) + pi_robot[r] - pi_task[t] (LEMON's sign convention);
  /// at an optimum none is negative on an arc without flow.
  std::pair<std::vector<Cost>, std::vector<Cost>> potentials() const {
    std::vector<Cost> robot(p_.robots);
    std::vector<Cost> task(p_.tasks);
    for (std::size_t r = 0; r < p_.robots; ++r) {
      robot[r] = simplex_->potential(graph_.node(robot_node(r)));
    }
    for (std::size_t t = 0; t < p_.tasks; ++t) {
      task[t] = simplex_->potential(graph_.node(task_node(t)));
    }
    return {std::move(robot), std::move(task)};
  }

 private:
  int robot_node(std::size_t r) const { return static_cast<int>(1 + r); }
  int task_node(std::size_t t) const { return static_cast<int>(1 + p_.robots + t); }
  int sink_node() const { return static_cast<int>(1 + p_.robots + p_.tasks); }
  Graph::Arc pair_arc(std::size_t i) const { return graph_.arc(static_cast<int>(p_.robots + i)); }
  Graph::Arc task_arc(std::size_t t) const {
    return graph_.arc(static_cast<int>(p_.robots + pairs_.size() + t));
  }

  const Problem& p_;
  const std::vector<Pair>& pairs_;
  Graph graph_;
  std::unique_ptr<Graph::ArcMap<int>> upper_;
  std::unique_ptr<Graph::ArcMap<Cost>> cost_;
  std::unique_ptr<Simplex> simplex_;
};

/// The pairs marked in `mask` (indexed like Problem::index), in (robot, task) order: a
/// counting sort by robot over a task-major scan.
std::vector<Pair> pairs_of(const Problem& p, const std::vector<char>& mask) {
  std::vector<std::size_t> next(p.robots + 1, 0);
  for (std::size_t t = 0; t < p.tasks; ++t) {
    for (std::size_t r = 0; r < p.robots; ++r) next[r + 1] += mask[p.index(r, t)] ? 1U : 0U;
  }
  std::partial_sum(next.begin(), next.end(), next.begin());
  std::vector<Pair> pairs(next[p.robots]);
  for (std::size_t t = 0; t < p.tasks; ++t) {
    for (std::size_t r = 0; r < p.robots; ++r) {
      if (mask[p.index(r, t)]) {
        pairs[next[r]++] = {static_cast<std::uint32_t>(r), static_cast<std::uint32_t>(t)};
      }
    }
  }
  return pairs;
}

/// Marks every feasible pair.
std::vector<char> feasible_mask(const Problem& p) {
  std::vector<char> mask(p.scaled.size(), 0);
  for (std::size_t i = 0; i < mask.size(); ++i) mask[i] = p.scaled[i] != no_arc ? 1 : 0;
  return mask;
}

/// Marks the k cheapest feasible robots of every task and the k cheapest feasible tasks of
/// every robot (ties: lower index), so that every robot with a feasible task has a
/// candidate and the candidates usually carry a maximum flow.
std::vector<char> candidates(const Problem& p, std::size_t k) {
  std::vector<char> mask(p.robots * p.tasks, 0);
  std::vector<std::pair<Cost, std::uint32_t>> line;
  auto keep_cheapest = [&] {
    if (line.size() > k) {
      std::nth_element(line.begin(), line.begin() + static_cast<std::ptrdiff_t>(k), line.end());
      line.resize(k);
    }
  };
  line.reserve(std::max(p.robots, p.tasks));
  for (std::size_t t = 0; t < p.tasks; ++t) {
    line.clear();
    for (std::size_t r = 0; r < p.robots; ++r) {
      if (p.at(r, t) != no_arc) line.emplace_back(p.at(r, t), static_cast<std::uint32_t>(r));
    }
    keep_cheapest();
    for (const auto& [c, r] : line) mask[p.index(r, t)] = 1;
  }
  // Per robot, in blocks of robots so that the task-major array is read in order.
  constexpr std::size_t block = 32;
  std::vector<std::vector<std::pair<Cost, std::uint32_t>>> rows(block);
  for (std::size_t r0 = 0; r0 < p.robots; r0 += block) {
    const std::size_t r1 = std::min(p.robots, r0 + block);
    for (auto& row : rows) row.clear();
    for (std::size_t t = 0; t < p.tasks; ++t) {
      for (std::size_t r = r0; r < r1; ++r) {
        if (p.at(r, t) != no_arc)
          rows[r - r0].emplace_back(p.at(r, t), static_cast<std::uint32_t>(t));
      }
    }
    for (std::size_t r = r0; r < r1; ++r) {
      line.swap(rows[r - r0]);
      keep_cheapest();
      for (const auto& [c, t] : line) mask[p.index(r, t)] = 1;
      line.swap(rows[r - r0]);
    }
  }
  return mask;
}

std::expected<Assignment, AssignmentError> solve(const CostMatrix& costs,
                                                 std::span<const std::uint32_t> capacity,
                                                 const OptimalOptions& options,
                                                 OptimalStats* stats) {
  if (!(std::isfinite(options.resolution) && options.resolution > 0.0)) {
    return std::unexpected(AssignmentError::bad_options);
  }
  auto cap = capacities(costs.robots(), capacity);
  if (!cap) return std::unexpected(cap.error());
  auto problem = make_problem(costs, std::move(*cap), options.resolution);
  if (!problem) return std::unexpected(problem.error());
  const Problem& p = *problem;
  OptimalStats st;
  Assignment result = empty_assignment(p.robots, p.tasks);
  if (p.upper_bound == 0) {
    if (stats) *stats = st;
    return result;
  }

  const bool dense = options.candidates_per_task == 0 || options.candidates_per_task >= p.robots;
  std::vector<char> mask = dense ? feasible_mask(p) : candidates(p, options.candidates_per_task);
  std::vector<Pair> pairs = pairs_of(p, mask);
  auto net = std::make_unique<Network>(p, pairs);

  // Phase 1: the maximum number of tasks. The candidate pairs usually reach the trivial
  // upper bound; if not, a maximum flow over every pair gives the number and its pairs
  // join the candidates, so that the candidate network can carry it.
  const auto candidate_flow = net->max_flow(p.upper_bound);
  if (!candidate_flow) return std::unexpected(AssignmentError::internal);
  std::size_t flow_value = candidate_flow->size();
  if (!dense && flow_value < p.upper_bound) {
    net.reset();  // it refers to `pairs`, about to change
    pairs = pairs_of(p, feasible_mask(p));
    const auto full_flow = Network(p, pairs).max_flow(p.upper_bound);
    if (!full_flow) return std::unexpected(AssignmentError::internal);
    flow_value = full_flow->size();
    for (const Pair& e : *full_flow) mask[p.index(e.robot, e.task)] = 1;
    pairs = pairs_of(p, mask);
    net = std::make_unique<Network>(p, pairs);
    st.full_max_flow = true;
  }

  // Phase 2: the cheapest flow of that value. Column generation: while some left-out pair
  // has a negative reduced cost, add the (at most k) most negative of each task and solve
  // again; when none has, the potentials prove the flow optimal over every pair.
  const std::size_t per_task = options.candidates_per_task;
  std::vector<std::pair<Cost, std::uint32_t>> negative;
  for (;;) {
    if (!net->min_cost_flow(static_cast<int>(flow_value))) {
      return std::unexpected(AssignmentError::internal);
    }
    ++st.pricing_rounds;
    if (dense) break;
    const auto [pi_robot, pi_task] = net->potentials();
    bool added = false;
    for (std::size_t t = 0; t < p.tasks; ++t) {
      negative.clear();
      for (std::size_t r = 0; r < p.robots; ++r) {
        const std::size_t i = p.index(r, t);
        if (mask[i] || p.scaled[i] == no_arc) continue;
        const Cost reduced = p.scaled[i] + pi_robot[r] - pi_task[t];
        if (reduced < 0) negative.emplace_back(reduced, static_cast<std::uint32_t>(r));
      }
      if (negative.size() > per_task) {
        std::nth_element(negative.begin(), negative.begin() + static_cast<std::ptrdiff_t>(per_task),
                         negative.end());
        negative.resize(per_task);
      }
      for (const auto& [reduced, r] : negative) mask[p.index(r, t)] = 1;
      added = added || !negative.empty();
    }
    if (!added) break;
    net.reset();  // it refers to `pairs`, about to change
    pairs = pairs_of(p, mask);
    net = std::make_unique<Network>(p, pairs);
  }
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    if (net->uses(i)) {
      result.robot_of_task[pairs[i].task] = static_cast<std::int32_t>(pairs[i].robot);
    }
  }
  st.arcs = pairs.size();

  finish(costs, result);
  // Checks that cannot fail unless LEMON or this file is wrong: the count is the maximum
  // flow, every pair is feasible, no robot is over capacity.
  if (result.assigned != flow_value || !std::isfinite(result.total_cost)) {
    return std::unexpected(AssignmentError::internal);
  }
  for (std::size_t r = 0; r < p.robots; ++r) {
    if (result.load_of_robot[r] > p.cap[r]) return std::unexpected(AssignmentError::internal);
  }
  if (stats) *stats = st;
  return result;
}

}  // namespace

std::expected<Assignment, AssignmentError> optimal_assignment(
    const CostMatrix& costs, std::span<const std::uint32_t> capacity, const OptimalOptions& options,
    OptimalStats* stats) {
  try {
    return solve(costs, capacity, options, stats);
  } catch (const std::bad_alloc&) {
    return std::unexpected(AssignmentError::out_of_memory);
  } catch (...) {
    return std::unexpected(AssignmentError::internal);
  }
}

std::expected<Assignment, AssignmentError> greedy_assignment(
    const CostMatrix& costs, std::span<const std::uint32_t> task_order,
    std::span<const std::uint32_t> capacity) {
  try {
    auto remaining = capacities(costs.robots(), capacity);
    if (!remaining) return std::unexpected(remaining.error());
    std::vector<std::uint32_t> order;
    if (task_order.empty()) {
      order.resize(costs.tasks());
      std::iota(order.begin(), order.end(), 0U);
    } else {
      std::vector<char> seen(costs.tasks(), 0);
      for (const std::uint32_t t : task_order) {
        if (t >= costs.tasks() || seen[t]) return std::unexpected(AssignmentError::task_order);
        seen[t] = 1;
      }
      order.assign(task_order.begin(), task_order.end());
    }
    Assignment result = empty_assignment(costs.robots(), costs.tasks());
    for (const std::uint32_t t : order) {
      std::size_t best = costs.robots();
      double best_cost = CostMatrix::infeasible;
      for (std::size_t r = 0; r < costs.robots(); ++r) {
        const double c = costs.cost(r, t);
        if ((*remaining)[r] > 0 && c < best_cost) {  // strict: ties keep the lower index
          best = r;
          best_cost = c;
        }
      }
      if (best == costs.robots()) continue;
      --(*remaining)[best];
      result.robot_of_task[t] = static_cast<std::int32_t>(best);
    }
    finish(costs, result);
    return result;
  } catch (const std::bad_alloc&) {
    return std::unexpected(AssignmentError::out_of_memory);
  } catch (...) {
    return std::unexpected(AssignmentError::internal);
  }
}

}  // namespace hac::fleet
