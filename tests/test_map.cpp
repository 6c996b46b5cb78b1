// Map layer: ray casting against brute-force sampling, inflation against brute force, OctoMap and
// PCL inputs against those libraries' own readers, and our .bt/.pcd/.ply writers read back by them.
#include <gtest/gtest.h>
#include <octomap/OcTree.h>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>
#include <pcl/point_types.h>

#include <algorithm>
#include <cstring>
#include <limits>
#include <random>
#include <set>
#include <sstream>

#include "core/error.hpp"
#include "core/file_io.hpp"
#include "map/cast_rays.hpp"
#include "map/detail.hpp"
#include "map/flood_free.hpp"
#include "map/map_io.hpp"
#include "support.hpp"
#include "world/world.hpp"

namespace mmm {
namespace {

using map::Index3;
using map::Occupancy;
using map::VoxelGrid;

VoxelGrid randomGrid(std::uint64_t seed, const Index3& dims, double p_occ, double p_unknown, double res = 0.1) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  VoxelGrid g(Vec3(-1.0, 2.0, -0.5), res, dims, Occupancy::free);
  for (auto& c : g.cells()) {
    const double x = u(rng);
    c = std::uint8_t(x < p_occ ? Occupancy::occupied : x < p_occ + p_unknown ? Occupancy::unknown : Occupancy::free);
  }
  return g;
}

Occupancy treeState(const octomap::OcTree& t, const Vec3& p) {
  const octomap::OcTreeNode* n = t.search(p.x(), p.y(), p.z());
  if (!n) return Occupancy::unknown;
  return t.isNodeOccupied(n) ? Occupancy::occupied : Occupancy::free;
}

std::unique_ptr<octomap::OcTree> readBt(ByteSpan b) {
  std::string s(reinterpret_cast<const char*>(b.data()), b.size());
  std::istringstream in(s);
  auto t = std::make_unique<octomap::OcTree>(0.1);
  EXPECT_TRUE(t->readBinary(in));
  return t;
}

// A small seeded world (start area 1 m) for round trips through the writers.
world::World tinyWorld(double x, double y, int obstacles) {
  world::WorldSpec s;
  s.size = Vec3(x, y, 2);
  s.obstacles = obstacles;
  s.start_clear = 1.0;
  return world::generateWorld(s);
}

TEST(RayCast, AgreesWithBruteForceSampling) {
  const VoxelGrid g = randomGrid(7, Index3(30, 25, 12), 0.02, 0.01);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0, 1);
  const Box3 b = g.bounds();
  int checked = 0;
  for (int i = 0; i < 300; ++i) {
    Vec3 from;
    for (int a = 0; a < 3; ++a) from[a] = b.min[a] + (0.1 + 0.8 * u(rng)) * (b.max[a] - b.min[a]);
    if (g.state(from) != Occupancy::free) continue;
    Vec3 dir(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5);
    dir.normalize();
    const double len = 0.2 + 3.0 * u(rng);
    const auto hit = g.castRay(from, dir, len);
    // Brute force: nothing but free space before the reported distance...
    const double step = g.resolution() / 400;
    for (double t = 0; t < hit.distance - 1e-6; t += step)
      ASSERT_EQ(g.state(from + t * dir), Occupancy::free) << "ray " << i << " passes a non-free voxel at " << t;
    if (hit.stop == Occupancy::free) {
      EXPECT_DOUBLE_EQ(hit.distance, len);
    } else {
      // ...and just past it, the state the ray reports.
      EXPECT_EQ(g.state(from + (hit.distance + 1e-7) * dir), hit.stop) << "ray " << i;
      EXPECT_LE(hit.distance, len);
    }
    ++checked;
  }
  EXPECT_GT(checked, 250);
}

TEST(RayCast, LeavingTheGridIsUnknownAndStartingInAnObstacleStopsAtOnce) {
  VoxelGrid g(Vec3::Zero(), 0.5, Index3(4, 4, 4), Occupancy::free);
  g.set(Index3(3, 2, 2), Occupancy::occupied);  // x in [1.5, 2.0)
  auto h = g.castRay(Vec3(1.1, 1.1, 1.1), Vec3::UnitX(), 10.0);
  EXPECT_EQ(h.stop, Occupancy::occupied);
  EXPECT_NEAR(h.distance, 0.4, 1e-12);
  h = g.castRay(Vec3(1.1, 1.1, 1.1), Vec3::UnitZ(), 10.0);
  EXPECT_EQ(h.stop, Occupancy::unknown);
  EXPECT_NEAR(h.distance, 0.9, 1e-12);
  h = g.castRay(Vec3(1.1, 1.1, 1.1), Vec3::UnitZ(), 0.5);
  EXPECT_EQ(h.stop, Occupancy::free);
  EXPECT_DOUBLE_EQ(h.distance, 0.5);
  h = g.castRay(Vec3(1.75, 1.25, 1.25), Vec3::UnitY(), 1.0);
  EXPECT_EQ(h.stop, Occupancy::occupied);
  EXPECT_DOUBLE_EQ(h.distance, 0.0);
  h = g.castRay(Vec3(-1, 1, 1), Vec3::UnitX(), 5.0);
  EXPECT_EQ(h.stop, Occupancy::unknown);
  EXPECT_DOUBLE_EQ(h.distance, 0.0);
}

// Bitwise, for the distances: castRays promises castRay's hits bit for bit.
bool sameHit(const map::RayHit& a, const map::RayHit& b) {
  return a.stop == b.stop && a.steps == b.steps && std::memcmp(&a.distance, &b.distance, sizeof(double)) == 0;
}

TEST(RayCast, RaysInLanesGiveTheOneRayHitsBitForBit) {
  std::vector<map::RayLanes> kinds;
  for (auto k : {map::RayLanes::avx2})
    if (map::rayLanesSupported(k)) kinds.push_back(k);
  if (kinds.empty()) GTEST_SKIP() << "this CPU has no AVX2: castRays is castRay one by one here";
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0, 1);
  std::size_t compared = 0, walked = 0;
  for (int trial = 0; trial < 12; ++trial) {
    // Small grids, so that rays leave them and reach the last cells (where the lanes read alone).
    const Index3 dims(3 + int(u(rng) * 30), 3 + int(u(rng) * 20), 2 + int(u(rng) * 10));
    const VoxelGrid g = randomGrid(100 + trial, dims, 0.02 * (trial % 4), 0.01 * (trial % 3));
    const Box3 b = g.bounds();
    std::vector<map::RayQuery> q;
    for (int i = 0; i < 4000; ++i) {
      map::RayQuery r;
      for (int a = 0; a < 3; ++a) r.from[a] = b.min[a] + (-0.05 + 1.1 * u(rng)) * (b.max[a] - b.min[a]);
      const int kind = i % 10;
      // Starts on voxel boundaries (distances of -0 and ties between axes), rays along the axes and
      // in the axis planes (infinite distances), zero and long lengths.
      if (kind == 1)
        for (int a = 0; a < 3; ++a) r.from[a] = g.origin()[a] + g.resolution() * std::floor(u(rng) * dims[a]);
      r.dir = Vec3(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5);
      if (kind == 2) r.dir = Vec3::Zero(), r.dir[i % 3] = u(rng) < 0.5 ? -1 : 1;
      if (kind == 3) r.dir[i % 3] = 0;
      if (kind == 4) r.dir = Vec3(1, 1, 1);
      r.dir.normalize();
      r.max_length = kind == 5 ? 0.0 : kind == 6 ? 100.0 : 4.0 * u(rng);
      if (i % 20 == 7) r.max_length = std::numeric_limits<double>::quiet_NaN();  // taken as 0
      if (i % 40 == 7) r.dir = Vec3::Zero();  // and a ray along no axis, which would walk forever
      q.push_back(r);
    }
    std::vector<map::RayHit> lanes, one;
    map::castRaysOneByOne(g, q, one);
    for (auto k : kinds) {
      map::castRays(g, q, lanes, k);
      ASSERT_EQ(lanes.size(), q.size());
      for (std::size_t i = 0; i < q.size(); ++i)
        ASSERT_TRUE(sameHit(lanes[i], one[i]))
            << "lanes " << int(k) << ", trial " << trial << " ray " << i << ": " << int(lanes[i].stop) << " at "
            << lanes[i].distance << " after " << lanes[i].steps << " steps, against " << int(one[i].stop) << " at "
            << one[i].distance << " after " << one[i].steps;
      // Fewer rays than lanes, and a few more: the lanes' start and the walk alone at the end.
      for (std::size_t n : {1u, 2u, 3u, 5u, 9u, 17u}) {
        const std::span<const map::RayQuery> part(q.data() + 7, n);
        std::vector<map::RayHit> want;
        map::castRays(g, part, lanes, k);
        map::castRaysOneByOne(g, part, want);
        for (std::size_t i = 0; i < n; ++i) ASSERT_TRUE(sameHit(lanes[i], want[i])) << n << " rays, ray " << i;
      }
    }
    for (std::size_t i = 0; i < q.size(); ++i)
      if (std::isnan(q[i].max_length) && one[i].stop == Occupancy::free) {
        EXPECT_EQ(one[i].distance, 0.0) << "ray " << i << ": a NaN length is taken as 0";
      }
    for (const auto& h : one) walked += h.steps > 1;
    compared += q.size();
  }
  EXPECT_GT(walked, compared / 3);  // most rays walk, not stop in their first voxel
}

TEST(Inflate, AgreesWithBruteForce) {
  const VoxelGrid g = randomGrid(3, Index3(20, 18, 9), 0.01, 0.05);
  VoxelGrid inf = g;
  inf.inflate(0.25);
  Index3 i;
  for (i.z() = 0; i.z() < g.dims().z(); ++i.z())
    for (i.y() = 0; i.y() < g.dims().y(); ++i.y())
      for (i.x() = 0; i.x() < g.dims().x(); ++i.x()) {
        bool near = false;
        Index3 j;
        for (j.z() = 0; j.z() < g.dims().z() && !near; ++j.z())
          for (j.y() = 0; j.y() < g.dims().y() && !near; ++j.y())
            for (j.x() = 0; j.x() < g.dims().x() && !near; ++j.x())
              near = g.at(j) == Occupancy::occupied && (g.centre(i) - g.centre(j)).norm() <= 0.25 + 1e-9;
        ASSERT_EQ(inf.at(i), near ? Occupancy::occupied : g.at(i)) << i.transpose();
      }
}

// The reference for floodFree: union-find over every pair of free face neighbours (no fill order at all).
std::vector<std::uint8_t> componentByUnionFind(const VoxelGrid& g, const Index3& seed) {
  std::vector<std::size_t> parent(g.voxelCount());
  for (std::size_t i = 0; i < parent.size(); ++i) parent[i] = i;
  auto find = [&](std::size_t i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  };
  Index3 i;
  for (i.z() = 0; i.z() < g.dims().z(); ++i.z())
    for (i.y() = 0; i.y() < g.dims().y(); ++i.y())
      for (i.x() = 0; i.x() < g.dims().x(); ++i.x()) {
        if (g.at(i) != Occupancy::free) continue;
        for (int a = 0; a < 3; ++a) {
          Index3 j = i;
          ++j[a];
          if (g.at(j) == Occupancy::free) parent[find(g.linear(i))] = find(g.linear(j));
        }
      }
  std::vector<std::uint8_t> out(g.voxelCount(), 0);
  if (g.at(seed) != Occupancy::free) return out;
  const std::size_t root = find(g.linear(seed));
  for (std::size_t k = 0; k < out.size(); ++k) out[k] = g.cells()[k] == std::uint8_t(Occupancy::free) && find(k) == root;
  return out;
}

TEST(FloodFree, EqualsUnionFindComponentsOnRandomGrids) {
  // Around the site-percolation threshold of 6-connected voxels (free share about 0.31) the
  // components are large and tangled; thin grids have rows of one voxel.
  std::size_t checked = 0, largest = 0;
  const Index3 shapes[] = {Index3(23, 17, 9), Index3(1, 30, 20), Index3(40, 1, 3), Index3(9, 11, 1), Index3(64, 3, 2)};
  for (std::uint64_t seed = 1; seed <= 8; ++seed)
    for (const Index3& dims : shapes)
      for (const double non_free : {0.3, 0.6, 0.69, 0.75}) {
        const VoxelGrid g = randomGrid(seed * 31 + std::uint64_t(non_free * 100), dims, non_free * 0.7, non_free * 0.3);
        std::mt19937_64 rng(seed);
        for (int t = 0; t < 4; ++t) {
          Index3 s;
          for (int a = 0; a < 3; ++a) s[a] = int(rng() % std::uint64_t(dims[a]));
          std::size_t n = 0;
          const auto got = map::floodFree(g, s, &n);
          const auto want = componentByUnionFind(g, s);
          ASSERT_EQ(got, want) << "seed " << seed << " dims " << dims.transpose() << " start " << s.transpose();
          EXPECT_EQ(n, std::size_t(std::count(want.begin(), want.end(), 1)));
          largest = std::max(largest, n);
          ++checked;
        }
      }
  EXPECT_EQ(checked, 640u);
  EXPECT_GT(largest, 1000u);  // the fills did have tangled components to follow
  // A seed outside the grid, or on a voxel that is not free, reaches nothing.
  const VoxelGrid g = randomGrid(5, Index3(8, 8, 8), 0.2, 0.1);
  std::size_t n = 7;
  const auto outside = map::floodFree(g, Index3(-1, 0, 0), &n);
  EXPECT_EQ(std::count(outside.begin(), outside.end(), 1), 0);
  EXPECT_EQ(n, 0u);
  Index3 blocked(0, 0, 0);
  while (g.at(blocked) == Occupancy::free) ++blocked.x();
  const auto none = map::floodFree(g, blocked, &n);
  EXPECT_EQ(std::count(none.begin(), none.end(), 1), 0);
  EXPECT_EQ(n, 0u);
}

TEST(OctomapInput, GridMatchesOctomapsOwnTreeOnTheRealScan) {
  MMM_REQUIRE_DATA("fr_078_tidyup.bt");
  const auto path = (test::dataDir() / "fr_078_tidyup.bt").string();
  const VoxelGrid g = map::loadMap(path);
  EXPECT_DOUBLE_EQ(g.resolution(), 0.05);
  octomap::OcTree t(0.05);
  ASSERT_TRUE(t.readBinary(path));
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0, 1);
  const Box3 b = g.bounds();
  int counts[3] = {0, 0, 0};
  for (int i = 0; i < 50000; ++i) {
    Vec3 p;
    for (int a = 0; a < 3; ++a) p[a] = b.min[a] + u(rng) * (b.max[a] - b.min[a]);
    const Occupancy s = treeState(t, p);
    ASSERT_EQ(g.state(p), s) << p.transpose();
    counts[int(s)]++;
  }
  // The scan has all three states in its box.
  EXPECT_GT(counts[0], 1000);
  EXPECT_GT(counts[1], 1000);
  EXPECT_GT(counts[2], 100);
}

TEST(OctomapOutput, OurBtWriterIsReadBackExactlyByOctomap) {
  // Unknown regions, pruned uniform blocks and single voxels in one grid; an odd origin on the lattice.
  VoxelGrid g = randomGrid(9, Index3(37, 21, 13), 0.02, 0.0);
  for (int z = 0; z < 13; ++z)
    for (int y = 0; y < 21; ++y)
      for (int x = 20; x < 37; ++x)
        if (y > 10 || z < 4) g.set(Index3(x, y, z), Occupancy::unknown);
  const Bytes b = map::writeOctomapBinary(g);
  auto t = readBt(b);
  Index3 i;
  for (i.z() = 0; i.z() < g.dims().z(); ++i.z())
    for (i.y() = 0; i.y() < g.dims().y(); ++i.y())
      for (i.x() = 0; i.x() < g.dims().x(); ++i.x()) ASSERT_EQ(treeState(*t, g.centre(i)), g.at(i)) << i.transpose();
  // Nothing outside the grid is known.
  EXPECT_EQ(treeState(*t, g.bounds().max + Vec3::Constant(0.05)), Occupancy::unknown);
  EXPECT_EQ(treeState(*t, g.bounds().min - Vec3::Constant(0.05)), Occupancy::unknown);
  // And our own loader reads it back to the same cells.
  const VoxelGrid back = map::loadMapBytes(b, "g.bt");
  Index3 off = ((g.origin() - back.origin()) / g.resolution()).array().round().cast<int>();
  for (i.z() = 0; i.z() < g.dims().z(); ++i.z())
    for (i.y() = 0; i.y() < g.dims().y(); ++i.y())
      for (i.x() = 0; i.x() < g.dims().x(); ++i.x()) ASSERT_EQ(back.at(i + off), g.at(i));
}

TEST(OctomapInput, FullOtFilesWrittenByOctomapAreRead) {
  const auto w = tinyWorld(8, 6, 6);
  auto t = readBt(map::writeOctomapBinary(w.grid));
  std::ostringstream os;
  ASSERT_TRUE(t->write(os));
  const std::string ot = os.str();
  const VoxelGrid g = map::loadMapBytes(ByteSpan(reinterpret_cast<const std::uint8_t*>(ot.data()), ot.size()), "w.ot");
  EXPECT_EQ(g.dims(), w.grid.dims());
  EXPECT_EQ(g.cells(), w.grid.cells());
}

TEST(OctomapInput, CorruptedTreesFailCleanly) {
  const Bytes good = map::writeOctomapBinary(tinyWorld(6, 5, 4).grid);
  // Every truncation inside the data is refused.
  const std::size_t data_at = std::string(good.begin(), good.end()).find("data\n") + 5;
  for (std::size_t n = 0; n < good.size(); n += 7)
    EXPECT_THROW(map::loadMapBytes(ByteSpan(good.data(), n), "t.bt"), DataError) << n;
  // Random corruption: either a clean error or a valid tree (a flipped free/occupied bit is a valid
  // map), never a crash or a hang.
  std::mt19937_64 rng(1);
  int errors = 0;
  for (int i = 0; i < 400; ++i) {
    Bytes b = good;
    const std::size_t at = data_at + rng() % (b.size() - data_at);
    b[at] = std::uint8_t(rng());
    try {
      map::loadMapBytes(b, "c.bt");
    } catch (const DataError&) {
      ++errors;
    }
  }
  EXPECT_GT(errors, 0);
  // An endless chain of inner nodes must not recurse without bound.
  std::string deep = "# Octomap OcTree binary file\nid OcTree\nsize 100\nres 0.1\ndata\n";
  deep += std::string(400, '\xff');
  EXPECT_THROW(map::loadMapBytes(ByteSpan(reinterpret_cast<const std::uint8_t*>(deep.data()), deep.size()), "d.bt"),
               DataError);
  // Describing a tree keeps to the caller's voxel budget as loading does (the fuzzer: describeMap built
  // the grid with the default budget of 2^31 voxels, 20 s and a gigabyte for a 200-byte tree).
  map::MapLoadOptions small;
  small.max_voxels = 16;
  EXPECT_THROW(map::loadMapBytes(good, "t.bt", small), DataError);
  EXPECT_THROW(map::describeMap(good, "t.bt", small), DataError);
  EXPECT_NO_THROW(map::describeMap(good, "t.bt"));
}

TEST(PointCloudInput, RealCloudsVoxeliseToTheirPoints) {
  for (const char* f : {"office_surface.pcd", "pillar.pcd", "room_scan1.pcd", "room_scan2.pcd"}) {
    if (!test::fs::exists(test::dataDir() / f)) GTEST_SKIP() << "shared data missing: " << f;
    const auto path = (test::dataDir() / f).string();
    const VoxelGrid g = map::loadMap(path);
    // Independent reference: PCL's templated reader and our own set of voxel indices.
    pcl::PointCloud<pcl::PointXYZ> cloud;
    ASSERT_EQ(pcl::io::loadPCDFile(path, cloud), 0);
    std::set<std::tuple<long, long, long>> voxels;
    for (const auto& p : cloud) {
      const long x = long(std::floor(double(p.x) / 0.1)), y = long(std::floor(double(p.y) / 0.1)),
                 z = long(std::floor(double(p.z) / 0.1));
      voxels.insert({x, y, z});
      ASSERT_EQ(g.state(Vec3(p.x, p.y, p.z)), Occupancy::occupied) << f;
    }
    EXPECT_EQ(g.count(Occupancy::occupied), voxels.size()) << f;
    EXPECT_EQ(g.count(Occupancy::unknown), 0u) << f;
    EXPECT_EQ(g.count(Occupancy::free), g.voxelCount() - voxels.size()) << f;
  }
}

// Our PCD and PLY readers against PCL's (the second reader): random clouds with NaN points and
// fields besides x, y, z (padding included), written by PCL's own writers in every encoding they have,
// give the same points, bit for bit and in order, minus the non-finite ones.
TEST(PointCloudInput, EveryEncodingReadsAsPclReadsIt) {
  test::TempDir d;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<float> u(-30.f, 30.f);
  pcl::PointCloud<pcl::PointXYZRGBNormal> cloud;
  for (int i = 0; i < 3000; ++i) {
    pcl::PointXYZRGBNormal p;
    p.x = u(rng), p.y = u(rng), p.z = u(rng) / 10;
    p.r = std::uint8_t(i), p.g = 3, p.b = 200;
    p.normal_x = u(rng), p.normal_y = 1, p.normal_z = 0, p.curvature = float(i);
    if (i % 97 == 0) p.y = std::numeric_limits<float>::quiet_NaN();
    if (i % 211 == 0) p.z = std::numeric_limits<float>::infinity();
    cloud.push_back(p);
  }
  cloud.is_dense = false;
  const auto expected = [&](const std::string& path, bool ply) {
    pcl::PointCloud<pcl::PointXYZ> ref;
    EXPECT_EQ(ply ? pcl::io::loadPLYFile(path, ref) : pcl::io::loadPCDFile(path, ref), 0) << path;
    std::vector<Eigen::Vector3f> out;
    for (const auto& p : ref)
      if (std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z)) out.emplace_back(p.x, p.y, p.z);
    return out;
  };
  pcl::PCDWriter pcd;
  pcl::PLYWriter ply;
  const std::vector<std::pair<std::string, std::string>> files = {
      {"ascii.pcd", "ascii"}, {"binary.pcd", "binary"}, {"compressed.pcd", "binary_compressed"},
      {"ascii.ply", "ascii"}, {"binary.ply", "binary_little_endian"}};
  for (const auto& [name, encoding] : files) {
    const std::string path = d / name;
    const int written = name == "ascii.pcd"    ? pcd.writeASCII(path, cloud, 9)
                        : name == "binary.pcd" ? pcd.writeBinary(path, cloud)
                        : name == "compressed.pcd" ? pcd.writeBinaryCompressed(path, cloud)
                                                   : ply.write(path, cloud, name == "binary.ply");
    ASSERT_EQ(written, 0) << name;
    const bool is_ply = name.ends_with(".ply");
    const Bytes b = readInput(path);
    map::MapInfo info;
    const auto ours = map::detail::readPointCloud(b, path, is_ply ? map::MapFormat::ply : map::MapFormat::pcd, info);
    const auto ref = expected(path, is_ply);
    EXPECT_EQ(info.encoding, encoding) << name;
    EXPECT_EQ(info.points, ref.size()) << name;
    EXPECT_EQ(info.points + info.nan_points, cloud.size()) << name;
    ASSERT_EQ(ours.size(), ref.size()) << name;
    for (std::size_t i = 0; i < ours.size(); ++i) ASSERT_EQ(ours[i], ref[i]) << name << ", point " << i;
    EXPECT_LT(ref.size(), cloud.size()) << name;  // (the NaN points were written, and skipped)
    // Cut anywhere, or with one byte changed, the file is read or refused with a DataError: nothing else.
    std::mt19937_64 cut(11);
    for (int t = 0; t < 200; ++t) {
      Bytes c = b;
      if (t % 2) c.resize(cut() % b.size());
      else c[cut() % c.size()] ^= std::uint8_t(1u << (cut() % 8));
      map::MapInfo ignored;
      try {
        map::detail::readPointCloud(c, path, is_ply ? map::MapFormat::ply : map::MapFormat::pcd, ignored);
      } catch (const DataError&) {
      }
    }
  }
}

// The PLY layouts PCL does not write: big-endian data, a face element before the vertices, list and
// integer properties inside the vertex element, double coordinates; against the points put in.
TEST(PointCloudInput, PlyOfEveryLayoutGivesItsVertices) {
  const std::vector<Eigen::Vector3f> pts = {{1.5f, -2.25f, 0.125f}, {3, 4, 5}, {-0.1f, 0.2f, -0.3f}};
  auto put = [](std::string& s, auto v, bool big) {
    char raw[sizeof v];
    std::memcpy(raw, &v, sizeof v);
    if (big) std::reverse(raw, raw + sizeof v);
    s.append(raw, sizeof v);
  };
  for (const char* format : {"ascii", "binary_little_endian", "binary_big_endian"}) {
    const bool ascii = std::string(format) == "ascii", big = std::string(format) == "binary_big_endian";
    std::string s = std::string("ply\nformat ") + format +
                    " 1.0\ncomment faces first\nelement face 2\nproperty list uchar int vertex_indices\n"
                    "element vertex 3\nproperty uchar flags\nproperty double x\nproperty list ushort float extra\n"
                    "property float y\nproperty double z\nend_header\n";
    for (int f = 0; f < 2; ++f) {
      if (ascii) s += "3 0 1 2\n";
      else {
        put(s, std::uint8_t(3), big);
        for (int k = 0; k < 3; ++k) put(s, std::int32_t(k), big);
      }
    }
    for (std::size_t i = 0; i < pts.size(); ++i) {
      std::ostringstream line;
      line.precision(9);
      if (ascii) {
        line << "7 " << double(pts[i].x()) << " " << i;
        for (std::size_t k = 0; k < i; ++k) line << " 1e3";
        line << " " << pts[i].y() << " " << double(pts[i].z()) << "\n";
        s += line.str();
      } else {
        put(s, std::uint8_t(7), big);
        put(s, double(pts[i].x()), big);
        put(s, std::uint16_t(i), big);
        for (std::size_t k = 0; k < i; ++k) put(s, 1e3f, big);
        put(s, pts[i].y(), big);
        put(s, double(pts[i].z()), big);
      }
    }
    map::MapInfo info;
    const auto got = map::detail::readPointCloud(ByteSpan(reinterpret_cast<const std::uint8_t*>(s.data()), s.size()), "l.ply",
                                                 map::MapFormat::ply, info);
    EXPECT_EQ(got, pts) << format;
    EXPECT_EQ(info.encoding, format);
    EXPECT_EQ(info.fields, (std::vector<std::string>{"flags", "x", "extra", "y", "z"})) << format;
    // One byte short of the last vertex: refused, naming the place.
    if (ascii) s.erase(s.rfind(' '));
    else s.pop_back();
    EXPECT_THROW(map::detail::readPointCloud(ByteSpan(reinterpret_cast<const std::uint8_t*>(s.data()), s.size()), "l.ply",
                                             map::MapFormat::ply, info),
                 DataError)
        << format;
  }
}

TEST(PointCloudInput, StdinBytesLoadLikeTheFile) {
  MMM_REQUIRE_DATA("room_scan1.pcd");
  const auto path = (test::dataDir() / "room_scan1.pcd").string();
  const Bytes b = readInput(path);
  const VoxelGrid a = map::loadMap(path), s = map::loadMapBytes(b, "<stdin>");
  EXPECT_EQ(a.cells(), s.cells());
  EXPECT_EQ(a.origin(), s.origin());
}

TEST(PointCloudOutput, PcdAndPlyWorldsReadBackToTheSameGrid) {
  const auto w = tinyWorld(7, 5, 5);
  const auto pts = map::occupiedCentres(w.grid);
  for (const char* name : {"w.pcd", "w.ply"}) {
    const Bytes b = std::string(name) == "w.pcd" ? map::writePcdBinary(pts) : map::writePlyPoints(pts);
    map::MapLoadOptions o;
    o.resolution = w.grid.resolution();
    const VoxelGrid g = map::loadMapBytes(b, name, o);
    EXPECT_EQ(g.dims(), w.grid.dims()) << name;
    EXPECT_TRUE(g.origin().isApprox(w.grid.origin())) << name;
    EXPECT_EQ(g.cells(), w.grid.cells()) << name;
  }
}

TEST(PointCloudInput, BadCloudsFailCleanly) {
  const std::string garbage = "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n"
                              "WIDTH 1000000000\nHEIGHT 1\nPOINTS 1000000000\nDATA binary\nabc";
  EXPECT_THROW(map::loadMapBytes(ByteSpan(reinterpret_cast<const std::uint8_t*>(garbage.data()), garbage.size()), "g.pcd"),
               DataError);
  const std::string nanply = "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
                             "property float z\nend_header\nnan 0 0\ninf 1 1\n";
  EXPECT_THROW(map::loadMapBytes(ByteSpan(reinterpret_cast<const std::uint8_t*>(nanply.data()), nanply.size()), "n.ply"),
               DataError);
  EXPECT_THROW(map::loadMapBytes(ByteSpan(), "e.pcd"), DataError);
  // Found by fuzz/fuzz_map.cpp: a header without WIDTH and POINTS (PCL read on and asked for 100 TB).
  const std::string headless = "# .PCD v0.7\nFIELDS x y z\nSIZE 4 4 4\nDATA binary\n" + std::string(24, '\0');
  EXPECT_THROW(map::loadMapBytes(ByteSpan(reinterpret_cast<const std::uint8_t*>(headless.data()), headless.size()), "h.pcd"),
               DataError);
  // Found by fuzz/fuzz_map.cpp: PCL's reader crashed (SEGV) on a header line it does not know
  // ("VERSIO.0N 7" for "VERSION 0.7"); and a TYPE its SIZE cannot have. Both refused before PCL reads.
  // And a '\r' inside a line ("VERSION 0.7\rWIDTH 3": PCL then read the file otherwise), a key twice.
  for (const auto& [line, bad] : {std::pair{"VERSION 0.7", false}, {"VERSIO.0N 7", true}, {"WIBBLE 3", true},
                                  {"VERSION 0.7\rWIDTH 3", true}, {"VERSION 0.7\r", false}, {"WIDTH 2", true}}) {
    for (const char* type : {"TYPE F F F", "TYPE F F D", "TYPE F F", "TYPE F F I", "COMMENT"}) {
      // (Without a TYPE line, "# COMMENT", PCL takes every field for a float: the z of SIZE 1 then
      // lies past the end of the point; the fuzzer found the read past the last point's end.)
      const bool no_type = std::string(type) == "COMMENT";
      std::string pcd = std::string("# .PCD v0.7\n") + line + "\nFIELDS x y z\nSIZE 4 4 " + (no_type ? "1\n# " : "4\n") + type +
                        "\nCOUNT 1 1 1\nWIDTH 2\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 2\nDATA binary\n";
      const float xyz[6] = {0, 0, 0, 1, 1, 1};
      pcd.append(reinterpret_cast<const char*>(xyz), sizeof xyz);
      const ByteSpan bytes(reinterpret_cast<const std::uint8_t*>(pcd.data()), pcd.size());
      const bool refused = bad || std::string(type) != "TYPE F F F";  // (z an integer: not a coordinate)
      if (refused)
        EXPECT_THROW(map::loadMapBytes(bytes, "v.pcd"), DataError) << line << ", " << type;
      else
        EXPECT_NO_THROW(map::loadMapBytes(bytes, "v.pcd")) << line << ", " << type;
    }
  }
  // Found by the CI run's fuzz phase: an obj_info line split by vertical tabs made PCL's PLY reader
  // assert (abort). Our reader takes it for a header without a vertex element.
  const std::string tabs("ply\n\013\013\013\013\013\n\n\n\n\n\013obj_info\013\013\013\013\013\013\013\n\n\n\n\n\n\n\n\n\n\n\n\n\n\n\n\n\n\n\n\n\n\n\n\n\n\n\n\n\n\n\013\n\n\n\n\013\013\013\013\013\013\013\013\013\013\013\013\013\013\013\013\013\013\n\n\n\n\n\n\n\n\n\n\n\n\n\n\n\n\n\n\n\n\n\n\n\n\n\n\n\n\n\n\n\013\013\013\013\013\013format ascii 1.0\377\377\377\377\377\377\377\377\077\377.\377\377\377\377\377\000\000\000\000\000\000\000\000ty flOat\177z\nend_header\n0 0 0\n0.1 1.2*\077333333333333", 210);
  EXPECT_THROW(map::loadMapBytes(ByteSpan(reinterpret_cast<const std::uint8_t*>(tabs.data()), tabs.size()), "t.ply"),
               DataError);
  const std::string text = "hello";
  EXPECT_THROW(map::loadMapBytes(ByteSpan(reinterpret_cast<const std::uint8_t*>(text.data()), text.size()), "x.txt"),
               DataError);
}

TEST(PointCloudInput, HugeBoundingBoxesAreRefusedNotAllocated) {
  const std::vector<Eigen::Vector3f> pts = {{0, 0, 0}, {9000, 9000, 100}};
  map::MapLoadOptions o;
  o.resolution = 0.05;
  EXPECT_THROW(map::loadMapBytes(map::writePcdBinary(pts), "huge.pcd", o), DataError);
  // A box wider than any integer count of voxels (found by fuzz/fuzz_map.cpp: the message converted
  // 3.9e19 to an integer, undefined behaviour that UBSan reports in the sanitizer pass).
  const std::vector<Eigen::Vector3f> far = {{0, 0, 0}, {9e6f, 9e6f, 9e6f}};  // (farther: not a point)
  try {
    map::loadMapBytes(map::writePcdBinary(far), "far.pcd", o);
    ADD_FAILURE() << "accepted";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("e+"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace mmm
