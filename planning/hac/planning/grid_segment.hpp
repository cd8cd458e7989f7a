#pragma once
/// \file
/// The cells a straight segment crosses on a grid: the exact motion check for grid robots.
///
/// Voxel traversal of Amanatides & Woo (1987, "A fast voxel traversal algorithm for ray
/// tracing"), in the grid's continuous frame: x = column, y = row, cell (r, c) is the
/// half-open square [c, c+1) x [r, r+1). Interval-sampled checks (OMPL's
/// DiscreteMotionValidator) can step over a cell corner; this visits every cell instead, and
/// where the segment passes through a grid vertex it also visits the two side cells, so a
/// robot of any footprint inside its cell never clips an obstacle corner.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <limits>

#include "hac/mapping/grid_map.hpp"

namespace hac::planning {

/// How a visited cell lies on the segment.
enum class SegmentCell : std::uint8_t {
  on_path,      ///< one of a 4-connected chain of cells from the first to the last
  corner_side,  ///< the other side cell where the segment passes through a grid vertex
};

/// Calls `visit(cell, t, kind)` for every cell the segment from (x0, y0) to (x1, y1) touches,
/// in order, where `t` in [0, 1] is where along the segment it enters the cell. The
/// `on_path` cells form a 4-connected chain. Points are clamped into the grid. Stops and
/// returns false as soon as `visit` returns false; returns true otherwise.
template <class Visit>
bool for_each_segment_cell(std::int32_t rows, std::int32_t cols, double x0, double y0, double x1,
                           double y1, Visit&& visit) {
  const auto clamp_cell = [](double v, std::int32_t n) {
    const double f = std::floor(v);
    if (!(f >= 0.0)) return std::int32_t{0};  // also maps NaN to 0
    return f >= n ? n - 1 : static_cast<std::int32_t>(f);
  };
  const auto index = [cols](std::int32_t r, std::int32_t c) {
    return static_cast<mapping::CellIndex>(r * cols + c);
  };
  std::int32_t cx = clamp_cell(x0, cols), cy = clamp_cell(y0, rows);
  const std::int32_t ex = clamp_cell(x1, cols), ey = clamp_cell(y1, rows);
  if (!visit(index(cy, cx), 0.0, SegmentCell::on_path)) return false;

  constexpr double inf = std::numeric_limits<double>::infinity();
  const double dx = x1 - x0, dy = y1 - y0;
  const std::int32_t sx = dx > 0 ? 1 : -1, sy = dy > 0 ? 1 : -1;
  const double t_delta_x = dx != 0 ? 1.0 / std::abs(dx) : inf;
  const double t_delta_y = dy != 0 ? 1.0 / std::abs(dy) : inf;
  double t_max_x = dx > 0 ? (cx + 1 - x0) / dx : dx < 0 ? (x0 - cx) / -dx : inf;
  double t_max_y = dy > 0 ? (cy + 1 - y0) / dy : dy < 0 ? (y0 - cy) / -dy : inf;
  // Crossings closer than this (in segment parameter) count as passing through a vertex.
  constexpr double corner_tolerance = 1e-9;

  // Each step moves one axis toward the end cell (floor is monotone), so this loop runs
  // exactly |ex - cx| + |ey - cy| steps whatever the rounding.
  while (cx != ex || cy != ey) {
    if (cx != ex && cy != ey && std::abs(t_max_x - t_max_y) <= corner_tolerance) {
      const double t = std::min(t_max_x, t_max_y);
      if (!visit(index(cy, cx + sx), t, SegmentCell::on_path)) return false;
      if (!visit(index(cy + sy, cx), t, SegmentCell::corner_side)) return false;
      cx += sx;
      cy += sy;
      t_max_x += t_delta_x;
      t_max_y += t_delta_y;
      if (!visit(index(cy, cx), t, SegmentCell::on_path)) return false;
      continue;
    }
    const bool step_x = cy == ey || (cx != ex && t_max_x < t_max_y);
    double t;
    if (step_x) {
      t = t_max_x;
      cx += sx;
      t_max_x += t_delta_x;
    } else {
      t = t_max_y;
      cy += sy;
      t_max_y += t_delta_y;
    }
    if (!visit(index(cy, cx), std::clamp(t, 0.0, 1.0), SegmentCell::on_path)) return false;
  }
  return true;
}

}  // namespace hac::planning
