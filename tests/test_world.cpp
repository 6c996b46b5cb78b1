// mmm-world's generator: deterministic, seed-dependent, start area clear, and all free space
// connected, checked on the written .bt through OctoMap's own reader.
#include <gtest/gtest.h>
#include <octomap/OcTree.h>

#include <sstream>

#include "core/error.hpp"
#include "map/map_io.hpp"
#include "world/world.hpp"

namespace mmm {
namespace {

using map::Occupancy;

world::WorldSpec smallSpec(std::uint64_t seed) {
  world::WorldSpec s;
  s.size = Vec3(24, 18, 3);
  s.obstacles = 25;
  s.seed = seed;
  return s;
}

TEST(World, SameSeedSameBytesOtherSeedOtherWorld) {
  const Bytes a = map::writeOctomapBinary(world::generateWorld(smallSpec(1)).grid);
  const Bytes b = map::writeOctomapBinary(world::generateWorld(smallSpec(1)).grid);
  const Bytes c = map::writeOctomapBinary(world::generateWorld(smallSpec(2)).grid);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
}

TEST(World, ObstaclesArePlacedAndTheStartIsClear) {
  const auto s = smallSpec(3);
  const auto w = world::generateWorld(s);
  EXPECT_EQ(w.pillars + w.boxes + w.skipped, s.obstacles);
  EXPECT_GT(w.pillars, 0);
  EXPECT_GT(w.boxes, 0);
  EXPECT_EQ(w.grid.state(w.start), Occupancy::free);
  // Every voxel between floor and ceiling within the clear radius is free.
  const double r = s.start_clear;
  for (double z = 0.15; z < s.size.z() - 0.15; z += 0.1)
    for (double y = -r; y <= r; y += 0.05)
      for (double x = -r; x <= r; x += 0.05) {
        if (x * x + y * y < r * r) {
          ASSERT_EQ(w.grid.state(Vec3(w.start.x() + x, w.start.y() + y, z)), Occupancy::free);
        }
      }
}

TEST(World, AllFreeSpaceIsReachableFromTheStart) {
  for (std::uint64_t seed : {1, 2, 3, 4, 5}) {
    auto s = smallSpec(seed);
    s.obstacles = 60;  // dense enough to seal pockets
    const auto w = world::generateWorld(s);
    const Bytes bt = map::writeOctomapBinary(w.grid);
    // Independent check on the file: OctoMap's reader, our own flood fill over its keys.
    std::istringstream in(std::string(bt.begin(), bt.end()));
    octomap::OcTree t(0.1);
    ASSERT_TRUE(t.readBinary(in));
    const octomap::OcTreeKey start = t.coordToKey(w.start.x(), w.start.y(), w.start.z());
    auto isFree = [&](const octomap::OcTreeKey& k) {
      const auto* n = t.search(k);
      return n && !t.isNodeOccupied(n);
    };
    ASSERT_TRUE(isFree(start));
    octomap::KeySet seen;
    seen.insert(start);
    std::vector<octomap::OcTreeKey> stack{start};
    while (!stack.empty()) {
      const auto k = stack.back();
      stack.pop_back();
      for (int a = 0; a < 3; ++a)
        for (int d : {-1, 1}) {
          octomap::OcTreeKey q = k;
          q[a] = octomap::key_type(int(q[a]) + d);
          if (!seen.count(q) && isFree(q)) {
            seen.insert(q);
            stack.push_back(q);
          }
        }
    }
    std::size_t free_voxels = 0;
    for (auto it = t.begin_leafs(); it != t.end_leafs(); ++it)
      if (!t.isNodeOccupied(*it)) free_voxels += std::size_t(std::pow(std::lround(it.getSize() / 0.1), 3));
    EXPECT_EQ(seen.size(), free_voxels) << "seed " << seed;
    EXPECT_EQ(free_voxels, w.grid.count(Occupancy::free));
  }
}

TEST(World, PresetsHaveThePapersAreas) {
  EXPECT_DOUBLE_EQ(world::presetSpec("small").size.head<2>().prod(), 2500);
  EXPECT_DOUBLE_EQ(world::presetSpec("medium").size.head<2>().prod(), 5500);
  EXPECT_DOUBLE_EQ(world::presetSpec("large").size.head<2>().prod(), 10000);
  EXPECT_THROW(world::presetSpec("huge"), UsageError);
}

TEST(World, BadSpecsAreUsageErrors) {
  auto s = smallSpec(1);
  s.resolution = 0;
  EXPECT_THROW(world::generateWorld(s), UsageError);
  s = smallSpec(1);
  s.size = Vec3(1e6, 10, 3);
  EXPECT_THROW(world::generateWorld(s), UsageError);
  s = smallSpec(1);
  s.start_x = 100;
  EXPECT_THROW(world::generateWorld(s), UsageError);
}

}  // namespace
}  // namespace mmm
