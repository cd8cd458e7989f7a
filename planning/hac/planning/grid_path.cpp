#include "hac/planning/grid_path.hpp"

namespace hac::planning {

bool is_four_connected(const mapping::GridMap& map, std::span<const CellIndex> path) {
  if (path.empty()) return false;
  for (std::size_t i = 0; i < path.size(); ++i) {
    if (!map.passable(path[i])) return false;
    if (i > 0 && map.manhattan(path[i - 1], path[i]) != 1) return false;
  }
  return true;
}

double path_cost(std::span<const CellIndex> path, std::span<const float> extra_cost) {
  if (path.size() < 2) return 0.0;
  double cost = static_cast<double>(path.size() - 1);
  if (!extra_cost.empty())
    for (std::size_t i = 1; i < path.size(); ++i) cost += extra_cost[path[i]];
  return cost;
}

}  // namespace hac::planning
