// mmm-star's polytopes on seeded worlds and every map in ../shared/data, random poses each:
// safe (samples inside are free in the map), star-convex, closed and outward, a true convex hull
// after the flip (against CGAL), covering, deterministic, rebuilt bit for bit from the record.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <random>
#include <set>
#include <tuple>

#include "core/error.hpp"
#include "formats/container.hpp"
#include "formats/records.hpp"
#include "freespace/cast_polytope.hpp"
#include "freespace/convex_hull.hpp"
#include "freespace/star_convex_polytope.hpp"
#include "map/map_io.hpp"
#include "scenes.hpp"
#include "support.hpp"
#include "world/world.hpp"

namespace mmm {
namespace {

using freespace::StarConvexPolytope;
using map::Occupancy;
using map::VoxelGrid;
using test::Scene;
using test::scenes;

struct Built {
  formats::PolytopeRecord rec;
  StarConvexPolytope poly;
};

const std::vector<std::pair<const Scene*, Built>>& polytopes() {
  static std::vector<std::pair<const Scene*, Built>> all = [] {
    std::vector<std::pair<const Scene*, Built>> out;
    std::uint32_t seq = 0;
    for (const auto& sc : scenes())
      for (std::size_t i = 0; i < std::min(sc.poses.size(), std::size_t(test::scaled(int(sc.poses.size()), 2))); ++i) {
        const Vec3& p = sc.poses[i];
        auto rec = freespace::castPolytope(sc.grid, sc.name, p, 0.3, freespace::StarOptions{}, {7, seq++, 1.5});
        auto poly = freespace::buildPolytope(rec);
        out.push_back({&sc, Built{std::move(rec), std::move(poly)}});
      }
    return out;
  }();
  return all;
}

TEST(StarPolytope, ScenesHavePoses) {
  for (const auto& sc : scenes()) EXPECT_GE(sc.poses.size(), 3u) << sc.name;
  EXPECT_GE(scenes().size(), 3u);
  if (scenes().size() < 8) std::cout << "note: shared data missing, " << scenes().size() << " scenes\n";
}

TEST(StarPolytope, SafeAtLeast999PerMilleFreeTheRestWithinOneVoxelOfTheSurface) {
  std::mt19937_64 rng(99);
  for (const auto& [sc, b] : polytopes()) {
    // Not free: it must lie within one voxel (metric distance) of free space, the surface it
    // crossed when a facet clipped a corner.
    const auto [bad, deep] = test::sampleSafety(sc->grid, b.poly.sampleInside(rng, 100000));
    EXPECT_LE(bad, 100u) << sc->name << " at " << b.rec.origin.transpose() << ": " << bad << " of 100,000 not free";
    EXPECT_EQ(deep, 0u) << sc->name << " at " << b.rec.origin.transpose() << ": deeper than one voxel";
    std::cout << "safety " << sc->name << ": " << bad << " not free, " << deep << " deeper than one voxel, of 100,000\n";
  }
}

// The same bound over more poses than the five a scene: random clear poses at the heights of the
// scene's own (bench/star_safety runs hundreds a map; before the lattice probes and the probes of
// facets between free rays, about 1 polytope in 100 held samples deeper than a voxel there).
TEST(StarPolytope, SafeAtManyMoreRandomPosesOfEveryScene) {
  std::size_t polytopes = 0;
  for (const auto& sc : scenes()) {
    double zlo = sc.poses.front().z(), zhi = zlo;
    for (const auto& p : sc.poses) zlo = std::min(zlo, p.z()), zhi = std::max(zhi, p.z());
    const auto poses = test::randomPoses(sc.grid, 11, test::scaled(24, 4), zlo, zhi);
    EXPECT_GE(poses.size(), 4u) << sc.name;
    for (std::size_t i = 0; i < poses.size(); ++i) {
      const auto rec = freespace::castPolytope(sc.grid, sc.name, poses[i], 0, freespace::StarOptions{}, {1, std::uint32_t(i), 0});
      const auto poly = freespace::buildPolytope(rec);
      std::mt19937_64 rng(1000 + i);
      const auto [bad, deep] = test::sampleSafety(sc.grid, poly.sampleInside(rng, 100000));
      EXPECT_LE(bad, 100u) << sc.name << " at " << poses[i].transpose() << ": " << bad << " of 100,000 not free";
      EXPECT_EQ(deep, 0u) << sc.name << " at " << poses[i].transpose() << ": deeper than one voxel";
      ++polytopes;
    }
  }
  std::cout << "safety at " << polytopes << " random poses\n";
}

// Where the probes before fc07f51 missed an obstacle (bench/star_safety, seed 7, on
// `mmm-world --preset medium --seed 5`: poses 133 and 165 of its 200, sampled as it samples them).
// A pillar stood between three rays free to their full 10 m, 0.73 m apart, and poked 0.5 m into
// the polytope between the probes: 4 and 7 samples deeper than a voxel. Facets over rays that ran
// free are now also looked at one voxel inside, every two voxels.
TEST(StarPolytope, APillarBetweenRaysThatRanFreeIsFound) {
  world::WorldSpec w = world::presetSpec("medium");
  w.seed = 5;
  const auto grid = world::generateWorld(w).grid;
  const std::pair<int, Vec3> poses[] = {{133, {28.64133352669198, 27.681667973254171, 1.4819883871545463}},
                                        {165, {29.928354964744848, 14.149630790690438, 1.1162922484569271}}};
  for (const auto& [index, p] : poses) {
    const auto rec = freespace::castPolytope(grid, "medium-5", p, 0, freespace::StarOptions{}, {0, std::uint32_t(index), 0});
    const auto poly = freespace::buildPolytope(rec);
    std::mt19937_64 rng(99 + index);
    const auto [bad, deep] = test::sampleSafety(grid, poly.sampleInside(rng, 100000));
    EXPECT_EQ(deep, 0u) << "pose " << index << ": " << bad << " not free";
    EXPECT_LE(bad, 100u) << "pose " << index;
  }
}

TEST(StarPolytope, StarConvexSegmentsToTheOriginStayInside) {
  std::mt19937_64 rng(5);
  for (const auto& [sc, b] : polytopes()) {
    for (const auto& x : b.poly.sampleInside(rng, std::size_t(test::scaled(300, 30))))
      for (double t = 0.1; t < 1.0; t += 0.1)
        ASSERT_TRUE(b.poly.contains(b.poly.origin + t * (x - b.poly.origin), 1e-9)) << sc->name;
  }
}

// A closed, consistently oriented triangle mesh with Euler characteristic 2: each directed edge in
// one facet, its reverse in another. `vertices`: the vertices the facets use. Fails the test where
// one of these does not hold (the first broken edge only).
void expectClosedOrientedMesh(const std::vector<std::array<std::uint32_t, 3>>& facets, std::size_t vertices, const std::string& what) {
  std::map<std::pair<std::uint32_t, std::uint32_t>, int> directed;
  for (const auto& f : facets)
    for (int k = 0; k < 3; ++k) directed[{f[k], f[(k + 1) % 3]}]++;
  std::size_t edges = 0;
  for (const auto& [e, n] : directed) {
    if (n != 1 || directed.count({e.second, e.first}) != 1) {
      ADD_FAILURE() << what << ": edge " << e.first << "-" << e.second
                    << (n != 1 ? " used twice in one direction (inconsistent orientation)" : " in one facet only (open mesh)");
      return;
    }
    edges += e.first < e.second;
  }
  EXPECT_EQ(long(vertices) - long(edges) + long(facets.size()), 2) << what << ": Euler characteristic";
}

TEST(StarPolytope, ClosedConsistentlyOrientedOutwardMesh) {
  for (const auto& [sc, b] : polytopes()) {
    const auto& P = b.poly;
    expectClosedOrientedMesh(P.facets, P.usedVertices().size(), sc->name);
    // Outward: every facet not through the origin faces away from it (slivers whose three rays lie
    // in one plane with the origin have no orientation beyond rounding).
    for (const auto& f : P.facets) {
      if (P.touchesOrigin(f)) continue;
      const Vec3 a = P.vertices[f[0]] - P.origin, bb = P.vertices[f[1]] - P.origin, c = P.vertices[f[2]] - P.origin;
      ASSERT_GT(a.dot(bb.cross(c)), -1e-12 * a.norm() * bb.norm() * c.norm()) << sc->name;
    }
    EXPECT_GT(P.volume(), 0);
  }
}

TEST(StarPolytope, HullIsConvexAfterTheFlipAndMatchesQhull) {
  for (const auto& [sc, b] : polytopes()) {
    const auto& P = b.poly;
    const auto flipped = freespace::flippedPoints(b.rec);
    // Every flipped point lies inside every facet's plane (convexity), within rounding.
    // Every facet in the release pass; a sample of them in the sanitizer pass (MMM_TEST_SCALE).
    const std::size_t stride = std::size_t(std::lround(1 / std::min(1.0, test::testScale())));
    for (std::size_t i = 0; i < P.facets.size(); i += stride) {
      const auto& f = P.facets[i];
      const Vec3 n = (flipped[f[1]] - flipped[f[0]]).cross(flipped[f[2]] - flipped[f[0]]);
      const double len = n.norm();
      if (len < 1e-12) continue;
      for (const auto& q : flipped) ASSERT_LE(n.dot(q - flipped[f[0]]) / len, 1e-9 * flipped[f[0]].norm()) << sc->name;
    }
    auto volumeOf = [&](const std::vector<std::array<std::uint32_t, 3>>& facets) {
      double v = 0;
      for (const auto& f : facets) v += flipped[f[0]].dot(flipped[f[1]].cross(flipped[f[2]]));
      return v / 6;
    };
    // Qhull, a second implementation, on the unjittered points: the same enclosed volume.
    const double vp = volumeOf(P.facets), vq = volumeOf(freespace::convexHullFacetsQhull(flipped));
    EXPECT_NEAR(vp, vq, 1e-6 * std::abs(vq)) << sc->name;
  }
}

TEST(StarPolytope, CoversMostOfTheVisibleVolume) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0, 1);
  for (const auto& [sc, b] : polytopes()) {
    const auto& pat = b.rec.pattern;
    const Vec3 o = b.rec.origin;
    const double R = pat.range, zlo = pat.z_min, zhi = pat.z_max, half = pat.fov_v * M_PI / 360;
    const int n = 40000;
    int visible = 0;
    for (int i = 0; i < n; ++i) {
      const double rho = R * std::sqrt(u(rng)), phi = 2 * M_PI * u(rng), z = zlo + (zhi - zlo) * u(rng);
      const Vec3 q(o.x() + rho * std::cos(phi), o.y() + rho * std::sin(phi), z);
      if (std::abs(std::atan2(z - o.z(), rho)) > half) continue;
      const Vec3 d = q - o;
      const double len = d.norm();
      if (len == 0 || sc->grid.castRay(o, d / len, len).stop == Occupancy::free) ++visible;
    }
    const double visible_volume = M_PI * R * R * (zhi - zlo) * visible / n;
    const double ratio = b.poly.volume() / visible_volume;
    RecordProperty(sc->name, std::to_string(ratio));
    std::cout << "coverage " << sc->name << " at " << o.transpose() << ": polytope " << b.poly.volume()
              << " m^3, visible " << visible_volume << " m^3, ratio " << ratio << "\n";
    if (sc->open || sc->name.find("world") != std::string::npos) {
      EXPECT_GE(ratio, 0.7) << sc->name;
    }
    EXPECT_GT(ratio, 0.35) << sc->name;
  }
}

TEST(StarPolytope, DeterministicAndRebuiltBitForBitFromTheRecord) {
  std::size_t grown = 0, built = 0;
  for (const auto& [sc, b] : polytopes()) {
    freespace::CastStats stats;
    StarConvexPolytope cast;
    const auto again = freespace::castPolytope(sc->grid, sc->name, b.rec.origin, 0.3, freespace::StarOptions{},
                                               {b.rec.robot, b.rec.sequence, b.rec.stamp}, &stats, &cast);
    ASSERT_EQ(formats::encodePolytope(again), formats::encodePolytope(b.rec)) << sc->name;
    // The mesh castPolytope grew across its safety rounds is the one every reader builds.
    EXPECT_EQ(cast.facets, b.poly.facets) << sc->name;
    EXPECT_EQ(cast.vertices, b.poly.vertices) << sc->name;
    grown += stats.hull_growths;
    built += stats.hull_builds;
    const Bytes file = formats::writePolytopeFile(b.rec);
    const auto read = formats::readPolytopeFile(formats::parseContainer(file, "p.mmm"), "p.mmm").polytope;
    const auto rebuilt = freespace::buildPolytope(read);
    EXPECT_EQ(rebuilt.facets, b.poly.facets) << sc->name;
    ASSERT_EQ(rebuilt.vertices.size(), b.poly.vertices.size());
    for (std::size_t i = 0; i < rebuilt.vertices.size(); ++i) ASSERT_EQ(rebuilt.vertices[i], b.poly.vertices[i]);
  }
  // Most safety rounds grow the hull rather than build it again (so the check above is of growth).
  std::cout << "hulls grown " << grown << ", built " << built << " (the first build of each polytope included)\n";
  EXPECT_GT(grown, built);
}

TEST(StarPolytope, BadPosesAndOptionsAreRefused) {
  const auto& sc = scenes()[0];
  const freespace::StarOptions o;
  auto code = [&](const Vec3& p, const freespace::StarOptions& opt) {
    try {
      freespace::castPolytope(sc.grid, "w.bt", p, 0, opt, {});
      return 0;
    } catch (const Error& e) {
      return int(e.code());
    }
  };
  EXPECT_EQ(code(Vec3(-5, 1, 1), o), 65);                 // outside the map
  EXPECT_EQ(code(Vec3(0.05, 5, 1), o), 65);               // in the outer wall
  EXPECT_EQ(code(Vec3(NAN, 5, 1), o), 64);
  EXPECT_EQ(code(Vec3(INFINITY, 5, 1), o), 64);
  const Vec3 good = sc.poses[0];
  EXPECT_EQ(code(good, o), 0);
  auto bad = o;
  bad.rays_h = 2;
  EXPECT_EQ(code(good, bad), 64);
  bad = o;
  bad.range = 0;
  EXPECT_EQ(code(good, bad), 64);
  bad = o;
  bad.band = std::make_pair(good.z() + 0.5, good.z() + 1.0);  // the robot is not in its band
  EXPECT_EQ(code(good, bad), 64);
  bad = o;
  bad.rings = 100;
  EXPECT_EQ(code(good, bad), 64);
  bad = o;
  bad.quantum = 0.0001;
  EXPECT_EQ(code(good, bad), 64);
  if (test::fs::exists(test::dataDir() / "fr_078_tidyup.bt")) {
    const auto fr = map::loadMap((test::dataDir() / "fr_078_tidyup.bt").string());
    // Find an unknown voxel inside the scan's box.
    Vec3 unknown = Vec3::Constant(NAN);
    for (double x = -9; x < 2 && !unknown.allFinite(); x += 0.13)
      for (double y = -8; y < 5 && !unknown.allFinite(); y += 0.13)
        if (fr.state(Vec3(x, y, 1.0)) == Occupancy::unknown) unknown = Vec3(x, y, 1.0);
    ASSERT_TRUE(unknown.allFinite());
    try {
      freespace::castPolytope(fr, "fr.bt", unknown, 0, o, {});
      FAIL();
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ExitCode::data);
      EXPECT_NE(std::string(e.what()).find("unknown space"), std::string::npos);
    }
  }
}

TEST(StarPolytope, DegenerateRaysAreADataError) {
  formats::PolytopeRecord r;
  r.pattern.rings = 1;
  r.pattern.rays_h = 8;
  r.pattern.rays_v = 1;  // one height: every ray in the plane of the origin
  r.pattern.z_min = -1;
  r.pattern.z_max = 1;
  r.range.assign(8, 300);
  r.obstacle.assign(8, 0);
  EXPECT_THROW(freespace::buildPolytope(r), DataError);
}

}  // namespace
}  // namespace mmm

namespace mmm {
namespace {

// canonicalFacets against the plain definition (rotate each facet to its smallest index, std::sort),
// on shuffled real facets and on a fan whose apex starts thousands of facets (the long-run path).
TEST(StarPolytope, CanonicalFacetsAreRotatedAndSortedAsStdSortSortsThem) {
  auto reference = [](std::vector<std::array<std::uint32_t, 3>> f) {
    for (auto& t : f) std::rotate(t.begin(), std::min_element(t.begin(), t.end()), t.end());
    std::sort(f.begin(), f.end());
    return f;
  };
  std::mt19937_64 rng(11);
  std::size_t compared = 0;
  for (const auto& [sc, b] : polytopes()) {
    auto shuffled = b.poly.facets;
    std::shuffle(shuffled.begin(), shuffled.end(), rng);
    for (auto& t : shuffled) std::rotate(t.begin(), t.begin() + std::ptrdiff_t(rng() % 3), t.end());
    ASSERT_EQ(freespace::canonicalFacets(shuffled, b.poly.vertices.size()), reference(shuffled)) << sc->name;
    ASSERT_EQ(freespace::canonicalFacets(shuffled, b.poly.vertices.size()), b.poly.facets) << sc->name;
    ++compared;
  }
  EXPECT_GT(compared, 0u);
  std::vector<std::array<std::uint32_t, 3>> fan;
  for (std::uint32_t i = 1; i < 5000; ++i) fan.push_back({std::uint32_t(1 + (i * 7919) % 4999), 0, std::uint32_t(1 + (i * 7919 + 1) % 4999)});
  EXPECT_EQ(freespace::canonicalFacets(fan, 5000), reference(fan));
}

TEST(ConvexHull, FlatInputGivesNoFacetsInBothBackends) {
  std::vector<Vec3> plane, line, spot(5, Vec3(1, 2, 3));
  for (int i = 0; i < 20; ++i) {
    plane.emplace_back(std::cos(i * 0.3) * (1 + i), std::sin(i * 0.3) * (1 + i), 2.0);
    line.emplace_back(i, 2.0 * i, -i);
  }
  for (const auto* pts : {&plane, &line, &spot}) {
    EXPECT_TRUE(freespace::convexHullFacets(*pts).empty());
    EXPECT_TRUE(freespace::convexHullFacetsCgal(*pts).empty());
    EXPECT_TRUE(freespace::convexHullFacetsQhull(*pts).empty());
  }
  // A tetrahedron: four facets, outward, the same volume from all three.
  const std::vector<Vec3> tet = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 1), Vec3(0.1, 0.1, 0.1)};
  for (const auto& facets : {freespace::convexHullFacets(tet), freespace::convexHullFacetsCgal(tet),
                             freespace::convexHullFacetsQhull(tet)}) {
    ASSERT_EQ(facets.size(), 4u);
    double v = 0;
    for (const auto& f : facets) v += tet[f[0]].dot(tet[f[1]].cross(tet[f[2]]));
    EXPECT_NEAR(v / 6, 1.0 / 6, 1e-12);
  }
}

// Facets with each triangle rotated to start at its smallest index, sorted: one hull, one list.
std::vector<std::array<std::uint32_t, 3>> canonical(std::vector<std::array<std::uint32_t, 3>> facets) {
  for (auto& f : facets) std::rotate(f.begin(), std::min_element(f.begin(), f.end()), f.end());
  std::sort(facets.begin(), facets.end());
  return facets;
}

// A closed, consistently oriented triangle mesh with Euler characteristic 2, every point inside or
// on every facet's plane, and the enclosed volume; fails the test where one of these does not hold.
double checkHull(const std::vector<Vec3>& pts, const std::vector<std::array<std::uint32_t, 3>>& facets,
                 const std::string& what) {
  std::vector<std::uint8_t> used(pts.size(), 0);
  double scale = 0;
  for (const auto& q : pts) scale = std::max(scale, q.lpNorm<Eigen::Infinity>());
  double volume = 0;
  for (const auto& f : facets) {
    for (auto v : f) used[v] = 1;
    volume += pts[f[0]].dot(pts[f[1]].cross(pts[f[2]])) / 6;
    const Vec3 n = (pts[f[1]] - pts[f[0]]).cross(pts[f[2]] - pts[f[0]]);
    if (n.norm() == 0) continue;
    for (const auto& q : pts) EXPECT_LE(n.normalized().dot(q - pts[f[0]]), 1e-9 * scale) << what << ": a point outside a facet";
  }
  expectClosedOrientedMesh(facets, std::size_t(std::count(used.begin(), used.end(), 1)), what);
  return volume;
}

// Our quickhull against CGAL's convex_hull_3 on the flipped points of every test polytope: points in
// general position (the jitter) have one hull, so the two facet lists must be the same list.
TEST(ConvexHull, OursEqualsCgalOnEveryPolytopesFlippedPoints) {
  for (const auto& [sc, b] : polytopes()) {
    const auto flipped = freespace::flippedPoints(b.rec);
    const auto ours = canonical(freespace::convexHullFacets(flipped));
    EXPECT_EQ(ours, canonical(freespace::convexHullFacetsCgal(flipped))) << sc->name;
    EXPECT_EQ(ours, b.poly.facets) << sc->name << ": buildPolytope's facets are ours, canonical";
  }
}

// A record the polytope fuzzer made (issue 11), CRCs mended: its flipped points pinch quickhull's
// horizon ("the horizon passes a vertex twice"), which escaped as an internal error (exit 70) from
// every reader. Now the hull falls back to CGAL's: a closed mesh, CGAL's facets, and a growing hull
// over the same points gives the same.
TEST(ConvexHull, APinchedHorizonFallsBackToCgalsHull) {
  const std::uint8_t bytes[] = {
      0x89, 0x4d, 0x4d, 0x4d, 0x0d, 0x0a, 0x1a, 0x0a, 0x01, 0x00, 0x03, 0x00,
      0x01, 0x00, 0x00, 0x00, 0xf1, 0x00, 0x0a, 0x7c, 0xd3, 0x00, 0x00, 0x00,
      0x50, 0x4f, 0x4c, 0x59, 0x01, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,
      0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x29, 0xff, 0x00, 0x00, 0x00, 0x00,
      0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,
      0x1d, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x80, 0x41,
      0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x08, 0x3b, 0x00, 0xb4, 0xf0, 0x41,
      0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x08, 0x40, 0x02, 0x00, 0x08, 0x00,
      0x03, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x40, 0x00, 0x00, 0xf0, 0x41,
      0x0a, 0xd7, 0x23, 0x3c, 0x02, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,
      0x03, 0x00, 0x00, 0x00, 0x03, 0x00, 0x00, 0x00, 0x06, 0x00, 0x00, 0x00,
      0x9a, 0x01, 0xf0, 0x00, 0x9c, 0x01, 0x9a, 0x01, 0x90, 0x01, 0x9c, 0x01,
      0xf6, 0x00, 0x90, 0x01, 0x9c, 0x01, 0x08, 0x01, 0x90, 0x01, 0xf7, 0x00,
      0x9a, 0x01, 0x90, 0x01, 0x9c, 0x01, 0x9a, 0x01, 0xf0, 0x00, 0x9c, 0x01,
      0x9a, 0x01, 0x90, 0x01, 0x9c, 0x01, 0xf6, 0x00, 0x90, 0x01, 0x9c, 0x01,
      0x5b, 0x01, 0x90, 0x01, 0xe7, 0x00, 0x5b, 0x01, 0x90, 0x01, 0x82, 0x01,
      0x7b, 0x01, 0xf0, 0x00, 0x82, 0x01, 0x5b, 0x01, 0x90, 0x01, 0x82, 0x01,
      0x32, 0x00, 0x90, 0x01, 0x82, 0x01, 0x5b, 0x01, 0x90, 0x01, 0x3a, 0x00,
      0x5b, 0x01, 0x90, 0x01, 0x83, 0x01, 0x5b, 0x01, 0xf0, 0x02, 0x82, 0x01,
      0x7c, 0x01, 0x7c, 0x01, 0x42, 0x08, 0x21, 0x84, 0x10, 0x42, 0x00, 0x9c,
      0xcd, 0xdc, 0x85, 0x00, 0x00, 0x00, 0x00, 0x4d, 0x45, 0x4e, 0x44, 0xd5,
      0xf7, 0x20, 0x21
  };
  const auto c = formats::parseContainer(ByteSpan(bytes, sizeof bytes), "pinched.mmm");
  const auto rec = formats::readPolytopeFile(c, "pinched.mmm").polytope;
  const auto flipped = freespace::flippedPoints(rec);
  const auto ours = freespace::convexHullFacets(flipped);
  ASSERT_GE(ours.size(), 4u);
  EXPECT_EQ(canonical(ours), canonical(freespace::convexHullFacetsCgal(flipped)));
  checkHull(flipped, ours, "pinched record");
  freespace::GrowingHull grown(flipped);
  const auto g = grown.facets();
  ASSERT_TRUE(g.has_value());
  EXPECT_EQ(canonical(*g), canonical(ours));
  const auto poly = freespace::buildPolytope(rec, "pinched.mmm");
  EXPECT_EQ(poly.facets.size(), 30u);
  EXPECT_EQ(poly.vertices.size(), rec.range.size() + 1);  // every ray and the origin (17 on the hull)
}

// GrowingHull against a fresh build of the same points, on shells like the flipped points (nearly
// every point a vertex, the origin inside): new points and points moved outward, step by step.
// Wherever it answers, it answers the fresh build's facets; on a shell it answers nearly always. On
// an integer grid (flat faces, many triangulations) it must decline.
TEST(ConvexHull, GrowingHullEqualsAFreshBuild) {
  std::mt19937_64 rng(5);
  std::normal_distribution<double> g;
  std::uniform_real_distribution<double> u(0, 1);
  std::size_t answered = 0, steps = 0;
  for (int round = 0; round < test::scaled(12, 3); ++round) {
    std::vector<Vec3> pts;
    const std::size_t n = 200 + rng() % 2000;
    for (std::size_t i = 0; i < n; ++i) pts.push_back(Vec3(g(rng), g(rng), 0.3 * g(rng)).normalized() * (2000 - 10 * u(rng)));
    pts.push_back(Vec3::Zero());
    freespace::GrowingHull hull(pts);
    for (int step = 0; step < 4; ++step) {
      for (int k = 0; k < 40; ++k) {  // new points
        pts.push_back(Vec3(g(rng), g(rng), 0.3 * g(rng)).normalized() * (2000 - 10 * u(rng)));
        hull.add(pts.back(), std::uint32_t(pts.size() - 1));
      }
      for (int k = 0; k < 40; ++k) {  // points moved outward along their direction
        const std::uint32_t i = std::uint32_t(rng() % n);
        pts[i] *= 1 + 1e-3 * u(rng);
        hull.add(pts[i], i);
      }
      ++steps;
      const auto grown = hull.facets();
      if (!grown) continue;
      ++answered;
      ASSERT_EQ(canonical(*grown), canonical(freespace::convexHullFacets(pts))) << "round " << round << ", step " << step;
    }
  }
  EXPECT_GE(answered, steps * 9 / 10);
  std::vector<Vec3> grid;
  for (int i = 0; i < 300; ++i) grid.emplace_back(double(rng() % 5), double(rng() % 4), double(rng() % 3));
  freespace::GrowingHull hull(grid);
  hull.add(Vec3(2, 1.5, 1), 300);
  EXPECT_FALSE(hull.facets().has_value());
}

// Random clouds (uniform in a cube: few hull points; on a sphere: all of them; a slab so thin that
// the exact predicate decides most signs), and degenerate ones
// where a hull has many triangulations: integer grids (coplanar and collinear points), duplicates,
// a flat cloud with one point off it. Against CGAL: the same vertices and volume, and wherever the
// points are in general position, the same facets.
TEST(ConvexHull, RandomAndDegenerateCloudsMatchCgal) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1, 1);
  std::normal_distribution<double> g;
  // The hull's corners as positions: of two equal points, either index may be the one kept.
  auto vertexSet = [](const std::vector<Vec3>& pts, const std::vector<std::array<std::uint32_t, 3>>& facets) {
    std::set<std::array<double, 3>> v;
    for (const auto& f : facets)
      for (auto i : f) v.insert({pts[i].x(), pts[i].y(), pts[i].z()});
    return v;
  };
  const int rounds = test::scaled(40, 8);
  for (int round = 0; round < rounds; ++round) {
    const std::size_t n = 4 + rng() % 3000;
    std::vector<Vec3> cube, sphere, grid, dup, flat, thin;
    for (std::size_t i = 0; i < n; ++i) {
      cube.emplace_back(u(rng), u(rng), u(rng));
      // Nearly flat: heights of 1e-13, so that the doubles' error bound leaves signs to CGAL.
      thin.emplace_back(1000 + u(rng), 1000 + u(rng), 1e-13 * u(rng));
      sphere.push_back(Vec3(g(rng), g(rng), g(rng)).normalized() * 1000);
      grid.emplace_back(double(rng() % 5), double(rng() % 4), double(rng() % 3));
      flat.emplace_back(u(rng), u(rng), 0.0);
    }
    flat.emplace_back(0.1, 0.2, 0.5);
    dup = cube;
    for (std::size_t i = 0; i < n; ++i) dup.push_back(cube[rng() % n]);
    const std::string at = " (round " + std::to_string(round) + ", " + std::to_string(n) + " points)";
    for (const auto& [name, pts, general] : {std::tuple{"cube", &cube, true}, std::tuple{"sphere", &sphere, true},
                                             std::tuple{"thin", &thin, true},
                                             std::tuple{"grid", &grid, false}, std::tuple{"duplicates", &dup, false},
                                             std::tuple{"flat", &flat, false}}) {
      const auto ours = freespace::convexHullFacets(*pts), cgal = freespace::convexHullFacetsCgal(*pts);
      const std::string what = name + at;
      const double v = checkHull(*pts, ours, what);
      EXPECT_NEAR(v, checkHull(*pts, cgal, what + " (CGAL)"), 1e-9 * std::max(1.0, std::abs(v))) << what;
      if (general) {
        EXPECT_EQ(canonical(ours), canonical(cgal)) << what;
      } else if (std::string(name) != "grid") {
        EXPECT_EQ(vertexSet(*pts, ours), vertexSet(*pts, cgal)) << what;  // a grid's face points may go either way
      }
    }
  }
}

}  // namespace
}  // namespace mmm
