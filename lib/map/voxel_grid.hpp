#pragma once
// The one occupancy interface every stage uses: the state at a point and ray casting that
// reports what a ray meets first. Backed by a dense voxel grid built once from the input map
// (OctoMap, point cloud), so a ray walks array cells, not tree lookups.
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "core/geometry.hpp"

namespace mmm::map {

enum class Occupancy : std::uint8_t { unknown = 0, free = 1, occupied = 2 };
const char* occupancyName(Occupancy o);

struct RayHit {
  // What stopped the ray: occupied or unknown, or free when it ran its full length.
  Occupancy stop = Occupancy::free;
  // Distance from the ray origin to the stop: the entry into the first non-free voxel, or the full length.
  double distance = 0.0;
  std::uint32_t steps = 0;  // voxels visited, for benchmarks
};

using Index3 = Eigen::Vector3i;

class VoxelGrid {
 public:
  VoxelGrid() = default;
  // `origin` is the minimum corner of voxel (0,0,0); voxel (i,j,k) spans origin + [i,i+1)*resolution.
  VoxelGrid(const Vec3& origin, double resolution, const Index3& dims, Occupancy fill = Occupancy::unknown);

  double resolution() const { return resolution_; }
  const Vec3& origin() const { return origin_; }
  const Index3& dims() const { return dims_; }
  std::size_t voxelCount() const { return cells_.size(); }
  Box3 bounds() const;

  bool inGrid(const Index3& i) const {
    return i.x() >= 0 && i.y() >= 0 && i.z() >= 0 && i.x() < dims_.x() && i.y() < dims_.y() && i.z() < dims_.z();
  }
  std::size_t linear(const Index3& i) const {
    return std::size_t(i.x()) + std::size_t(dims_.x()) * (std::size_t(i.y()) + std::size_t(dims_.y()) * std::size_t(i.z()));
  }
  Index3 indexOf(const Vec3& p) const;
  Vec3 centre(const Index3& i) const { return origin_ + (i.cast<double>().array() + 0.5).matrix() * resolution_; }

  Occupancy at(const Index3& i) const { return inGrid(i) ? Occupancy(cells_[linear(i)]) : Occupancy::unknown; }
  void set(const Index3& i, Occupancy o) { cells_[linear(i)] = std::uint8_t(o); }
  // State at a point; outside the grid everything is unknown.
  Occupancy state(const Vec3& p) const { return at(indexOf(p)); }

  // Walks the voxels from `from` along the unit vector `dir` for at most `max_length` metres
  // (Amanatides-Woo). A ray whose first voxel is not free stops at distance 0; a NaN max_length
  // is taken as 0.
  RayHit castRay(const Vec3& from, const Vec3& dir, double max_length) const;

  std::size_t count(Occupancy o) const;
  // Marks every voxel whose centre lies within `radius` of an occupied voxel's centre as occupied.
  void inflate(double radius);

  const std::vector<std::uint8_t>& cells() const { return cells_; }
  std::vector<std::uint8_t>& cells() { return cells_; }

 private:
  Vec3 origin_ = Vec3::Zero();
  double resolution_ = 0.1;
  Index3 dims_ = Index3::Zero();
  std::vector<std::uint8_t> cells_;
};

}  // namespace mmm::map
