// mmm-star's safety over many random poses of one map (issue 3: at least 99.9% of the samples inside
// each polytope free, the rest within one voxel of free space): the test suite checks five poses a
// scene; this checks as many as asked, with any options, and says which poses fall short.
//
// Poses: uniform in the map's bounds (x, y) and the height range given, kept when the map is free
// 0.3 m around them along every axis and diagonal (the tests' rule: tests/safety_check.hpp, as the
// deep-sample rule). Each polytope is sampled uniformly (StarConvexPolytope::sampleInside, seeded by
// its index); a sample that is not free counts as "deep" when no free voxel lies within one voxel of it.
//
// Run: build/release/bench/star_safety MAP [--poses N] [--z LO,HI] [--samples N] [--seed N]
//        [--safety-rounds N] [--refine-depth N] [--explain K]
// --explain K also lists, for the K-th pose kept (from 0), every sample that is not free and the
// facet above it (what the last sessions' notes on short polytopes were made from).
// Prints one line per polytope that falls short (more than 0.1% not free, or any deep sample) and
// the totals; writes no file. Exit status 0; 64 for a bad command line, or the map reader's code
// (65 malformed, 66 cannot open), with the message on stderr.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "core/parse.hpp"
#include "freespace/cast_polytope.hpp"
#include "freespace/star_convex_polytope.hpp"
#include "frontier/mesh_table.hpp"
#include "map/map_io.hpp"
#include "safety_check.hpp"

namespace {

using namespace mmm;

// A whole number in [lo, hi] given to `option`.
int wholeNumber(const std::string& text, const std::string& option, int lo, int hi) {
  const double v = parseNumbers(text, ',', 1, 1, option)[0];
  if (v != double(long(v)) || v < lo || v > hi)
    throw UsageError(option + " " + text + ": a whole number in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  return int(v);
}

// --explain: each of `samples` (inside `poly`) that is not free, with the facet it lies under (the
// one whose tetrahedron with the origin holds it, frontier::insideTetrahedron): its corners' ray
// indices, obstacle flags and ranges, the angles between the corners' rays, and how far under the
// facet the sample lies along its ray from the origin.
void explainSamples(const map::VoxelGrid& grid, const freespace::StarConvexPolytope& poly, const std::vector<Vec3>& samples) {
  auto degrees = [](const Vec3& a, const Vec3& b) { return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * 180 / 3.14159265358979323846; };
  for (const auto& x : samples) {
    if (grid.state(x) == map::Occupancy::free) continue;
    const Vec3 d = x - poly.origin;
    std::printf("  sample %.3f m out, %s%s", d.norm(), map::occupancyName(grid.state(x)), test::withinOneVoxelOfFree(grid, x) ? "" : ", deeper than a voxel");
    for (const auto& f : poly.facets) {
      const Vec3 a = poly.vertices[f[0]] - poly.origin, b = poly.vertices[f[1]] - poly.origin, c = poly.vertices[f[2]] - poly.origin;
      if (!frontier::hasVolume(a, b, c) || !frontier::insideTetrahedron(a, b, c, d)) continue;
      const Vec3 n = (b - a).cross(c - a);
      const double facet = a.dot(n) / d.normalized().dot(n);  // the facet's distance along the sample's ray
      std::printf(": %.3f m under facet %zu,%zu,%zu (obstacle %d%d%d, ranges %.3f %.3f %.3f m, %.1f %.1f %.1f degrees apart)", facet - d.norm(),
                  std::size_t(f[0]), std::size_t(f[1]), std::size_t(f[2]), int(poly.obstacle[f[0]]), int(poly.obstacle[f[1]]),
                  int(poly.obstacle[f[2]]), a.norm(), b.norm(), c.norm(), degrees(a, b), degrees(b, c), degrees(c, a));
      break;
    }
    std::printf("\n");
  }
}

int run(int argc, char** argv) {
  if (argc < 2 || std::string(argv[1]).rfind("--", 0) == 0)
    throw UsageError("usage: star_safety MAP [--poses N] [--z LO,HI] [--samples N] [--seed N] [--safety-rounds N] [--refine-depth N] [--explain K]");
  int poses = 100, samples = 100000, seed = 7, explain = -1;
  double zlo = 0.3, zhi = 1.5;
  freespace::StarOptions o;
  for (int a = 2; a < argc; a += 2) {
    const std::string k = argv[a];
    if (a + 1 >= argc) throw UsageError(k + " needs a value");
    const std::string v = argv[a + 1];
    if (k == "--poses") poses = wholeNumber(v, k, 1, 100000);
    else if (k == "--samples") samples = wholeNumber(v, k, 1, 10000000);
    else if (k == "--seed") seed = wholeNumber(v, k, 0, 1 << 30);
    else if (k == "--explain") explain = wholeNumber(v, k, 0, 100000);
    else if (k == "--safety-rounds") o.safety_rounds = wholeNumber(v, k, 0, 1000);
    else if (k == "--refine-depth") o.refine_depth = wholeNumber(v, k, 0, 12);
    else if (k == "--z") {
      const auto z = parseNumbers(v, ',', 2, 2, k);
      zlo = z[0], zhi = z[1];
      if (!(zhi >= zlo)) throw UsageError("--z " + v + ": LO,HI with LO <= HI");
    } else {
      throw UsageError("unknown option " + k);
    }
  }
  freespace::validateOptions(o);
  const auto grid = map::loadMap(argv[1]);
  const Box3 b = grid.bounds();
  std::mt19937_64 rng{std::uint64_t(seed)};
  std::uniform_real_distribution<double> ux(b.min.x(), b.max.x()), uy(b.min.y(), b.max.y()), uz(zlo, zhi);
  std::size_t kept = 0, not_free = 0, deep_samples = 0, short_polytopes = 0, deep_polytopes = 0;
  for (long tries = 0; kept < std::size_t(poses) && tries < 1000L * poses; ++tries) {
    const Vec3 p(ux(rng), uy(rng), uz(rng));
    if (!test::clearAround(grid, p, 0.3)) continue;
    const auto rec = freespace::castPolytope(grid, argv[1], p, 0, o, {0, std::uint32_t(kept), 0});
    const auto poly = freespace::buildPolytope(rec);
    std::mt19937_64 srng(99 + kept);
    const auto xs = poly.sampleInside(srng, std::size_t(samples));
    const auto [bad, d] = test::sampleSafety(grid, xs);
    const bool over = double(bad) > 1e-3 * samples;
    if (int(kept) == explain) explainSamples(grid, poly, xs);
    if (over || d > 0)
      std::printf("pose %zu (%.17g, %.17g, %.17g): %zu not free, %zu deeper than a voxel, of %d\n", kept, p.x(), p.y(), p.z(), bad, d,
                  samples);
    not_free += bad, deep_samples += d;
    short_polytopes += over;
    deep_polytopes += d > 0;
    ++kept;
  }
  if (kept == 0) throw Error(ExitCode::data, std::string(argv[1]) + ": no pose clear by 0.3 m at heights " + std::to_string(zlo) + " to " +
                                                 std::to_string(zhi));
  std::printf("%zu polytopes, %d samples each: %zu not free (%.4f%%), %zu deeper than a voxel; %zu polytopes above 0.1%% not free, %zu with a deep sample\n",
              kept, samples, not_free, 100.0 * double(not_free) / (double(kept) * samples), deep_samples, short_polytopes,
              deep_polytopes);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const mmm::Error& e) {
    std::fprintf(stderr, "star_safety: %s\n", e.what());
    return int(e.code());
  }
}
