#include "map/voxel_grid.hpp"

#include "map/ray_walk.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace mmm::map {

const char* occupancyName(Occupancy o) {
  switch (o) {
    case Occupancy::unknown: return "unknown";
    case Occupancy::free: return "free";
    case Occupancy::occupied: return "occupied";
  }
  return "?";
}

VoxelGrid::VoxelGrid(const Vec3& origin, double resolution, const Index3& dims, Occupancy fill)
    : origin_(origin), resolution_(resolution), dims_(dims),
      cells_(std::size_t(dims.x()) * std::size_t(dims.y()) * std::size_t(dims.z()), std::uint8_t(fill)) {}

Box3 VoxelGrid::bounds() const {
  Box3 b;
  b.min = origin_;
  b.max = origin_ + dims_.cast<double>() * resolution_;
  return b;
}

Index3 VoxelGrid::indexOf(const Vec3& p) const {
  const Eigen::Array3d f = ((p - origin_) / resolution_).array().floor();
  // Clamp before the cast: far-away or non-finite points land outside the grid, never in UB.
  constexpr double lim = 1 << 30;
  Index3 i;
  for (int a = 0; a < 3; ++a) i[a] = std::isfinite(f[a]) ? int(std::clamp(f[a], -lim, lim)) : -1;
  return i;
}

RayHit VoxelGrid::castRay(const Vec3& from, const Vec3& dir, double max_length) const {
  RayHit hit;
  detail::RayWalk w;
  if (detail::startWalk(*this, from, dir, w, hit)) detail::finishWalk(*this, w, max_length, hit);
  return hit;
}

std::size_t VoxelGrid::count(Occupancy o) const {
  std::size_t n = 0;
  for (std::uint8_t c : cells_) n += (c == std::uint8_t(o));
  return n;
}

void VoxelGrid::inflate(double radius) {
  if (radius <= 0) return;
  const int r = int(std::floor(radius / resolution_ + 1e-9));
  std::vector<Index3> kernel;
  for (int z = -r; z <= r; ++z)
    for (int y = -r; y <= r; ++y)
      for (int x = -r; x <= r; ++x)
        if ((x * x + y * y + z * z) * resolution_ * resolution_ <= radius * radius + 1e-12 && (x || y || z))
          kernel.emplace_back(x, y, z);
  std::vector<std::uint8_t> out = cells_;
  Index3 i;
  for (i.z() = 0; i.z() < dims_.z(); ++i.z())
    for (i.y() = 0; i.y() < dims_.y(); ++i.y())
      for (i.x() = 0; i.x() < dims_.x(); ++i.x()) {
        if (cells_[linear(i)] != std::uint8_t(Occupancy::occupied)) continue;
        for (const Index3& k : kernel) {
          const Index3 j = i + k;
          if (inGrid(j)) out[linear(j)] = std::uint8_t(Occupancy::occupied);
        }
      }
  cells_ = std::move(out);
}

}  // namespace mmm::map
