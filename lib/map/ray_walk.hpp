#pragma once
// The voxel walk of VoxelGrid::castRay split in two, so that the one-ray walk and the walk of
// several rays in vector lanes (cast_rays.cpp) start from the same numbers and a lane that is left
// over finishes with the same arithmetic: the same hits bit for bit. Internal to the map layer.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>

#include "map/voxel_grid.hpp"

namespace mmm::map::detail {

// A ray between two voxel boundaries: the distances to the next boundary per axis, their
// increments, the signed steps, the voxel's index and its linear index.
struct RayWalk {
  double t[3];
  double dt[3];
  int step[3];
  int idx[3];
  std::ptrdiff_t lin;
  std::ptrdiff_t stride[3];  // step[a] times the linear index's stride along axis a
};

// Sets up the walk of the unit `dir` from `from`. False, with `hit` filled (the first voxel is not
// free: distance 0, one step), when there is nothing to walk.
inline bool startWalk(const VoxelGrid& g, const Vec3& from, const Vec3& dir, RayWalk& w, RayHit& hit) {
  const Index3 idx = g.indexOf(from);
  const Occupancy s = g.at(idx);
  hit.steps = 1;
  if (s != Occupancy::free) {
    hit.stop = s;
    hit.distance = 0.0;
    return false;
  }
  constexpr double inf = std::numeric_limits<double>::infinity();
  const Vec3& o = g.origin();
  const double r = g.resolution();
  for (int a = 0; a < 3; ++a) {
    const double d = dir[a];
    w.idx[a] = idx[a];
    if (d > 0) {
      w.step[a] = 1;
      w.t[a] = (o[a] + (idx[a] + 1) * r - from[a]) / d;
      w.dt[a] = r / d;
    } else if (d < 0) {
      w.step[a] = -1;
      w.t[a] = (o[a] + idx[a] * r - from[a]) / d;
      w.dt[a] = -r / d;
    } else {
      w.step[a] = 0;
      w.t[a] = inf;
      w.dt[a] = inf;
    }
  }
  // A step along x moves the linear index by 1, along y by dims.x, along z by dims.x*dims.y.
  w.stride[0] = w.step[0];
  w.stride[1] = w.step[1] * std::ptrdiff_t(g.dims().x());
  w.stride[2] = w.step[2] * std::ptrdiff_t(g.dims().x()) * g.dims().y();
  w.lin = std::ptrdiff_t(g.linear(idx));
  return true;
}

// The length a walk runs for a requested max_length: NaN is taken as 0 (no boundary is ever at or
// past NaN, so a ray along no axis would walk forever). Both walks, one ray and lanes, take it so.
inline double walkLength(double max_length) { return std::isnan(max_length) ? 0.0 : max_length; }

// Walks on until the ray leaves free space or runs `max_length`; `hit.steps` counts on from what
// it holds.
inline void finishWalk(const VoxelGrid& g, RayWalk& w, double max_length, RayHit& hit) {
  max_length = walkLength(max_length);
  const std::uint8_t* cells = g.cells().data();
  // Which axis comes next is close to random, so the step is chosen without branches: a
  // mispredicted branch per voxel cost more than the rest of the step. The choice is the nearest
  // boundary, ties to the higher axis (t is their minimum either way).
  double tx = w.t[0], ty = w.t[1], tz = w.t[2];
  int ix = w.idx[0], iy = w.idx[1], iz = w.idx[2];
  std::ptrdiff_t lin = w.lin;
  const unsigned nx = unsigned(g.dims().x()), ny = unsigned(g.dims().y()), nz = unsigned(g.dims().z());
  std::uint32_t steps = hit.steps;
  for (;;) {
    const bool x_first = tx < ty, cx = x_first && tx < tz, cy = !x_first && ty < tz, cz = !cx && !cy;
    const double t = std::min(tx, std::min(ty, tz));
    if (t >= max_length) {
      hit.stop = Occupancy::free;
      hit.distance = max_length;
      break;
    }
    tx += cx ? w.dt[0] : 0.0;
    ty += cy ? w.dt[1] : 0.0;
    tz += cz ? w.dt[2] : 0.0;
    ix += cx ? w.step[0] : 0;
    iy += cy ? w.step[1] : 0;
    iz += cz ? w.step[2] : 0;
    lin += cx ? w.stride[0] : cy ? w.stride[1] : w.stride[2];
    ++steps;
    if ((unsigned(ix) >= nx) | (unsigned(iy) >= ny) | (unsigned(iz) >= nz)) {
      hit.stop = Occupancy::unknown;
      hit.distance = t;
      break;
    }
    const Occupancy c = Occupancy(cells[lin]);
    if (c != Occupancy::free) {
      hit.stop = c;
      hit.distance = t;
      break;
    }
  }
  hit.steps = steps;
}

}  // namespace mmm::map::detail
