#include "sim/coverage.hpp"

#include <bit>
#include <cmath>

#include "core/error.hpp"
#include "map/flood_free.hpp"

namespace mmm::sim {

CoverageGrid::CoverageGrid(const map::VoxelGrid& truth, const Vec3& start, const CoverageOptions& o) : cell_(o.cell) {
  if (!(o.cell > 0) || !(o.clearance >= 0) || !(o.z_max > o.z_min)) throw UsageError("coverage: bad cell, clearance or band");
  const Box3 b = truth.bounds();
  origin_ = Vec3(b.min.x(), b.min.y(), std::max(b.min.z(), o.z_min));
  const double top = std::min(b.max.z(), o.z_max);
  dims_ = Eigen::Vector3i(int(std::floor((b.max.x() - origin_.x()) / cell_)), int(std::floor((b.max.y() - origin_.y()) / cell_)),
                          int(std::floor((top - origin_.z()) / cell_)));
  dims_ = dims_.cwiseMax(0);
  const std::size_t n = std::size_t(dims_.x()) * std::size_t(dims_.y()) * std::size_t(dims_.z());
  counted_.assign(n, 0);
  seen_.assign(n, 0);
  explored_.assign(n, 0);
  first_.assign(n, 0);
  const auto reach = map::floodFree(truth, truth.indexOf(start));
  const int r = int(std::ceil(o.clearance / truth.resolution() - 1e-9));
  const Eigen::Vector3i vd = truth.dims();
  const std::uint8_t* cells = truth.cells().data();
  auto cubeFree = [&](const map::Index3& v) {
    if ((v.array() - r < 0).any() || (v.array() + r >= vd.array()).any()) return false;
    for (int z = v.z() - r; z <= v.z() + r; ++z)
      for (int y = v.y() - r; y <= v.y() + r; ++y) {
        const std::uint8_t* row = cells + truth.linear(map::Index3(v.x() - r, y, z));
        for (int x = 0; x <= 2 * r; ++x)
          if (row[x] != std::uint8_t(map::Occupancy::free)) return false;
      }
    return true;
  };
  auto ballFree = [&](const map::Index3& v, const Vec3& c) {
    for (int dz = -r; dz <= r; ++dz)
      for (int dy = -r; dy <= r; ++dy)
        for (int dx = -r; dx <= r; ++dx) {
          const map::Index3 u(v.x() + dx, v.y() + dy, v.z() + dz);
          // Within the clearance ball (voxel centres), everything must be free.
          if ((truth.centre(u) - c).norm() <= o.clearance + 1e-9 && truth.at(u) != map::Occupancy::free) return false;
        }
    return true;
  };
  for (int k = 0; k < dims_.z(); ++k)
    for (int j = 0; j < dims_.y(); ++j)
      for (int i = 0; i < dims_.x(); ++i) {
        const Vec3 c = origin_ + (Vec3(i, j, k).array() + 0.5).matrix() * cell_;
        const map::Index3 v = truth.indexOf(c);
        if (!truth.inGrid(v) || !reach[truth.linear(v)]) continue;
        // The clearance ball lies in the cube of voxels v +- r: a cube all free (the common case, away
        // from obstacles) is clear at once; otherwise the ball decides, voxel centre by voxel centre.
        if (!cubeFree(v) && !ballFree(v, c)) continue;
        counted_[std::size_t(i) + std::size_t(dims_.x()) * (std::size_t(j) + std::size_t(dims_.y()) * std::size_t(k))] = 1;
        ++reachable_;
      }
}

void CoverageGrid::markSeen(const Box3& box, std::uint32_t robot, const std::function<bool(const Vec3&)>& contains,
                            const std::function<bool(const Vec3&)>& known) {
  if (box.empty() || dims_.minCoeff() <= 0) return;
  const std::uint64_t bit = std::uint64_t(1) << (robot % 64);
  Eigen::Vector3i lo, hi;
  for (int a = 0; a < 3; ++a) {
    lo[a] = std::max(0, int(std::floor((box.min[a] - origin_[a]) / cell_ - 0.5)));
    hi[a] = std::min(dims_[a] - 1, int(std::ceil((box.max[a] - origin_[a]) / cell_ - 0.5)));
  }
  for (int k = lo.z(); k <= hi.z(); ++k)
    for (int j = lo.y(); j <= hi.y(); ++j)
      for (int i = lo.x(); i <= hi.x(); ++i) {
        const std::size_t c = std::size_t(i) + std::size_t(dims_.x()) * (std::size_t(j) + std::size_t(dims_.y()) * std::size_t(k));
        if (!counted_[c] || (seen_[c] & bit)) continue;
        const Vec3 x = origin_ + (Vec3(i, j, k).array() + 0.5).matrix() * cell_;
        if (!contains(x)) continue;
        const int before = std::popcount(seen_[c]);
        seen_[c] |= bit;
        if (before == 0) ++known_, first_[c] = std::uint8_t(1 + robot % 64);
        else if (before == 1) ++repeated_;
        // Only a cell someone else explored can become re-explored; asking the library costs more
        // than the rest of the loop, so it is asked only then.
        if (explored_[c] && known && known(x)) continue;
        if (std::popcount(explored_[c]) == 1) ++reexplored_;
        explored_[c] |= bit;
      }
}

std::vector<std::uint8_t> CoverageGrid::floorPlan() const {
  std::vector<std::uint8_t> out(std::size_t(std::max(0, dims_.x())) * std::size_t(std::max(0, dims_.y())), 0);
  for (int j = 0; j < dims_.y(); ++j)
    for (int i = 0; i < dims_.x(); ++i) {
      std::uint8_t v = 0;
      for (int k = 0; k < dims_.z(); ++k) {
        const std::size_t c = std::size_t(i) + std::size_t(dims_.x()) * (std::size_t(j) + std::size_t(dims_.y()) * std::size_t(k));
        if (!counted_[c]) continue;
        if (first_[c]) {
          v = first_[c];
          break;
        }
        v = 255;
      }
      out[std::size_t(i) + std::size_t(dims_.x()) * std::size_t(j)] = v;
    }
  return out;
}

}  // namespace mmm::sim
