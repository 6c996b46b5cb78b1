#pragma once
// Issue 3's safety rule, as the tests and bench/star_safety both apply it: where a robot could stand
// (clear of anything not free), and whether a sample that is not free lies within one voxel (metric
// distance) of free space, the surface a facet crossed when it clipped a corner. Header only, no
// GoogleTest: bench/star_safety includes it too.
#include <cstddef>
#include <vector>

#include "core/geometry.hpp"
#include "map/voxel_grid.hpp"

namespace mmm::test {

// True when the map is free at p and at the 26 points r away along every axis and diagonal.
inline bool clearAround(const map::VoxelGrid& g, const Vec3& p, double r) {
  for (double dz : {-r, 0.0, r})
    for (double dy : {-r, 0.0, r})
      for (double dx : {-r, 0.0, r})
        if (g.state(p + Vec3(dx, dy, dz)) != map::Occupancy::free) return false;
  return true;
}

// True when some free voxel lies within one voxel (metric distance) of x.
inline bool withinOneVoxelOfFree(const map::VoxelGrid& g, const Vec3& x) {
  const auto i = g.indexOf(x);
  const double res = g.resolution();
  for (int dz = -2; dz <= 2; ++dz)
    for (int dy = -2; dy <= 2; ++dy)
      for (int dx = -2; dx <= 2; ++dx) {
        const map::Index3 j = i + map::Index3(dx, dy, dz);
        if (g.at(j) != map::Occupancy::free) continue;
        const Vec3 lo = g.origin() + j.cast<double>() * res, hi = lo + Vec3::Constant(res);
        if ((x.cwiseMax(lo).cwiseMin(hi) - x).norm() <= res) return true;
      }
  return false;
}

// Of `samples` (points inside a polytope), how many are not free in the map, and how many of those
// lie deeper than withinOneVoxelOfFree allows.
struct SampleSafety {
  std::size_t not_free = 0, deep = 0;
};
inline SampleSafety sampleSafety(const map::VoxelGrid& g, const std::vector<Vec3>& samples) {
  SampleSafety s;
  for (const auto& x : samples) {
    if (g.state(x) == map::Occupancy::free) continue;
    ++s.not_free;
    s.deep += !withinOneVoxelOfFree(g, x);
  }
  return s;
}

}  // namespace mmm::test
