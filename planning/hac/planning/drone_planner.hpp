#pragma once
/// \file
/// The drones' planning API: collision-free 3D paths, with OMPL kept behind it.
///
/// The same pattern as GridPlanner, for continuous space: a 3D RealVectorStateSpace bounded to
/// a box, RRTConnect (Kuffner & LaValle 2000) to find a path, OMPL's PathSimplifier to shorten
/// it. The world is given as a function, so the mapping module's OccupancyMap3D (OctoMap with
/// a DynamicEDT3D clearance) plugs in without planning depending on OctoMap types:
///
///     // OccupancyMap3D measures clearance between voxel centres: pad the radius by the
///     // voxel half-diagonal to stay clear of obstacle surfaces.
///     auto planner = DronePlanner::with_clearance(bounds,
///         [&map](double x, double y, double z) { return map.clearance(x, y, z); },
///         radius + resolution * std::sqrt(3.0), resolution / 2);

#include <chrono>
#include <expected>
#include <functional>
#include <memory>
#include <vector>

#include "hac/planning/plan_error.hpp"

namespace hac::planning {

/// A point in metres, in the world frame of the map.
struct Point3 {
  double x = 0.0;
  double y = 0.0;
  double z = 0.0;
  friend constexpr bool operator==(const Point3&, const Point3&) = default;
};

/// An axis-aligned box, `lo` < `hi` on every axis.
struct Box3 {
  Point3 lo;
  Point3 hi;
};

/// Waypoints from start to goal inclusive, joined by straight, collision-free segments.
using DronePath = std::vector<Point3>;

/// Per-query options for DronePlanner.
struct DronePlanOptions {
  /// Wall-clock budget for RRTConnect; sampling planners cannot prove that no path exists,
  /// so running out of it gives PlanError::timeout.
  std::chrono::microseconds time_budget{std::chrono::seconds(1)};
  /// Shorten the path (OMPL PathSimplifier) within `simplify_budget`. The shortened path is
  /// kept only if it passes PathGeometric::check(); otherwise the raw path is returned
  /// (simplification returned invalid paths in about 6% of cluttered queries on OMPL 1.5.2).
  bool simplify = true;
  std::chrono::microseconds simplify_budget{std::chrono::milliseconds(20)};
};

/// Point-to-point paths for one drone (a point or a sphere of `radius`) in a 3D box.
///
/// Thread contract: owner-only (RRTConnect keeps its trees); use one DronePlanner per thread.
/// The world functions are called only from the thread calling plan() or segment_free(),
/// and the world must not change during such a call (lock it or plan on a snapshot).
/// Paths are random (RRTConnect samples), but each one is checked before it is returned.
class DronePlanner {
 public:
  /// True where a drone may be.
  using FreeFn = std::function<bool(double x, double y, double z)>;
  /// Distance in metres from a point to the nearest obstacle (a Euclidean distance field).
  using ClearanceFn = std::function<double(double x, double y, double z)>;

  /// States are valid iff inside `bounds` and `is_free`; a segment is checked at points at most
  /// `resolution` metres apart (OMPL's DiscreteMotionValidator), so it may clip an obstacle
  /// corner by up to `resolution / 2` and miss obstacles thinner than `resolution`: inflate
  /// obstacles by that much where it matters. Errors: invalid_argument (empty box, no
  /// function, resolution <= 0).
  static std::expected<DronePlanner, PlanError> with_validity(Box3 bounds, FreeFn is_free,
                                                              double resolution);

  /// States are valid iff inside `bounds` with `clearance > radius`. Segments are checked by
  /// sphere tracing (Hart 1996): from each point, advance by the clearance left over the
  /// radius, never less than `tolerance`. For a 1-Lipschitz clearance (a true distance field)
  /// this misses nothing wider than `tolerance`, with far fewer calls than fixed sampling.
  /// Errors: invalid_argument (empty box, no function, radius < 0, tolerance <= 0).
  static std::expected<DronePlanner, PlanError> with_clearance(Box3 bounds, ClearanceFn clearance,
                                                               double radius,
                                                               double tolerance = 0.01);

  ~DronePlanner();
  DronePlanner(DronePlanner&&) noexcept;
  DronePlanner& operator=(DronePlanner&&) noexcept;
  DronePlanner(const DronePlanner&) = delete;
  DronePlanner& operator=(const DronePlanner&) = delete;

  /// A collision-free path from `from` to `to`. Errors: start_invalid, goal_invalid, timeout,
  /// internal.
  std::expected<DronePath, PlanError> plan(Point3 from, Point3 to,
                                           const DronePlanOptions& options = {});

  /// Whether a drone may be at `p` (the planner's state check).
  bool is_free(Point3 p) const;
  /// Whether the straight segment from `a` to `b` is free (the planner's motion check).
  bool segment_free(Point3 a, Point3 b) const;

  /// True when the last plan() returned the simplified path, false when it returned the raw one.
  bool last_simplified() const;

 private:
  struct Impl;
  explicit DronePlanner(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace hac::planning
