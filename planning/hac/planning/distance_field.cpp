#include "hac/planning/distance_field.hpp"

namespace hac::planning {

std::expected<std::vector<std::uint32_t>, PlanError> distance_field(const mapping::GridMap& map,
                                                                    mapping::CellIndex goal) {
  std::vector<std::uint32_t> dist(map.size(), unreachable_distance);
  if (goal >= dist.size() || !map.passable(goal)) return std::unexpected(PlanError::goal_invalid);
  // Every cell enters the FIFO at most once, so a map-sized array with two cursors is enough.
  std::vector<mapping::CellIndex> fifo(map.size());
  std::size_t head = 0, tail = 0;
  dist[goal] = 0;
  fifo[tail++] = goal;
  std::array<mapping::CellIndex, 4> next{};
  while (head < tail) {
    const mapping::CellIndex c = fifo[head++];
    const std::size_t n = map.neighbours(c, next);
    for (std::size_t k = 0; k < n; ++k) {
      if (dist[next[k]] != unreachable_distance) continue;
      dist[next[k]] = dist[c] + 1;
      fifo[tail++] = next[k];
    }
  }
  return dist;
}

std::vector<std::uint32_t> connected_components(const mapping::GridMap& map) {
  std::vector<std::uint32_t> label(map.size(), no_component);
  std::vector<mapping::CellIndex> stack;
  std::array<mapping::CellIndex, 4> next{};
  std::uint32_t count = 0;
  for (mapping::CellIndex seed = 0; seed < label.size(); ++seed) {
    if (label[seed] != no_component || !map.passable(seed)) continue;
    label[seed] = count;
    stack.push_back(seed);
    while (!stack.empty()) {
      const mapping::CellIndex c = stack.back();
      stack.pop_back();
      const std::size_t n = map.neighbours(c, next);
      for (std::size_t k = 0; k < n; ++k) {
        if (label[next[k]] != no_component) continue;
        label[next[k]] = count;
        stack.push_back(next[k]);
      }
    }
    ++count;
  }
  return label;
}

}  // namespace hac::planning
