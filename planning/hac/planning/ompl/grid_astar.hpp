#pragma once
/// \file
/// GridAStar: A* on the 4-connected grid, as an OMPL planner.
///
/// Hart, Nilsson & Raphael (1968), "A formal basis for the heuristic determination of
/// minimum cost paths", IEEE Trans. SSC 4(2). OMPL 1.5 has no graph-search planner and its
/// sampling planners are several times slower on grids (see bench_grid_planning), so this one
/// fills the gap while keeping OMPL's interface: the same SpaceInformation, ProblemDefinition
/// and PathGeometric serve GridAStar here and RRTConnect for drones.

#include <ompl/base/Planner.h>
#include <ompl/base/SolutionNonExistenceProof.h>

#include <cstdint>
#include <vector>

#include "hac/mapping/grid_map.hpp"
#include "hac/planning/ompl/grid_space.hpp"

namespace hac::planning {

/// A* over the cells of a GridStateSpace.
///
/// - Space: needs a GridStateSpace (else solve() returns ABORT). Start and goal states stand
///   for the cells containing them; the solution's states are cell centres, each 4-adjacent
///   to the next.
/// - Validity: a cell is usable iff the SpaceInformation's checker accepts it; a move between
///   4-adjacent usable cells is taken as valid (GridMotionValidator agrees). With a
///   GridValidityChecker cells are tested by index, with any other checker through a State.
/// - Goals: GoalState or GoalStates (any cell of them; heuristic = nearest goal).
/// - Starts: all valid start states of the ProblemDefinition (multi-source search).
/// - Cost: unit moves, or a GridStepCostObjective's overlay; PathLengthOptimizationObjective
///   equals unit moves on the grid; other objectives give ABORT.
/// - Heuristic: Manhattan distance, consistent for move costs >= 1, so the first goal popped
///   is optimal and every cell is expanded at most once (closed set, lazy deletion).
/// - Ties: lowest f, then highest g (deepest first, far fewer expansions on open floor),
///   then lowest cell index: the same query always gives the same path.
/// - Termination: checks `ptc` every 256 expansions; returns TIMEOUT when it fires.
/// - No path: when the open list empties, sets a GridSearchExhausted non-existence proof on
///   the ProblemDefinition and returns ABORT (OMPL 1.5 has no INFEASIBLE status).
///
/// Scratch buffers (per-cell g, parent and a generation stamp; the heap) live in the planner
/// and are reused, so a query allocates only its solution path. Thread contract: owner-only,
/// like every OMPL planner.
class GridAStar : public ompl::base::Planner {
 public:
  explicit GridAStar(const ompl::base::SpaceInformationPtr& si);

  ompl::base::PlannerStatus solve(const ompl::base::PlannerTerminationCondition& ptc) override;
  /// Forgets the last query; keeps the buffers (they are invalidated by a generation bump).
  void clear() override;
  void setup() override;

  /// Cells expanded by the last solve().
  std::size_t expanded_count() const { return expanded_; }

 private:
  struct Node {
    double g;
    mapping::CellIndex parent;
    std::uint32_t stamp;  // 2*generation: seen this query; 2*generation+1: closed
  };
  struct OpenEntry {
    double f;
    double g;
    mapping::CellIndex cell;
  };
  enum class SearchResult : std::uint8_t { found, exhausted, terminated, bad_cost };

  template <class Valid, class StepCost>
  SearchResult search(const ompl::base::PlannerTerminationCondition& ptc, const Valid& valid,
                      const StepCost& step_cost);
  void next_generation();

  const GridStateSpace* grid_ = nullptr;
  std::vector<Node> nodes_;
  std::vector<OpenEntry> open_;
  std::vector<mapping::CellIndex> starts_, goals_;
  std::vector<mapping::Cell> goal_cells_;
  std::vector<std::uint32_t> goal_stamp_;
  std::vector<mapping::CellIndex> path_cells_;
  std::uint32_t generation_ = 0;
  mapping::CellIndex found_ = mapping::invalid_cell;
  std::size_t expanded_ = 0;
};

/// GridAStar's proof that no path exists: it expanded every cell reachable from the starts.
class GridSearchExhausted : public ompl::base::SolutionNonExistenceProof {
 public:
  GridSearchExhausted(const ompl::base::SpaceInformationPtr& si, std::size_t expanded)
      : ompl::base::SolutionNonExistenceProof(si), expanded_(expanded) {}
  /// Cells reachable from the starts (all of which were expanded).
  std::size_t reachable_cells() const { return expanded_; }

 private:
  std::size_t expanded_;
};

}  // namespace hac::planning
