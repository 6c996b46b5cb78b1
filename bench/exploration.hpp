#pragma once
// The explorer the library and SFI benchmarks share: a greedy robot in a generated world. Each next
// pose is the point of the current polytope, 2 to 4 m away at the same height and clear by 0.3 m, that
// is farthest from every pose so far, so that the library spreads over the building. For its first
// `eastward_steps` poses it heads +x instead (so that a second robot leaves the start the other way).
#include <algorithm>
#include <cstdint>
#include <random>
#include <vector>

#include "freespace/cast_polytope.hpp"
#include "freespace/star_convex_polytope.hpp"
#include "world/world.hpp"

namespace mmm::bench {

inline std::vector<freespace::StarConvexPolytope> greedyExploration(const world::World& w, std::uint32_t robot, std::size_t n,
                                                                    std::uint64_t seed, std::size_t eastward_steps = 0,
                                                                    const freespace::StarOptions& sensing = {}) {
  std::mt19937_64 rng(seed);
  Vec3 pose = w.start;
  std::vector<Vec3> visited;
  std::vector<freespace::StarConvexPolytope> out;
  for (std::size_t k = 0; k < n; ++k) {
    freespace::StarConvexPolytope p;
    freespace::castPolytope(w.grid, "world", pose, 0.0, sensing, {robot, std::uint32_t(k), double(k)}, nullptr, &p);
    visited.push_back(pose);
    Vec3 best = pose;
    double best_d = -1;
    for (const auto& x : p.sampleInside(rng, 300)) {
      const double d = (x - pose).norm();
      if (d < 2 || d > 4 || std::abs(x.z() - pose.z()) > 0.05) continue;
      bool clear = true;
      for (double dx : {-0.3, 0.3})
        for (double dy : {-0.3, 0.3}) clear = clear && w.grid.state(x + Vec3(dx, dy, 0)) == map::Occupancy::free;
      if (!clear) continue;
      double score = 1e9;
      for (const auto& v : visited) score = std::min(score, (v - x).squaredNorm());
      if (k < eastward_steps) score = (x - w.start).squaredNorm() + (x.x() > w.start.x() ? 0 : -1e6);
      if (score > best_d) best_d = score, best = x;
    }
    pose = Vec3(best.x(), best.y(), w.start.z());
    out.push_back(std::move(p));
  }
  return out;
}

}  // namespace mmm::bench
