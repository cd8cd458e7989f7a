#include "hac/mapping/occupancy3d.hpp"

#include <dynamicEDT3D/dynamicEDTOctomap.h>
#include <octomap/OcTree.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

namespace hac::mapping {

/// The octree and its distance map. `edt` points into `tree`, so an Impl never moves (it lives
/// behind a shared_ptr) and neither is changed after from_grid returns.
struct OccupancyMap3D::Impl {
  explicit Impl(double resolution) : tree(resolution) {}

  Occupancy3DParams params;
  Bounds3D bounds;
  std::size_t voxels = 0;
  std::size_t occupied_voxels = 0;
  octomap::OcTree tree;
  std::unique_ptr<DynamicEDTOctomap> edt;
};

namespace {

/// OctoMap keys are 16 bits, centred on 2^15: voxel i of our volume has key base + i.
constexpr unsigned key_base = 32768;
constexpr std::int64_t max_voxels_per_axis = 32767;

std::unexpected<LoadError> bad(std::string field, std::string what) {
  return std::unexpected(LoadError{LoadErrc::bad_param, {}, 0, std::move(field), std::move(what)});
}

bool positive_finite(double v) {
  return std::isfinite(v) && v > 0.0;
}

octomap::OcTreeKey key(std::int64_t x, std::int64_t y, std::int64_t z) {
  return octomap::OcTreeKey(static_cast<octomap::key_type>(key_base + x),
                            static_cast<octomap::key_type>(key_base + y),
                            static_cast<octomap::key_type>(key_base + z));
}

/// What a box of voxels holds.
enum class Fill : std::uint8_t { free, occupied, mixed };

/// The extruded grid, asked box by box: a 2D prefix sum over obstacle cells answers "is this
/// box all shelf, all air, or both" in O(1), so the octree can be built top-down with one node
/// per homogeneous cube instead of one insertion per voxel.
class Extrusion {
 public:
  Extrusion(const GridMap& grid, std::int64_t voxels_per_cell, std::int64_t shelf_layers)
      : vpc_(voxels_per_cell),
        layers_(shelf_layers),
        cols_(grid.cols()),
        prefix_(
            static_cast<std::size_t>(grid.rows() + 1) * static_cast<std::size_t>(grid.cols() + 1),
            0) {
    for (std::int32_t r = 0; r < grid.rows(); ++r)
      for (std::int32_t c = 0; c < grid.cols(); ++c)
        at(r + 1, c + 1) = at(r, c + 1) + at(r + 1, c) - at(r, c) +
                           (grid.terrain(grid.index({r, c})) == Terrain::obstacle ? 1 : 0);
  }

  /// The voxels [x0, x1) x [y0, y1) x [z0, z1), all inside the volume.
  Fill classify(std::int64_t x0, std::int64_t x1, std::int64_t y0, std::int64_t y1, std::int64_t z0,
                std::int64_t z1) const {
    if (z0 >= layers_) return Fill::free;
    const std::int64_t c0 = x0 / vpc_, c1 = (x1 - 1) / vpc_ + 1;  // cells under the box
    const std::int64_t r0 = y0 / vpc_, r1 = (y1 - 1) / vpc_ + 1;
    const std::int64_t shelves = at(r1, c1) - at(r0, c1) - at(r1, c0) + at(r0, c0);
    if (shelves == 0) return Fill::free;
    if (shelves == (c1 - c0) * (r1 - r0) && z1 <= layers_) return Fill::occupied;
    return Fill::mixed;
  }

 private:
  std::int64_t& at(std::int64_t r, std::int64_t c) {
    return prefix_[static_cast<std::size_t>(r * (cols_ + 1) + c)];
  }
  std::int64_t at(std::int64_t r, std::int64_t c) const {
    return prefix_[static_cast<std::size_t>(r * (cols_ + 1) + c)];
  }

  std::int64_t vpc_;
  std::int64_t layers_;
  std::int64_t cols_;
  std::vector<std::int64_t> prefix_;
};

/// Fills the children of `node`, which spans `size` keys per axis from key (kx, ky, kz), with
/// the volume [0, n) (in voxels, from key_base). Children wholly outside the volume are not
/// created (unknown); homogeneous ones inside become leaves; the rest are split.
class TreeFiller {
 public:
  TreeFiller(octomap::OcTree& tree, const Extrusion& shape, std::int64_t nx, std::int64_t ny,
             std::int64_t nz)
      : tree_(tree),
        shape_(shape),
        n_{nx, ny, nz},
        occupied_(tree.getClampingThresMaxLog()),
        free_(tree.getClampingThresMinLog()) {}

  void fill(octomap::OcTreeNode* node, std::int64_t size, std::int64_t kx, std::int64_t ky,
            std::int64_t kz) {
    const std::int64_t half = size / 2;
    for (unsigned i = 0; i < 8; ++i) {
      // OctoMap's child order: bit 0 is x, bit 1 is y, bit 2 is z (octomap::computeChildIdx).
      const std::int64_t o[3] = {kx + ((i & 1u) ? half : 0), ky + ((i & 2u) ? half : 0),
                                 kz + ((i & 4u) ? half : 0)};
      std::int64_t lo[3], hi[3];
      bool outside = false, inside = true;
      for (int a = 0; a < 3; ++a) {
        lo[a] = o[a] - static_cast<std::int64_t>(key_base);
        hi[a] = lo[a] + half;
        outside = outside || hi[a] <= 0 || lo[a] >= n_[a];
        inside = inside && lo[a] >= 0 && hi[a] <= n_[a];
      }
      if (outside) continue;
      octomap::OcTreeNode* child = tree_.nodeChildExists(node, i) ? tree_.getNodeChild(node, i)
                                                                  : tree_.createNodeChild(node, i);
      const Fill f =
          inside ? shape_.classify(lo[0], hi[0], lo[1], hi[1], lo[2], hi[2]) : Fill::mixed;
      if (f != Fill::mixed && !tree_.nodeHasChildren(child))
        child->setLogOdds(f == Fill::occupied ? occupied_ : free_);
      else
        fill(child, half, o[0], o[1], o[2]);  // half > 1 here: one voxel is never mixed
    }
  }

 private:
  octomap::OcTree& tree_;
  const Extrusion& shape_;
  std::int64_t n_[3];
  float occupied_;
  float free_;
};

}  // namespace

OccupancyMap3D::OccupancyMap3D(std::shared_ptr<const Impl> impl) : impl_(std::move(impl)) {}
OccupancyMap3D::~OccupancyMap3D() = default;

std::expected<OccupancyMap3D, LoadError> OccupancyMap3D::from_grid(
    const GridMap& grid, const Occupancy3DParams& params) {
  Occupancy3DParams p = params;
  if (!positive_finite(p.resolution))
    return bad("resolution", "must be a positive number of metres");
  if (!positive_finite(p.cell_size)) return bad("cell_size", "must be a positive number of metres");
  if (!positive_finite(p.ceiling_height))
    return bad("ceiling_height", "must be a positive number of metres");
  if (!positive_finite(p.max_clearance))
    return bad("max_clearance", "must be a positive number of metres");
  if (!std::isfinite(p.obstacle_height) || p.obstacle_height < 0.0)
    return bad("obstacle_height", "must be a non-negative number of metres");
  if (p.obstacle_height > p.ceiling_height)
    return bad("obstacle_height",
               "is above the ceiling (" + std::to_string(p.ceiling_height) + " m)");
  if (grid.size() == 0) return bad("grid", "the grid has no cells");

  const double per_cell = p.cell_size / p.resolution;
  const auto vpc = static_cast<std::int64_t>(std::llround(per_cell));
  if (vpc < 1 || std::abs(per_cell - static_cast<double>(vpc)) > 1e-6 * per_cell)
    return bad("cell_size", "must be a whole number of voxels (resolution " +
                                std::to_string(p.resolution) + " m)");
  if (p.ceiling_height / p.resolution > static_cast<double>(max_voxels_per_axis))
    return bad("ceiling_height",
               "more than " + std::to_string(max_voxels_per_axis) + " voxels high");
  const std::int64_t nx = grid.cols() * vpc;
  const std::int64_t ny = grid.rows() * vpc;
  const auto nz = std::max<std::int64_t>(
      1, static_cast<std::int64_t>(std::ceil(p.ceiling_height / p.resolution - 1e-9)));
  if (nx > max_voxels_per_axis || ny > max_voxels_per_axis)
    return bad("resolution", "the map is " + std::to_string(nx) + " x " + std::to_string(ny) +
                                 " voxels; OctoMap keys allow " +
                                 std::to_string(max_voxels_per_axis) + " per axis");
  const auto voxels =
      static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny) * static_cast<std::size_t>(nz);
  if (voxels > p.max_voxels)
    return bad("max_voxels", std::to_string(nx) + " x " + std::to_string(ny) + " x " +
                                 std::to_string(nz) + " = " + std::to_string(voxels) +
                                 " voxels exceed the limit of " + std::to_string(p.max_voxels) +
                                 "; use a coarser resolution");
  p.ceiling_height = static_cast<double>(nz) * p.resolution;
  // Layer k is shelf when its centre (k + 0.5) * resolution is below obstacle_height.
  const std::int64_t shelf_layers = std::clamp<std::int64_t>(
      static_cast<std::int64_t>(std::ceil(p.obstacle_height / p.resolution - 0.5 - 1e-9)), 0, nz);

  try {
    auto impl = std::make_shared<Impl>(p.resolution);
    impl->params = p;
    impl->bounds = Bounds3D{0,
                            0,
                            0,
                            static_cast<double>(nx) * p.resolution,
                            static_cast<double>(ny) * p.resolution,
                            p.ceiling_height};
    impl->voxels = voxels;
    octomap::OcTree& tree = impl->tree;
    // Every voxel of the volume gets a value, so nothing inside the bounds is unknown. The
    // public API creates a root only by inserting a voxel: insert (0, 0, 0), then fill the
    // tree top-down around that path (TreeFiller reuses nodes that exist).
    tree.setNodeValue(key(0, 0, 0), tree.getClampingThresMinLog(), true);
    const Extrusion shape(grid, vpc, shelf_layers);
    TreeFiller(tree, shape, nx, ny, nz)
        .fill(tree.getRoot(), std::int64_t{1} << tree.getTreeDepth(), 0, 0, 0);
    tree.updateInnerOccupancy();
    tree.prune();
    std::size_t shelf_cells = 0;
    for (Terrain t : grid.terrain()) shelf_cells += t == Terrain::obstacle ? 1 : 0;
    impl->occupied_voxels = shelf_cells * static_cast<std::size_t>(vpc * vpc * shelf_layers);
    const octomap::point3d lo = tree.keyToCoord(key(0, 0, 0));  // centres of the corner voxels
    const octomap::point3d hi = tree.keyToCoord(key(nx - 1, ny - 1, nz - 1));
    // Nothing inside the box is unknown, so both unknown policies give the same distances;
    // `false` lets DynamicEDTOctomap visit only the occupied leaves instead of every voxel.
    impl->edt =
        std::make_unique<DynamicEDTOctomap>(static_cast<float>(p.max_clearance), &tree, lo, hi,
                                            /*treatUnknownAsOccupied=*/false);
    impl->edt->update(true);
    return OccupancyMap3D(std::move(impl));
  } catch (const std::exception& e) {  // bad_alloc from OctoMap or the distance map
    return bad("max_voxels", std::string("building the volume failed: ") + e.what());
  }
}

bool OccupancyMap3D::occupied(double x, double y, double z) const {
  if (!impl_ || !impl_->bounds.contains(x, y, z)) return true;
  const octomap::OcTreeNode* node = impl_->tree.search(x, y, z);
  return node == nullptr || impl_->tree.isNodeOccupied(node);
}

double OccupancyMap3D::clearance(double x, double y, double z) const {
  if (!impl_ || !impl_->bounds.contains(x, y, z)) return 0.0;
  const float d = impl_->edt->getDistance(
      octomap::point3d(static_cast<float>(x), static_cast<float>(y), static_cast<float>(z)));
  if (d < 0.0f) return 0.0;  // DynamicEDTOctomap::distanceValue_Error: outside its box
  return std::min(static_cast<double>(d), impl_->params.max_clearance);
}

const Bounds3D& OccupancyMap3D::bounds() const {
  return impl_->bounds;
}
const Occupancy3DParams& OccupancyMap3D::params() const {
  return impl_->params;
}
std::size_t OccupancyMap3D::voxel_count() const {
  return impl_->voxels;
}
std::size_t OccupancyMap3D::occupied_voxel_count() const {
  return impl_->occupied_voxels;
}

Cell OccupancyMap3D::cell_at(double x, double y) const {
  auto to_index = [this](double v) {
    const double i = std::floor(v / impl_->params.cell_size);
    return std::isfinite(i) && i >= -2147483648.0 && i <= 2147483647.0
               ? static_cast<std::int32_t>(i)
               : -1;
  };
  return {to_index(y), to_index(x)};
}

}  // namespace hac::mapping
