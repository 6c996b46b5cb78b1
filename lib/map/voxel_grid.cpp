#include "map/voxel_grid.hpp"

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
  Index3 idx = indexOf(from);
  Occupancy s = at(idx);
  hit.steps = 1;
  if (s != Occupancy::free) {
    hit.stop = s;
    hit.distance = 0.0;
    return hit;
  }
  constexpr double inf = std::numeric_limits<double>::infinity();
  int step[3];
  double t_max[3], t_delta[3];
  for (int a = 0; a < 3; ++a) {
    const double d = dir[a];
    if (d > 0) {
      step[a] = 1;
      t_max[a] = (origin_[a] + (idx[a] + 1) * resolution_ - from[a]) / d;
      t_delta[a] = resolution_ / d;
    } else if (d < 0) {
      step[a] = -1;
      t_max[a] = (origin_[a] + idx[a] * resolution_ - from[a]) / d;
      t_delta[a] = -resolution_ / d;
    } else {
      step[a] = 0;
      t_max[a] = inf;
      t_delta[a] = inf;
    }
  }
  // Walk with a linear index: a step along x moves by 1, along y by dims.x, along z by dims.x*dims.y.
  const std::ptrdiff_t stride[3] = {step[0], step[1] * std::ptrdiff_t(dims_.x()),
                                    step[2] * std::ptrdiff_t(dims_.x()) * dims_.y()};
  std::ptrdiff_t lin = std::ptrdiff_t(linear(idx));
  const std::uint8_t* cells = cells_.data();
  // Which axis comes next is close to random, so the step is chosen without branches: a
  // mispredicted branch per voxel cost more than the rest of the step. The choice is the nearest
  // boundary, ties to the higher axis (t is their minimum either way).
  double tx = t_max[0], ty = t_max[1], tz = t_max[2];
  int ix = idx[0], iy = idx[1], iz = idx[2];
  const unsigned nx = unsigned(dims_.x()), ny = unsigned(dims_.y()), nz = unsigned(dims_.z());
  for (;;) {
    const bool x_first = tx < ty, cx = x_first && tx < tz, cy = !x_first && ty < tz, cz = !cx && !cy;
    const double t = std::min(tx, std::min(ty, tz));
    if (t >= max_length) {
      hit.stop = Occupancy::free;
      hit.distance = max_length;
      return hit;
    }
    tx += cx ? t_delta[0] : 0.0;
    ty += cy ? t_delta[1] : 0.0;
    tz += cz ? t_delta[2] : 0.0;
    ix += cx ? step[0] : 0;
    iy += cy ? step[1] : 0;
    iz += cz ? step[2] : 0;
    lin += cx ? stride[0] : cy ? stride[1] : stride[2];
    ++hit.steps;
    if ((unsigned(ix) >= nx) | (unsigned(iy) >= ny) | (unsigned(iz) >= nz)) {
      hit.stop = Occupancy::unknown;
      hit.distance = t;
      return hit;
    }
    const Occupancy c = Occupancy(cells[lin]);
    if (c != Occupancy::free) {
      hit.stop = c;
      hit.distance = t;
      return hit;
    }
  }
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
