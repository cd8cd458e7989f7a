#pragma once
/// \file
/// 3D occupancy for drones: a GridMap extruded into an OctoMap octree (Hornung et al., Auton.
/// Robots 2013) with a Euclidean distance map (DynamicEDT3D, Lau et al., IJRR 2013) for
/// clearance queries. OctoMap types stay behind a pimpl: this header needs no OctoMap include.
///
/// Frame: x runs along columns, y along rows, z up, in metres; the origin is the outer corner
/// of cell (0, 0) on the floor, so cell (r, c) covers x in [c, c + 1) * cell_size and y in
/// [r, r + 1) * cell_size. Every obstacle cell of the grid is a solid column from the floor to
/// obstacle_height; everything else inside the bounds is free.
///
/// UNKNOWN space is occupied: a query outside bounds() (the floor-to-ceiling box over the
/// grid), or at a voxel the octree does not know, answers occupied() == true and
/// clearance() == 0. The floor and ceiling are bounds, not obstacles: clearance() measures the
/// distance to shelves only.

#include <cstddef>
#include <expected>
#include <memory>

#include "hac/mapping/grid_map.hpp"
#include "hac/mapping/load_error.hpp"

namespace hac::mapping {

/// How a GridMap becomes a volume; metres. Checked by OccupancyMap3D::from_grid.
struct Occupancy3DParams {
  double cell_size = 1.0;        ///< edge of one grid cell; a whole multiple of `resolution`
  double resolution = 0.25;      ///< edge of one voxel
  double obstacle_height = 2.0;  ///< shelves fill the voxel layers whose centre is below this
  double ceiling_height = 4.0;   ///< top of the volume, rounded up to whole voxels
  double max_clearance = 2.0;    ///< clearance() saturates here (distance map extent)
  /// Volumes with more voxels are refused (the distance map costs about 25 bytes per voxel;
  /// the default, 8 Mi voxels, is about 200 MB).
  std::size_t max_voxels = std::size_t{1} << 23;
};

/// An axis-aligned box, half-open: [min, max) on each axis.
struct Bounds3D {
  double min_x = 0, min_y = 0, min_z = 0;  ///< inclusive lower corner
  double max_x = 0, max_y = 0, max_z = 0;  ///< exclusive upper corner

  /// True when the point is inside; false for NaN.
  bool contains(double x, double y, double z) const {
    return x >= min_x && x < max_x && y >= min_y && y < max_y && z >= min_z && z < max_z;
  }
};

/// Occupancy and clearance of a warehouse volume. Thread contract: immutable after
/// construction; every const method may run concurrently from any number of threads (planners
/// share one map). Copies are cheap and share the same immutable data. A moved-from object
/// answers occupied() == true and clearance() == 0; its other methods must not be called.
class OccupancyMap3D {
 public:
  /// Extrudes `grid`. LoadErrc::bad_param (field = the parameter) for non-positive or
  /// non-finite sizes, a cell size that is not a whole number of voxels, an obstacle height
  /// above the ceiling, or a volume over max_voxels or beyond OctoMap's 2^15 voxels per axis.
  static std::expected<OccupancyMap3D, LoadError> from_grid(const GridMap& grid,
                                                            const Occupancy3DParams& params = {});

  /// True inside a shelf, and for unknown space (outside bounds()).
  bool occupied(double x, double y, double z) const;

  /// Distance in metres from the voxel holding (x, y, z) to the nearest occupied voxel,
  /// centre to centre, capped at params().max_clearance; 0 inside obstacles and outside
  /// bounds(). A point anywhere in the voxel is at least clearance - resolution * sqrt(3)
  /// from every obstacle surface.
  double clearance(double x, double y, double z) const;

  /// The volume: [0, cols * cell_size) x [0, rows * cell_size) x [0, ceiling).
  const Bounds3D& bounds() const;
  /// The parameters it was built with (ceiling_height rounded up to whole voxels).
  const Occupancy3DParams& params() const;
  /// Grid cell under (x, y); may be out of the grid's bounds.
  Cell cell_at(double x, double y) const;
  /// Voxels in the volume.
  std::size_t voxel_count() const;
  /// Voxels inside shelves.
  std::size_t occupied_voxel_count() const;

  OccupancyMap3D(const OccupancyMap3D&) = default;
  OccupancyMap3D(OccupancyMap3D&&) noexcept = default;
  OccupancyMap3D& operator=(const OccupancyMap3D&) = default;
  OccupancyMap3D& operator=(OccupancyMap3D&&) noexcept = default;
  ~OccupancyMap3D();

 private:
  struct Impl;
  explicit OccupancyMap3D(std::shared_ptr<const Impl> impl);
  std::shared_ptr<const Impl> impl_;  ///< never null, except in a moved-from object
};

}  // namespace hac::mapping
