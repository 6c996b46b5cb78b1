#pragma once
// The free voxels 6-connected to a seed voxel: what a ground robot can reach in a map (the world
// generator seals every other pocket; the simulator's coverage counts only these).
#include <cstdint>
#include <vector>

#include "map/voxel_grid.hpp"

namespace mmm::map {

// Input: grid `g` (dims nx x ny x nz), seed voxel `seed`. Output: a mask of g.voxelCount() bytes in
// g.linear() order, 1 for each free voxel 6-connected to `seed` through free voxels, 0 elsewhere
// (all 0 when the seed is outside the grid or not free); `count`, when given, receives the number of
// ones. A scanline fill: whole runs along x at a time, so each voxel is read a few times, not six.
std::vector<std::uint8_t> floodFree(const VoxelGrid& g, const Index3& seed, std::size_t* count = nullptr);

}  // namespace mmm::map
