// mmm-star's safety over many random poses of one map (issue 3: at least 99.9% of the samples inside
// each polytope free, the rest within one voxel of free space): the test suite checks five poses a
// scene; this checks as many as asked, with any options, and says which poses fall short.
//
// Poses: uniform in the map's bounds (x, y) and the height range given, kept when the map is free
// 0.3 m around them along every axis and diagonal (the tests' rule: where a robot could stand).
// Each polytope is sampled uniformly (StarConvexPolytope::sampleInside, seeded by its index); a
// sample that is not free counts as "deep" when no free voxel lies within one voxel of it.
//
// Run: build/release/bench/star_safety MAP [--poses N] [--z LO,HI] [--samples N] [--seed N]
//        [--safety-rounds N] [--refine-depth N]
// Prints one line per polytope that falls short (more than 0.1% not free, or any deep sample) and
// the totals. Exit status 0.
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "freespace/cast_polytope.hpp"
#include "freespace/star_convex_polytope.hpp"
#include "map/map_io.hpp"

namespace {

using namespace mmm;
using map::Occupancy;

bool clearAround(const map::VoxelGrid& g, const Vec3& p, double r) {
  for (double dz : {-r, 0.0, r})
    for (double dy : {-r, 0.0, r})
      for (double dx : {-r, 0.0, r})
        if (g.state(p + Vec3(dx, dy, dz)) != Occupancy::free) return false;
  return true;
}

// No free voxel within one voxel (metric distance) of x: deeper than the bound allows.
bool deep(const map::VoxelGrid& g, const Vec3& x) {
  const auto i = g.indexOf(x);
  const double res = g.resolution();
  for (int dz = -2; dz <= 2; ++dz)
    for (int dy = -2; dy <= 2; ++dy)
      for (int dx = -2; dx <= 2; ++dx) {
        const map::Index3 j = i + map::Index3(dx, dy, dz);
        if (g.at(j) != Occupancy::free) continue;
        const Vec3 lo = g.origin() + j.cast<double>() * res, hi = lo + Vec3::Constant(res);
        if ((x.cwiseMax(lo).cwiseMin(hi) - x).norm() <= res) return false;
      }
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: star_safety MAP [--poses N] [--z LO,HI] [--samples N] [--seed N] [--safety-rounds N] [--refine-depth N]\n");
    return 2;
  }
  int poses = 100, samples = 100000, seed = 7;
  double zlo = 0.3, zhi = 1.5;
  freespace::StarOptions o;
  for (int a = 2; a + 1 < argc; a += 2) {
    const std::string k = argv[a], v = argv[a + 1];
    if (k == "--poses") poses = std::atoi(v.c_str());
    else if (k == "--samples") samples = std::atoi(v.c_str());
    else if (k == "--seed") seed = std::atoi(v.c_str());
    else if (k == "--safety-rounds") o.safety_rounds = std::atoi(v.c_str());
    else if (k == "--refine-depth") o.refine_depth = std::atoi(v.c_str());
    else if (k == "--z" && std::sscanf(v.c_str(), "%lf,%lf", &zlo, &zhi) == 2) {
    } else {
      std::fprintf(stderr, "star_safety: unknown option %s\n", k.c_str());
      return 2;
    }
  }
  const auto grid = map::loadMap(argv[1]);
  const Box3 b = grid.bounds();
  std::mt19937_64 rng{std::uint64_t(seed)};
  std::uniform_real_distribution<double> ux(b.min.x(), b.max.x()), uy(b.min.y(), b.max.y()), uz(zlo, zhi);
  std::size_t kept = 0, not_free = 0, deep_samples = 0, short_polytopes = 0, deep_polytopes = 0;
  for (int tries = 0; kept < std::size_t(poses) && tries < 1000 * poses; ++tries) {
    const Vec3 p(ux(rng), uy(rng), uz(rng));
    if (!clearAround(grid, p, 0.3)) continue;
    const auto rec = freespace::castPolytope(grid, argv[1], p, 0, o, {0, std::uint32_t(kept), 0});
    const auto poly = freespace::buildPolytope(rec);
    std::mt19937_64 srng(99 + kept);
    std::size_t bad = 0, d = 0;
    for (const auto& x : poly.sampleInside(srng, std::size_t(samples))) {
      if (grid.state(x) == Occupancy::free) continue;
      ++bad;
      d += deep(grid, x);
    }
    const bool falls_short = double(bad) > 1e-3 * samples || d > 0;
    if (falls_short)
      std::printf("pose %zu (%.3f, %.3f, %.3f): %zu not free, %zu deeper than a voxel, of %d\n", kept, p.x(), p.y(), p.z(), bad, d,
                  samples);
    not_free += bad, deep_samples += d;
    short_polytopes += double(bad) > 1e-3 * samples;
    deep_polytopes += d > 0;
    ++kept;
  }
  std::printf("%zu polytopes, %d samples each: %zu not free (%.4f%%), %zu deeper than a voxel; %zu polytopes above 0.1%% not free, %zu with a deep sample\n",
              kept, samples, not_free, 100.0 * double(not_free) / (double(kept) * samples), deep_samples, short_polytopes,
              deep_polytopes);
  return 0;
}
