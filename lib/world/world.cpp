#include "world/world.hpp"

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "core/error.hpp"
#include "map/flood_free.hpp"

namespace mmm::world {
namespace {

using map::Index3;
using map::Occupancy;
using map::VoxelGrid;

// Uniform doubles from the 64-bit Mersenne twister by our own mapping: std::uniform_real_distribution
// is not specified bit for bit, and worlds must be the same bytes everywhere.
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : e_(seed) {}
  double uniform(double lo, double hi) { return lo + (hi - lo) * double(e_() >> 11) * 0x1.0p-53; }

 private:
  std::mt19937_64 e_;
};

}  // namespace

WorldSpec presetSpec(const std::string& name) {
  WorldSpec s;
  if (name == "small") {
    s.size = Vec3(50, 50, 3);
    s.obstacles = 30;
  } else if (name == "medium") {
    s.size = Vec3(100, 55, 3);
    s.obstacles = 66;
  } else if (name == "large") {
    s.size = Vec3(100, 100, 3);
    s.obstacles = 120;
  } else {
    throw UsageError("--preset: unknown preset '" + name + "' (small, medium, large)");
  }
  return s;
}

World generateWorld(const WorldSpec& spec) {
  const double res = spec.resolution;
  if (!(res >= 0.01 && res <= 1.0)) throw UsageError("--resolution must be between 0.01 and 1 m");
  for (int a = 0; a < 3; ++a)
    if (!(spec.size[a] >= 10 * res && spec.size[a] <= 2000)) {
      char low[32];
      std::snprintf(low, sizeof low, "%g", 10 * res);
      throw UsageError(std::string("--size: each side must be between ") + low + " m (10 voxels) and 2000 m");
    }
  if (spec.size.z() < 4 * res + 0.5) throw UsageError("--size: the height leaves no room between floor and ceiling");
  if (spec.obstacles < 0 || spec.obstacles > 100000) throw UsageError("--obstacles must be between 0 and 100000");
  const Index3 dims((spec.size / res).array().round().cast<int>());
  if (double(dims.x()) * dims.y() * dims.z() > double(std::size_t(1) << 31))
    throw UsageError("the world needs more than 2^31 voxels: use a coarser --resolution");

  World w;
  w.grid = VoxelGrid(Vec3::Zero(), res, dims, Occupancy::free);
  VoxelGrid& g = w.grid;
  auto fillBox = [&](Index3 lo, Index3 hi) {  // inclusive, clamped
    lo = lo.cwiseMax(Index3::Zero());
    hi = hi.cwiseMin(dims - Index3::Ones());
    for (int z = lo.z(); z <= hi.z(); ++z)
      for (int y = lo.y(); y <= hi.y(); ++y)
        for (int x = lo.x(); x <= hi.x(); ++x) g.set(Index3(x, y, z), Occupancy::occupied);
  };
  const Index3 last = dims - Index3::Ones();
  fillBox(Index3(0, 0, 0), Index3(last.x(), last.y(), 0));                // floor
  fillBox(Index3(0, 0, last.z()), Index3(last.x(), last.y(), last.z()));  // ceiling
  fillBox(Index3(0, 0, 0), Index3(0, last.y(), last.z()));                // outer walls
  fillBox(Index3(last.x(), 0, 0), Index3(last.x(), last.y(), last.z()));
  fillBox(Index3(0, 0, 0), Index3(last.x(), 0, last.z()));
  fillBox(Index3(0, last.y(), 0), Index3(last.x(), last.y(), last.z()));

  const double sx = spec.start_x < 0 ? spec.size.x() / 2 : spec.start_x;
  const double sy = spec.start_y < 0 ? spec.size.y() / 2 : spec.start_y;
  if (sx < 2 * res || sy < 2 * res || sx > spec.size.x() - 2 * res || sy > spec.size.y() - 2 * res)
    throw UsageError("--start lies outside the world");
  w.start = Vec3(sx, sy, std::min(1.0, spec.size.z() / 2));

  Rng rng(spec.seed);
  const double margin = 1.0;  // keep obstacles off the outer walls so corridors stay open
  for (int o = 0; o < spec.obstacles; ++o) {
    const bool pillar = rng.uniform(0, 1) < 0.5;
    const bool round = pillar && rng.uniform(0, 1) < 0.5;
    const double hx = pillar ? rng.uniform(0.2, 0.6) : rng.uniform(0.5, 2.5);
    const double hy = pillar ? hx : rng.uniform(0.5, 2.5);
    bool placed = false;
    double cx = 0, cy = 0;
    for (int attempt = 0; attempt < 100 && !placed; ++attempt) {
      cx = rng.uniform(margin + hx, spec.size.x() - margin - hx);
      cy = rng.uniform(margin + hy, spec.size.y() - margin - hy);
      // Distance from the start to the footprint (box, or disc for round pillars).
      const double dx = std::max(0.0, std::abs(sx - cx) - hx), dy = std::max(0.0, std::abs(sy - cy) - hy);
      const double d = round ? std::max(0.0, std::hypot(sx - cx, sy - cy) - hx) : std::hypot(dx, dy);
      placed = d > spec.start_clear && cx - hx > margin && cy - hy > margin;
    }
    if (!placed) {
      ++w.skipped;
      continue;
    }
    (pillar ? w.pillars : w.boxes)++;
    const Index3 lo(int(std::floor((cx - hx) / res)), int(std::floor((cy - hy) / res)), 0);
    const Index3 hi(int(std::floor((cx + hx) / res)), int(std::floor((cy + hy) / res)), last.z());
    if (!round) {
      fillBox(lo, hi);
      continue;
    }
    for (int y = std::max(0, lo.y()); y <= std::min(last.y(), hi.y()); ++y)
      for (int x = std::max(0, lo.x()); x <= std::min(last.x(), hi.x()); ++x)
        if (std::hypot((x + 0.5) * res - cx, (y + 0.5) * res - cy) <= hx)
          for (int z = 0; z <= last.z(); ++z) g.set(Index3(x, y, z), Occupancy::occupied);
  }

  // All free space reachable from the start: pockets sealed off by obstacles become solid.
  const std::vector<std::uint8_t> seen = map::floodFree(g, g.indexOf(w.start));
  for (std::size_t i = 0; i < g.voxelCount(); ++i)
    if (g.cells()[i] == std::uint8_t(Occupancy::free) && !seen[i]) {
      g.cells()[i] = std::uint8_t(Occupancy::occupied);
      ++w.filled_pockets;
    }
  return w;
}

std::size_t reachableFreeVoxels(const map::VoxelGrid& grid, const Vec3& start) {
  std::size_t n = 0;
  map::floodFree(grid, grid.indexOf(start), &n);
  return n;
}

}  // namespace mmm::world
