#include "hac/mapping/map_stats.hpp"

namespace hac::mapping {

std::size_t TerrainCounts::passable() const {
  std::size_t n = 0;
  for (std::size_t t = 0; t < by_terrain.size(); ++t)
    if (is_passable(static_cast<Terrain>(t))) n += by_terrain[t];
  return n;
}

TerrainCounts count_terrain(const GridMap& map) {
  TerrainCounts counts;
  for (Terrain t : map.terrain()) ++counts.by_terrain[static_cast<std::size_t>(t)];
  return counts;
}

Components label_components(const GridMap& map) {
  Components out;
  out.label.assign(map.size(), Components::none);
  std::vector<CellIndex> queue;  // reused across components; never holds a cell twice
  queue.reserve(map.size());
  std::array<CellIndex, 4> next{};
  for (std::size_t start = 0; start < map.size(); ++start) {
    if (out.label[start] != Components::none || !map.passable(static_cast<CellIndex>(start)))
      continue;
    const auto id = static_cast<std::uint32_t>(out.size.size());
    queue.clear();
    queue.push_back(static_cast<CellIndex>(start));
    out.label[start] = id;
    for (std::size_t head = 0; head < queue.size(); ++head) {
      const std::size_t n = map.neighbours(queue[head], next);
      for (std::size_t k = 0; k < n; ++k) {
        if (out.label[next[k]] != Components::none) continue;
        out.label[next[k]] = id;
        queue.push_back(next[k]);
      }
    }
    out.size.push_back(queue.size());
  }
  return out;
}

bool is_connected(const GridMap& map) {
  return label_components(map).count() <= 1;
}

}  // namespace hac::mapping
