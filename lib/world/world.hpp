#pragma once
// Seeded random worlds like the paper's (section V-A): a building of floor, ceiling and outer
// walls with boxes and pillars of varied sizes, a clear start area, and all free space reachable
// from the start. The same spec gives the same world, voxel for voxel.
#include <cstdint>
#include <string>

#include "core/geometry.hpp"
#include "map/voxel_grid.hpp"

namespace mmm::world {

struct WorldSpec {
  Vec3 size{100.0, 100.0, 3.0};  // metres; the world spans [0, size]
  int obstacles = 120;
  std::uint64_t seed = 1;
  double resolution = 0.1;
  double start_x = -1, start_y = -1;  // start position on the floor plan; negative: the centre
  double start_clear = 3.0;           // no obstacle within this radius of the start
};

// The paper's three building sizes (2,500, 5,500 and 10,000 m^2) with obstacle counts scaled to
// the 120 per 10,000 m^2 of its planning benchmark. Throws UsageError for an unknown name.
WorldSpec presetSpec(const std::string& name);

struct World {
  map::VoxelGrid grid;
  Vec3 start = Vec3::Zero();      // a free point at robot height in the clear area
  int pillars = 0, boxes = 0;     // obstacles placed
  int skipped = 0;                // obstacles that found no place outside the start area
  std::size_t filled_pockets = 0; // free voxels unreachable from the start, made solid
};

// Throws UsageError when the spec cannot make a world (too small, bad resolution).
World generateWorld(const WorldSpec& spec);

// Free voxels 6-connected to `start` (for checks); counts every free voxel reached.
std::size_t reachableFreeVoxels(const map::VoxelGrid& grid, const Vec3& start);

}  // namespace mmm::world
