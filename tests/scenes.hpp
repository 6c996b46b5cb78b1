#pragma once
// The scenes the geometry tests share: seeded worlds and every map in ../shared/data (those
// present), each with random free poses (at least 0.3 m from anything not free).
#include <random>
#include <string>
#include <tuple>
#include <vector>

#include "freespace/cast_polytope.hpp"
#include "freespace/star_convex_polytope.hpp"
#include "map/map_io.hpp"
#include "map/voxel_grid.hpp"
#include "safety_check.hpp"
#include "support.hpp"
#include "world/world.hpp"

namespace mmm::test {

using map::Occupancy;
using map::VoxelGrid;

struct Scene {
  std::string name;
  VoxelGrid grid;
  std::vector<Vec3> poses;
  bool open = false;  // few obstacles: the coverage target applies
};

inline std::vector<Vec3> randomPoses(const VoxelGrid& g, std::uint64_t seed, int n, double zlo, double zhi) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  const Box3 b = g.bounds();
  std::vector<Vec3> out;
  for (int tries = 0; tries < 100000 && int(out.size()) < n; ++tries) {
    const Vec3 p(b.min.x() + 0.5 + u(rng) * (b.size().x() - 1), b.min.y() + 0.5 + u(rng) * (b.size().y() - 1),
                 zlo + u(rng) * (zhi - zlo));
    if (clearAround(g, p, 0.3)) out.push_back(p);
  }
  return out;
}

inline const std::vector<Scene>& scenes() {
  static std::vector<Scene> all = [] {
    std::vector<Scene> s;
    for (std::uint64_t seed : {1, 2}) {
      world::WorldSpec w;
      w.size = Vec3(40, 30, 3);
      w.obstacles = 35;
      w.seed = seed;
      Scene sc{"world-" + std::to_string(seed), world::generateWorld(w).grid, {}, false};
      sc.poses = randomPoses(sc.grid, seed, 5, 1.0, 1.0);
      s.push_back(std::move(sc));
    }
    {
      world::WorldSpec w;
      w.size = Vec3(40, 30, 3);
      w.obstacles = 6;
      Scene sc{"open-world", world::generateWorld(w).grid, {}, true};
      sc.poses = randomPoses(sc.grid, 7, 5, 1.0, 1.0);
      s.push_back(std::move(sc));
    }
    const std::vector<std::tuple<std::string, double, double>> data = {
        {"fr_078_tidyup.bt", 0.2, 1.6}, {"office_surface.pcd", 0.5, 1.5}, {"pillar.pcd", 0.5, 2.0},
        {"room_scan1.pcd", -0.5, 0.5}, {"room_scan2.pcd", -0.5, 0.5}};
    for (const auto& [f, zlo, zhi] : data) {
      if (!fs::exists(dataDir() / f)) continue;
      Scene sc{f, map::loadMap((dataDir() / f).string()), {}, false};
      sc.poses = randomPoses(sc.grid, 3, 5, zlo, zhi);
      s.push_back(std::move(sc));
    }
    return s;
  }();
  return all;
}

// The sensing the library tests use: 8 m range, 48 x 5 rays a ring.
inline freespace::StarOptions testOptions() {
  freespace::StarOptions o;
  o.range = 8;
  o.rays_h = 48;
  o.rays_v = 5;
  return o;
}

// A trajectory: start at a free pose, then each next pose a random point of the current
// polytope 1.5 to 4 m away at about the same height, clear of obstacles.
inline std::vector<formats::PolytopeRecord> trajectory(const Scene& sc, std::uint64_t seed, int steps, std::uint32_t robot) {
  std::mt19937_64 rng(seed);
  const auto starts = randomPoses(sc.grid, seed * 7919 + 1, 1, sc.poses.front().z(), sc.poses.front().z());
  Vec3 pose = starts.empty() ? sc.poses.front() : starts.front();
  std::vector<formats::PolytopeRecord> out;
  for (int k = 0; k < steps; ++k) {
    freespace::StarConvexPolytope p;
    out.push_back(freespace::castPolytope(sc.grid, sc.name, pose, 0.1 * k, testOptions(), {robot, std::uint32_t(k), double(k)},
                                          nullptr, &p));
    bool moved = false;
    for (const auto& x : p.sampleInside(rng, 400)) {
      const double d = (x - pose).norm();
      if (d > 1.5 && d < 4 && std::abs(x.z() - pose.z()) < 0.3 && clearAround(sc.grid, x, 0.3)) {
        pose = x;
        moved = true;
        break;
      }
    }
    if (!moved) break;
  }
  return out;
}

}  // namespace mmm::test
