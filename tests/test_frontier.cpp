// The Environment Library (issue 4): MeshTable against brute force and CGAL, the surviving
// frontier set over random trajectories against a brute-force test and CGAL's
// Side_of_triangle_mesh, order independence, the pillar's shadow, and bad library files.
#include <gtest/gtest.h>

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Side_of_triangle_mesh.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/squared_distance_3.h>

#include <algorithm>
#include <map>
#include <random>
#include <set>

#include "core/error.hpp"
#include "formats/container.hpp"
#include "freespace/cast_polytope.hpp"
#include "frontier/environment_library.hpp"
#include "frontier/frontier_rule.hpp"
#include "frontier/mesh_table.hpp"
#include "library_files.hpp"
#include "scenes.hpp"

namespace mmm {
namespace {

using freespace::StarConvexPolytope;
using frontier::EnvironmentLibrary;
using frontier::MeshTable;
using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Mesh = CGAL::Surface_mesh<K::Point_3>;

using test::expectRefusedPatched;
using test::testOptions;
using test::trajectory;

// CGAL's view of a polytope: its surface mesh and an inside test over it.
struct CgalPolytope {
  Mesh mesh;
  std::unique_ptr<CGAL::Side_of_triangle_mesh<Mesh, K>> side;
  std::vector<K::Triangle_3> triangles;
  explicit CgalPolytope(const StarConvexPolytope& p) {
    std::vector<Mesh::Vertex_index> v;
    for (const auto& x : p.vertices) v.push_back(mesh.add_vertex(K::Point_3(x.x(), x.y(), x.z())));
    for (const auto& f : p.facets) {
      mesh.add_face(v[f[0]], v[f[1]], v[f[2]]);
      triangles.emplace_back(mesh.point(v[f[0]]), mesh.point(v[f[1]]), mesh.point(v[f[2]]));
    }
    side = std::make_unique<CGAL::Side_of_triangle_mesh<Mesh, K>>(mesh);
  }
  bool inside(const Vec3& x) const { return (*side)(K::Point_3(x.x(), x.y(), x.z())) == CGAL::ON_BOUNDED_SIDE; }
  double distance(const Vec3& x) const {
    double d2 = std::numeric_limits<double>::infinity();
    const K::Point_3 q(x.x(), x.y(), x.z());
    for (const auto& t : triangles) d2 = std::min(d2, CGAL::to_double(CGAL::squared_distance(q, t)));
    return std::sqrt(d2);
  }
};

// Query points that probe a polytope's hard places: uniform in its bounding box, just inside and
// just outside facet centres, vertices, edge mid-points and points just inside them, the origin,
// cube-map edges and corners.
std::vector<Vec3> probePoints(const StarConvexPolytope& p, std::mt19937_64& rng, std::size_t n_uniform) {
  std::vector<Vec3> out;
  Box3 box;
  for (const auto& v : p.vertices) box.extend(v);
  std::uniform_real_distribution<double> u(0, 1);
  for (std::size_t i = 0; i < n_uniform; ++i)
    out.push_back(box.min + (box.max - box.min).cwiseProduct(Vec3(u(rng), u(rng), u(rng))));
  for (std::size_t i = 0; i < p.facets.size(); i += 3) {
    const auto& f = p.facets[i];
    const Vec3 c = (p.vertices[f[0]] + p.vertices[f[1]] + p.vertices[f[2]]) / 3.0;
    const Vec3 toward = (p.origin - c).normalized();
    for (double s : {-1e-6, -1e-9, 0.0, 1e-9, 1e-6, 1e-3}) out.push_back(c + s * toward);
    out.push_back((p.vertices[f[0]] + p.vertices[f[1]]) / 2.0);
    // On the cone plane between two facets, about kInsideMargin inside: the two facets' planes can
    // disagree there, and an answer taken from one facet alone would be wrong.
    const Vec3 m = (p.vertices[f[0]] + p.vertices[f[1]]) / 2.0 - p.origin;
    if (m.norm() > 1e-3)
      for (double s : {0.5e-9, 1e-9, 1.5e-9, 2e-9, 4e-9}) out.push_back(p.origin + m * (1 - s / m.norm()));
    out.push_back(p.vertices[f[0]]);
    // Straight above and below a vertex: the floor's and the ceiling's vertices among them, where
    // a test of the polytope's height range (the library's) decides before any MeshTable.
    for (double s : {-1e-3, -1e-6, -1e-9, 1e-9, 1e-6, 1e-3}) out.push_back(p.vertices[f[0]] + Vec3(0, 0, s));
  }
  // The lowest and highest vertex, and points uniform in a box 0.2 m taller than the polytope at each end.
  for (const auto& v : p.vertices)
    if (v.z() == box.min.z() || v.z() == box.max.z())
      for (double s : {-1e-3, -1e-6, -1e-7, -1e-9, 0.0, 1e-9, 1e-7, 1e-6, 1e-3}) out.push_back(v + Vec3(0, 0, s));
  for (std::size_t i = 0; i < n_uniform / 4; ++i)
    out.push_back(box.min - Vec3(0, 0, 0.2) + (box.max - box.min + Vec3(0, 0, 0.4)).cwiseProduct(Vec3(u(rng), u(rng), u(rng))));
  out.push_back(p.origin);
  for (int sx : {-1, 0, 1})
    for (int sy : {-1, 0, 1})
      for (int sz : {-1, 0, 1})
        for (double r : {0.5, 2.0, 5.0})
          if (sx || sy || sz) out.push_back(p.origin + r * Vec3(sx, sy, sz).normalized());
  return out;
}

std::vector<StarConvexPolytope> scenePolytopes(const test::Scene& sc, std::size_t n) {
  std::vector<StarConvexPolytope> out;
  std::uint32_t seq = 0;
  for (const auto& pose : sc.poses) {
    if (out.size() >= n) break;
    const auto rec = freespace::castPolytope(sc.grid, sc.name, pose, 0.2, testOptions(), {3, seq++, 0.0});
    out.push_back(freespace::buildPolytope(rec));
  }
  return out;
}

TEST(MeshTable, EqualsBruteForceAtEveryResolution) {
  std::mt19937_64 rng(5);
  std::size_t queries = 0, inside = 0;
  for (const auto& sc : test::scenes())
    for (const auto& p : scenePolytopes(sc, test::testScale() < 1 ? 1 : 2)) {  // (the sanitizer pass: one a scene)
      const auto points = probePoints(p, rng, std::size_t(test::scaled(3000, 300)));
      std::vector<char> want;  // brute force once per point (the slow side, under ASan above all)
      for (const auto& x : points) want.push_back(frontier::insideByBruteForce(p, x));
      for (int res : {0, 1, 3, 64}) {
        const MeshTable t(p, res);
        for (std::size_t i = 0; i < points.size(); ++i) {
          const Vec3& x = points[i];
          ASSERT_EQ(t.contains(x), bool(want[i])) << sc.name << " res " << res << " at " << x.transpose() << " (origin "
                                                  << p.origin.transpose() << ", cell " << t.cellOf(x - p.origin) << ")";
          ++queries;
          inside += want[i];
        }
      }
    }
  std::cout << queries << " queries, " << inside << " inside\n";
  EXPECT_GT(inside, queries / 10);
  EXPECT_LT(inside, queries * 9 / 10);
}

// A seen space's table takes its polytope's cells and entries (the same cones) and computes only the
// radii; its answers must be the seen mesh's by brute force, also where the two meshes differ (between
// the polytope's surface and the seen one's), and where the cones are not the same after all it must
// build afresh.
TEST(MeshTable, ASeenSpaceTableFromThePolytopesCellsEqualsBruteForce) {
  std::mt19937_64 rng(7);
  std::size_t queries = 0, between = 0, fresh = 0;
  // Where the brute force's own cone tests leave a gap: along a vertex's direction, which rounding
  // may put outside every cone through that vertex (the planes through a line, computed, miss it by
  // 1e-16 rad); a MeshTable's radii fill such a gap. A point 1 m inside the seen mesh along one of
  // the polytope's vertices (they are probe points) shows it, and so does a fresh table.
  std::size_t gaps = 0;
  auto onAVertexDirection = [](const StarConvexPolytope& p, const Vec3& x) {
    const Vec3 d = (x - p.origin).normalized();
    for (const auto& v : p.vertices)
      if (v != p.origin && d.cross((v - p.origin).normalized()).norm() < 1e-12) return true;
    return false;
  };
  auto expectBruteForce = [&](const StarConvexPolytope& p, const MeshTable& t, const std::vector<Vec3>& points,
                              const std::string& what) {
    for (const auto& x : points) {
      ++queries;
      if (t.contains(x) == frontier::insideByBruteForce(p, x)) continue;
      ASSERT_TRUE(onAVertexDirection(p, x)) << what << " at " << x.transpose();
      EXPECT_TRUE(t.contains(x)) << what << " at " << x.transpose() << ": a gap filled the other way";
      ++gaps;
    }
  };
  for (const auto& sc : test::scenes())
    for (const auto& p : scenePolytopes(sc, 1)) {
      const MeshTable plain(p);
      for (double margin : {0.25, 1.0}) {
        const StarConvexPolytope seen = freespace::seenPolytope(p, margin);
        const MeshTable t(seen, plain);
        EXPECT_EQ(t.entryCount(), plain.entryCount()) << sc.name << ": the cells were not taken over";
        auto points = probePoints(seen, rng, std::size_t(test::scaled(2000, 200)));
        for (const auto& x : probePoints(p, rng, 0)) points.push_back(x);  // the polytope's own surface
        for (const auto& x : points) between += !frontier::insideByBruteForce(p, x) && frontier::insideByBruteForce(seen, x);
        expectBruteForce(seen, t, points, sc.name + " margin " + std::to_string(margin));
      }
      // Not the same cones: the polytope turned by 0.05 rad about its origin (every vertex off its
      // direction), and one vertex at the origin (its facets have no volume there and have it in p).
      for (int k = 0; k < 2; ++k) {
        StarConvexPolytope other = p;
        if (k == 0) {
          const Eigen::Matrix3d turn = Eigen::AngleAxisd(0.05, Vec3::UnitZ()).toRotationMatrix();
          for (auto& x : other.vertices) x = p.origin + turn * (x - p.origin);
        } else {
          other.vertices[p.facets[p.facets.size() / 2][0]] = p.origin;
        }
        const MeshTable base(other);
        const MeshTable t(p, base);
        ++fresh;
        EXPECT_EQ(t.entryCount(), MeshTable(p, base.resolution()).entryCount()) << sc.name << " case " << k;
        expectBruteForce(p, t, probePoints(p, rng, std::size_t(test::scaled(1000, 100))), sc.name + " case " + std::to_string(k));
      }
    }
  std::cout << queries << " queries, " << between << " between a polytope's surface and its seen space's, " << fresh
            << " tables built afresh, " << gaps << " in the brute force's gaps along a vertex's direction\n";
  EXPECT_GT(between, queries / 50);  // a table that kept the polytope's radii would fail there
  EXPECT_LT(gaps, queries / 1000);
}

TEST(MeshTable, AgreesWithCgalExceptWithinOneMicrometreOfTheSurface) {
  std::mt19937_64 rng(6);
  std::size_t near = 0, total = 0;
  for (const auto& sc : test::scenes())
    for (const auto& p : scenePolytopes(sc, 1)) {
      const MeshTable t(p);
      const CgalPolytope c(p);
      for (const auto& x : probePoints(p, rng, 3000)) {
        ++total;
        if (t.contains(x) == c.inside(x)) continue;
        ++near;
        EXPECT_LT(c.distance(x), 1e-6) << sc.name << " at " << x.transpose();
      }
    }
  std::cout << near << " of " << total << " points disagree, all within 1e-6 m of the surface\n";
}

TEST(MeshTable, CellsListFewFacets) {
  const auto ps = scenePolytopes(test::scenes()[0], 1);
  const MeshTable t(ps[0]);
  const double per_cell = double(t.entryCount()) / double(t.cellCount());
  std::cout << ps[0].facets.size() << " facets, " << t.cellCount() << " cells, " << per_cell << " facets per cell\n";
  // A query tests the facets of one cell: under 1% of what brute force tests.
  EXPECT_LT(per_cell, double(ps[0].facets.size()) / 100.0);
  EXPECT_GE(t.entryCount(), ps[0].facets.size() / 2);  // every facet with volume is somewhere
}

// --- The library over random trajectories ---------------------------------------------------

using Key = std::tuple<std::uint32_t, std::uint32_t, std::uint32_t>;

std::set<Key> keysOf(const std::vector<frontier::FrontierFacet>& fs) {
  std::set<Key> s;
  for (const auto& f : fs) s.emplace(f.robot, f.sequence, f.facet);
  return s;
}

// A polytope's seen space the long way: the mesh rebuilt from the record, then every obstacle vertex
// moved out along the line from the origin through it (not along the ray's sampled direction, as
// seenPolytope does; the two agree but for rounding) by `margin`. A ray cut to zero length has no
// such line: its vertex is then put on its sampled direction.
freespace::StarConvexPolytope brutalSeen(const formats::PolytopeRecord& rec, double margin) {
  auto p = freespace::buildPolytope(rec);
  const auto offsets = formats::sampleOffsets(rec);
  for (std::size_t i = 0; i + 1 < p.vertices.size(); ++i) {
    if (!p.obstacle[i]) continue;
    const Vec3 d = p.vertices[i] - p.origin;
    const double r = d.norm();
    p.vertices[i] = p.origin + (r > 0 ? Vec3(d / r) : Vec3(offsets[i].normalized())) * (r + margin);
  }
  return p;
}

class LibraryOnTrajectories : public ::testing::TestWithParam<int> {};

TEST_P(LibraryOnTrajectories, SurvivorsEqualBruteForceAndAgreeWithCgal) {
  const auto& all = test::scenes();
  if (std::size_t(GetParam()) >= all.size()) GTEST_SKIP() << "scene " << GetParam() << " absent (shared data missing)";
  const auto& sc = all[GetParam()];
  std::size_t candidates_total = 0, live_total = 0, cgal_near = 0;
  for (int t = 0; t < test::scaled(7, 2); ++t) {  // 7 trajectories a scene: 56 over the 8 scenes
    const auto recs = trajectory(sc, 1000 * GetParam() + t, 6, std::uint32_t(t % 3));
    ASSERT_GE(recs.size(), 2u) << sc.name;
    EnvironmentLibrary lib(0);
    for (const auto& r : recs) lib.add(r);
    const auto live = keysOf(lib.frontiers());

    // The references test each other polytope's seen space (its obstacle rays lengthened by the
    // rule's seen margin), built here from the record, not taken from the library.
    std::vector<freespace::StarConvexPolytope> seen;
    std::vector<std::unique_ptr<CgalPolytope>> cgal;
    for (std::size_t i = 0; i < lib.size(); ++i) {
      seen.push_back(brutalSeen(lib.record(i), lib.rule().seen_margin));
      cgal.push_back(std::make_unique<CgalPolytope>(seen.back()));
    }
    std::set<Key> want;
    for (std::size_t i = 0; i < lib.size(); ++i) {
      const auto& p = lib.polytope(i);
      const auto kinds = frontier::classifyFacets(p, lib.rule());
      for (std::uint32_t f = 0; f < p.facets.size(); ++f) {
        if (kinds[f] != frontier::FacetKind::frontier) continue;
        ++candidates_total;
        const auto& t3 = p.facets[f];
        const Vec3 c = (p.vertices[t3[0]] + p.vertices[t3[1]] + p.vertices[t3[2]]) / 3.0;
        bool brute = false, by_cgal = false;
        std::vector<std::size_t> cgal_says;
        for (std::size_t j = 0; j < lib.size(); ++j) {
          if (j == i) continue;
          brute = brute || frontier::insideByBruteForce(seen[j], c);
          if (cgal[j]->inside(c)) {
            by_cgal = true;
            cgal_says.push_back(j);
          }
        }
        if (!brute) want.emplace(p.record.robot, p.record.sequence, f);
        if (brute != by_cgal) {
          ++cgal_near;
          double d = std::numeric_limits<double>::infinity();
          for (std::size_t j = 0; j < lib.size(); ++j)
            if (j != i) d = std::min(d, cgal[j]->distance(c));
          EXPECT_LT(d, 1e-6) << sc.name << " trajectory " << t << ": MeshTable and CGAL disagree on " << c.transpose();
        }
      }
    }
    EXPECT_EQ(live, want) << sc.name << " trajectory " << t;
    live_total += live.size();
    // Order-free: reversed, and through a file in the middle, the same canonical bytes.
    EnvironmentLibrary rev(0);
    for (auto it = recs.rbegin(); it != recs.rend(); ++it) rev.add(*it);
    EXPECT_EQ(formats::writeLibraryFile(rev.toFile()), formats::writeLibraryFile(lib.toFile())) << sc.name << " " << t;
  }
  std::cout << sc.name << ": " << candidates_total << " candidate frontiers, " << live_total << " live, " << cgal_near
            << " CGAL disagreements (all within 1e-6 m)\n";
  EXPECT_GT(live_total, 0u);
  EXPECT_LT(live_total, candidates_total);  // deletion did something
}
INSTANTIATE_TEST_SUITE_P(Scenes, LibraryOnTrajectories, ::testing::Range(0, 8));

TEST(Library, AnyOrderAndAnyGroupingGiveTheSameBytes) {
  const auto& sc = test::scenes()[0];
  auto recs = trajectory(sc, 77, 7, 1);
  const auto more = trajectory(sc, 78, 5, 2);
  recs.insert(recs.end(), more.begin(), more.end());
  ASSERT_GE(recs.size(), 8u);
  EnvironmentLibrary ref(4);
  for (const auto& r : recs) ref.add(r);
  const Bytes want = formats::writeLibraryFile(ref.toFile());
  std::mt19937_64 rng(3);
  for (int trial = 0; trial < 4; ++trial) {
    auto order = recs;
    std::shuffle(order.begin(), order.end(), rng);
    // Part in memory, then through the file format, then the rest (what one mmm-frontier call a
    // polytope does).
    EnvironmentLibrary a(4);
    const std::size_t half = order.size() / 2;
    for (std::size_t i = 0; i < half; ++i) a.add(order[i]);
    const Bytes mid = formats::writeLibraryFile(a.toFile());
    auto b = EnvironmentLibrary::fromFile(formats::readLibraryFile(formats::parseContainer(mid, "mid"), "mid"), "mid");
    for (std::size_t i = half; i < order.size(); ++i) b.add(order[i]);
    EXPECT_EQ(formats::writeLibraryFile(b.toFile()), want) << "trial " << trial;
  }
  // Adding everything again changes nothing.
  for (const auto& r : recs) EXPECT_TRUE(ref.add(r).duplicate);
  EXPECT_EQ(formats::writeLibraryFile(ref.toFile()), want);
  // A format 1.0 library (no FRNT) has its frontiers computed from the polytopes: the same set.
  auto old = ref.toFile();
  old.frontiers.clear();
  old.has_frontiers = false;
  const auto recomputed = EnvironmentLibrary::fromFile(old, "old");
  EXPECT_EQ(recomputed.frontiers(), ref.frontiers());
  // Polytopes in any order in memory: the same canonical content; the same polytope twice: refused.
  auto reversed = ref.toFile();
  std::reverse(reversed.polytopes.begin(), reversed.polytopes.end());
  EXPECT_EQ(formats::writeLibraryFile(EnvironmentLibrary::fromFile(reversed, "reversed").toFile()), want);
  auto twice = ref.toFile();
  twice.polytopes.push_back(twice.polytopes[1]);
  try {
    EnvironmentLibrary::fromFile(twice, "twice.mmm");
    ADD_FAILURE() << "a library holding one polytope twice was read";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("twice.mmm"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("second polytope"), std::string::npos) << e.what();
  }
}

TEST(Library, ContainsMatchesBruteForce) {
  const auto& sc = test::scenes()[1];
  EnvironmentLibrary lib(0);
  for (const auto& r : trajectory(sc, 5, 6, 0)) lib.add(r);
  std::mt19937_64 rng(8);
  std::size_t inside = 0, n = 0, differs = 0;
  for (std::size_t i = 0; i < lib.size(); ++i)
    for (const auto& x : probePoints(lib.polytope(i), rng, std::size_t(test::scaled(500, 50)))) {
      const bool want = lib.containsByBruteForce(x);
      ASSERT_EQ(lib.contains(x), want) << x.transpose();
      inside += want;
      ++n;
      // Leaving out the polytope probed, or another (what recomputing a file's frontiers asks).
      for (const std::size_t j : {i, (i + 1) % lib.size()}) {
        const auto except = std::make_pair(lib.record(j).robot, lib.record(j).sequence);
        const bool want_except = lib.containsByBruteForce(x, except);
        ASSERT_EQ(lib.contains(x, except), want_except) << x.transpose() << " without polytope " << j;
        differs += want_except != want;
      }
    }
  EXPECT_GT(inside, 0u);
  EXPECT_LT(inside, n);
  EXPECT_GT(differs, n / 20) << "leaving a polytope out rarely changed the answer: the probes miss that case";
}

// The k-d tree queries over origins the planners use: polytopesNear finds every polytope within its
// own radius (plus the margin) of a point, originWithin whether any origin lies within a radius (on
// the boundary too), both against a scan of every polytope.
TEST(Library, OriginQueriesMatchAScanOfEveryPolytope) {
  const auto& sc = test::scenes()[1];
  EnvironmentLibrary lib(0);
  for (const auto& r : trajectory(sc, 5, 6, 0)) lib.add(r);
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> u(-1, 1);
  std::size_t near = 0, within = 0;
  for (int k = 0; k < 2000; ++k) {
    const Vec3 c = lib.record(std::size_t(k) % lib.size()).origin;
    const Vec3 x = c + Vec3(u(rng), u(rng), 0.2 * u(rng)) * (k % 3 == 0 ? 2.0 : 12.0);
    const double extra = k % 2 ? 1e-6 : 0.5;
    std::vector<std::size_t> want;
    for (std::size_t i = 0; i < lib.size(); ++i) {
      double reach = 0;
      for (auto q : lib.record(i).range) reach = std::max(reach, double(q) * lib.record(i).quantum);
      if ((lib.record(i).origin - x).norm() <= reach + extra) want.push_back(i);
    }
    auto got = lib.polytopesNear(x, extra);
    std::sort(got.begin(), got.end());
    ASSERT_EQ(got, want) << "at " << x.transpose();
    near += want.size();
    // A radius exactly an origin's distance (the boundary), and one a little short of it.
    const double d = (c - x).norm(), r = k % 4 == 0 ? d : k % 4 == 1 ? std::nextafter(d, 0.0) : 3 * std::abs(u(rng));
    bool any = false;
    for (std::size_t i = 0; i < lib.size(); ++i) any = any || (lib.record(i).origin - x).norm() <= r;
    ASSERT_EQ(lib.originWithin(x, r), any) << "at " << x.transpose() << ", radius " << r;
    within += any;
  }
  EXPECT_GT(near, 2000u);
  EXPECT_GT(within, 200u);
  EXPECT_LT(within, 1900u);
}

// The query cache refines a 1 m cell into 12.5 cm sub-cells once it has been asked often: every
// point of a refined cell, sub-cell centres and corners included (and 1e-9 m either side of the
// sub-cell faces), still gets the brute-force answer; so does it after a new polytope reaches the
// cell (which undoes the refinement until the cell is asked often again).
TEST(Library, RefinedCellsMatchBruteForce) {
  const auto& sc = test::scenes()[1];
  const auto recs = trajectory(sc, 5, 6, 0);
  EnvironmentLibrary lib(0);
  for (std::size_t i = 0; i + 1 < recs.size(); ++i) lib.add(recs[i]);
  // Cells on the surfaces: those of every 97th facet centre of each polytope.
  std::vector<Vec3> corners;
  for (std::size_t i = 0; i < lib.size(); ++i) {
    const auto& p = lib.polytope(i);
    for (std::size_t f = 0; f < p.facets.size(); f += 97) {
      const Vec3 c = (p.vertices[p.facets[f][0]] + p.vertices[p.facets[f][1]] + p.vertices[p.facets[f][2]]) / 3.0;
      corners.push_back(c.array().floor().matrix());
    }
  }
  std::sort(corners.begin(), corners.end(), [](const Vec3& a, const Vec3& b) {
    return std::lexicographical_compare(a.data(), a.data() + 3, b.data(), b.data() + 3);
  });
  corners.erase(std::unique(corners.begin(), corners.end()), corners.end());
  std::mt19937_64 rng(3);
  std::shuffle(corners.begin(), corners.end(), rng);
  corners.resize(std::min<std::size_t>(corners.size(), std::size_t(test::scaled(12, 3))));
  // Per cell: a grid of 17^3 points on the sub-cells' corners and centres, then random points.
  auto cellPoints = [&](const Vec3& lo) {
    std::vector<Vec3> out;
    std::uniform_real_distribution<double> u(0, 1);
    for (int k = 0; k <= 16; ++k)
      for (int j = 0; j <= 16; ++j)
        for (int i = 0; i <= 16; i += (k % 2 || j % 2) ? 1 : 2) out.push_back(lo + Vec3(i, j, k) / 16.0);
    for (int n = 0; n < 300; ++n) {
      Vec3 x = lo + Vec3(u(rng), u(rng), u(rng));
      out.push_back(x);
      // Just either side of a sub-cell face.
      const double face = std::round(x.x() * 8) / 8;
      out.push_back(Vec3(face - 1e-9, x.y(), x.z()));
      out.push_back(Vec3(face + 1e-9, x.y(), x.z()));
    }
    return out;
  };
  std::size_t inside = 0, n = 0;
  auto check = [&](const char* when) {
    for (const Vec3& lo : corners)
      for (const Vec3& x : cellPoints(lo)) {
        const bool want = lib.containsByBruteForce(x);
        ASSERT_EQ(lib.contains(x), want) << when << " at " << x.transpose();
        inside += want;
        ++n;
      }
  };
  check("before the last polytope");
  const std::size_t refined = lib.refinedCells();
  EXPECT_GE(refined, corners.size() / 2) << "the cells asked thousands of times were not refined";
  lib.add(recs.back());
  EXPECT_LT(lib.refinedCells(), refined) << "the last polytope changed no refined cell: the test misses the undoing";
  check("after the last polytope");
  EXPECT_GT(inside, n / 10);
  EXPECT_LT(inside, n - n / 10);
}

// A pillar in front of a wall: the first polytope's facets from the pillar's edges to the wall
// behind have obstacle vertices only, yet bound the pillar's unseen shadow; they are frontiers
// (the paper's rule would drop them) until a polytope that sees behind the pillar deletes them.
TEST(Library, PillarShadowStaysFrontierUntilSeenBehind) {
  map::VoxelGrid g(Vec3(-3, -8, 0), 0.1, map::Index3(130, 160, 30), map::Occupancy::free);
  auto box = [&](Vec3 lo, Vec3 hi) {
    for (int k = 0; k < g.dims().z(); ++k)
      for (int j = 0; j < g.dims().y(); ++j)
        for (int i = 0; i < g.dims().x(); ++i) {
          const map::Index3 ix(i, j, k);
          const Vec3 c = g.centre(ix);
          if ((c.array() >= lo.array()).all() && (c.array() <= hi.array()).all()) g.set(ix, map::Occupancy::occupied);
        }
  };
  box(Vec3(9, -8, 0), Vec3(9.5, 8, 3));      // the wall
  box(Vec3(5, -0.5, 0), Vec3(6, 0.5, 3));    // the pillar
  // Behind the pillar, within 0.5 m of the robots' height (the second robot's 30-degree field of
  // view sees all of it).
  auto inShadow = [](const Vec3& c) {
    return c.x() > 5.5 && c.x() < 8.8 && std::abs(c.y()) < 1.6 && std::abs(c.z() - 1.5) < 0.5;
  };

  freespace::StarOptions o;  // the defaults mmm-star uses
  const auto r1 = freespace::castPolytope(g, "pillar-world", Vec3(0, 0, 1.5), 0, o, {0, 0, 0});
  EnvironmentLibrary lib(0);
  lib.add(r1);
  std::size_t shadow = 0, shadow_all_obstacle = 0;
  const auto& p1 = lib.polytope(0);
  for (const auto& f : lib.frontiers()) {
    if (!inShadow(f.centre)) continue;
    ++shadow;
    const auto& t = p1.facets[f.facet];
    shadow_all_obstacle += p1.obstacle[t[0]] && p1.obstacle[t[1]] && p1.obstacle[t[2]];
  }
  std::cout << shadow << " frontier facets in the pillar's shadow, " << shadow_all_obstacle << " with obstacle vertices only\n";
  EXPECT_GT(shadow_all_obstacle, 0u);

  const auto r2 = freespace::castPolytope(g, "pillar-world", Vec3(7.5, 3.5, 1.5), 0, o, {0, 1, 1});
  const auto res = lib.add(r2);
  EXPECT_GE(res.deleted, shadow);
  for (const auto& f : lib.frontiers()) EXPECT_FALSE(inShadow(f.centre)) << f.centre.transpose() << " still a frontier";
}

// A wall seen edge-on leaves frontier facets along it: the rays stop two voxels short of the wall,
// which along a grazing ray is only millimetres from it, closer than a polytope facing the wall
// ever reaches. Deletion by seen space (the obstacle rays lengthened by that margin) removes them
// once a polytope faces that stretch of wall; deletion by the polytopes alone left them for good.
TEST(Library, WallSeenEdgeOnIsNoFrontierOnceFaced) {
  map::VoxelGrid g(Vec3(-3, -4, 0), 0.1, map::Index3(260, 60, 30), map::Occupancy::free);
  for (int k = 0; k < g.dims().z(); ++k)
    for (int j = 0; j < g.dims().y(); ++j)
      for (int i = 0; i < g.dims().x(); ++i) {
        const map::Index3 ix(i, j, k);
        if (g.centre(ix).y() > 1.0) g.set(ix, map::Occupancy::occupied);  // the wall, from y = 1 m
      }
  // Facets along the wall (within 0.35 m of it) on the stretch the second polytope faces, within its
  // vertical field of view (+-15 degrees: +-0.27 m on the wall 1 m away).
  auto alongFacedWall = [](const Vec3& c) { return c.y() > 0.65 && c.x() > 5.5 && c.x() < 9 && std::abs(c.z() - 1.5) < 0.2; };
  freespace::StarOptions o;  // mmm-star's defaults: rays stop 0.2 m short
  const auto along = freespace::castPolytope(g, "wall-world", Vec3(0, 0, 1.5), 0, o, {0, 0, 0});
  const auto facing = freespace::castPolytope(g, "wall-world", Vec3(7, 0, 1.5), 0, o, {0, 1, 1});
  frontier::FrontierRule polytopes_only;
  polytopes_only.seen_margin = 0;
  std::size_t edge_on = 0;
  for (const frontier::FrontierRule& rule : {frontier::FrontierRule{}, polytopes_only}) {
    EnvironmentLibrary lib(0, std::nullopt, rule);
    lib.add(along);
    std::size_t before = 0;
    for (const auto& f : lib.frontiers()) before += alongFacedWall(f.centre);
    lib.add(facing);
    std::size_t after = 0;
    for (const auto& f : lib.frontiers()) after += f.robot == 0 && f.sequence == 0 && alongFacedWall(f.centre);
    if (rule.seen_margin > 0) {
      edge_on = before;
      EXPECT_GT(before, 5u) << "the first polytope sees that stretch of wall edge-on";
      EXPECT_EQ(after, 0u) << "frontiers along a wall a polytope faced";
    } else {
      EXPECT_EQ(before, edge_on);
      EXPECT_GT(after, before / 2) << "the polytopes alone should have kept most of them";
    }
    std::cout << "seen margin " << rule.seen_margin << ": " << before << " frontiers along the wall, " << after
              << " left once it was faced\n";
  }
}

// --- Bad library files -----------------------------------------------------------------------

formats::LibraryFile smallLibrary() {
  EnvironmentLibrary lib(2);
  for (const auto& r : trajectory(test::scenes()[0], 11, 3, 2)) lib.add(r);
  return lib.toFile();
}

using test::expectRefused;

// A robot closer than --margin to a surface cuts rays to zero length: their vertices sit at the robot's
// position, and facets between them have no area and no normal. Those facets touch the robot and are
// no frontiers; before, each was a frontier (a zero normal passed as "seen edge-on") and the library
// written held a frontier normal of length 0, which every reader refuses: 20 of 141 random poses of
// fr_078_tidyup.bt gave a library that mmm-info could not open.
TEST(Library, ARobotAgainstAWallWritesALibraryThatReadsBack) {
  map::VoxelGrid g(Vec3(-2, -2, 0), 0.05, map::Index3(80, 80, 40), map::Occupancy::free);
  for (int k = 0; k < g.dims().z(); ++k)
    for (int j = 0; j < g.dims().y(); ++j)
      for (int i = 40; i < 44; ++i) g.set(map::Index3(i, j, k), map::Occupancy::occupied);  // a wall at x in [0, 0.2)
  freespace::StarOptions o;  // mmm-star's defaults: stop two voxels (0.1 m) short
  for (double gap : {0.03, 0.08, 0.12}) {
    const Vec3 robot(-gap, 0.013, 1.0);
    const auto rec = freespace::castPolytope(g, "wall", robot, 0, o, {0, 0, 0});
    const std::size_t zero = std::size_t(std::count(rec.range.begin(), rec.range.end(), std::uint16_t(0)));
    if (gap < 0.1) {
      EXPECT_GT(zero, 0u) << "gap " << gap << ": the scene must cut rays to zero length";
    }
    EnvironmentLibrary lib(0);
    lib.add(rec);
    const auto& p = lib.polytope(0);
    const auto kinds = frontier::classifyFacets(p, frontier::FrontierRule{});
    for (std::size_t i = 0; i < p.facets.size(); ++i)
      for (auto v : p.facets[i])
        if (p.vertices[v] == p.origin) {
          EXPECT_EQ(kinds[i], frontier::FacetKind::touches_robot) << "facet " << i;
        }
    for (const auto& f : lib.frontiers()) {
      EXPECT_NEAR(Vec3(f.normal[0], f.normal[1], f.normal[2]).norm(), 1.0, 1e-6);
      EXPECT_GT(f.area, 0.f);
    }
    const Bytes file = formats::writeLibraryFile(lib.toFile());
    EXPECT_NO_THROW(formats::readLibraryFile(formats::parseContainer(file, "wall.mmm"), "wall.mmm"))
        << "gap " << gap << ", " << zero << " rays of zero length";
  }
}

TEST(LibraryFile, RefusesInconsistentContent) {
  const auto good = smallLibrary();
  ASSERT_FALSE(good.frontiers.empty());
  auto f = good;
  f.frontiers.back().robot = 99;  // still in canonical order, but names no polytope
  expectRefused(f, "does not hold");
  f = good;
  std::swap(f.frontiers[0], f.frontiers[1]);
  expectRefused(f, "canonical order");
  f = good;
  f.polytopes.push_back(f.polytopes.front());
  expectRefused(f, "second polytope");
  f = good;
  f.versions.front().next_sequence = 1;
  expectRefused(f, "version vector");
  // A normal or centre the reader refuses is refused by the writer first (a bug, exit 70), and the
  // reader refuses such bytes all the same.
  f = good;
  f.frontiers.front().normal = {2.f, 0.f, 0.f};
  try {
    formats::writeLibraryFile(f);
    ADD_FAILURE() << "a frontier normal of length 2 was written";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::software) << e.what();
  }
  const float two[3] = {2.f, 0.f, 0.f};
  expectRefusedPatched(good, 36, Bytes(reinterpret_cast<const std::uint8_t*>(two), reinterpret_cast<const std::uint8_t*>(two) + 12),
                       "frontier normal");
  f = good;
  f.frontiers.front().centre.x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(formats::writeLibraryFile(f), Error);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  expectRefusedPatched(good, 12, Bytes(reinterpret_cast<const std::uint8_t*>(&nan), reinterpret_cast<const std::uint8_t*>(&nan) + 8),
                       "frontier centre");
}

TEST(LibraryFile, HugeFrontierCountRefusedBeforeAllocating) {
  Bytes payload;
  ByteWriter w(payload);
  w.put<std::uint32_t>(1u << 23);  // 8 million records declared, none present
  formats::Chunk ch;
  ch.type = formats::kFrontierChunk;
  ch.payload = payload;
  EXPECT_THROW(formats::decodeFrontiers(ch, "huge.mmm"), DataError);
  Bytes more;
  ByteWriter w2(more);
  w2.put<std::uint32_t>(0xFFFFFFFFu);
  ch.payload = more;
  EXPECT_THROW(formats::decodeFrontiers(ch, "huge.mmm"), DataError);
}

TEST(LibraryFile, FrontierThatDoesNotMatchItsFacetIsFoundWhenRebuilt) {
  auto f = smallLibrary();
  f.frontiers.front().centre.x() += 0.25;
  const Bytes b = formats::writeLibraryFile(f);
  auto lib = EnvironmentLibrary::fromFile(formats::readLibraryFile(formats::parseContainer(b, "t.mmm"), "t.mmm"), "t.mmm");
  std::size_t i = 0;
  while (lib.record(i).robot != f.frontiers.front().robot || lib.record(i).sequence != f.frontiers.front().sequence) ++i;
  EXPECT_THROW(lib.polytope(i), DataError);
}

}  // namespace
}  // namespace mmm
