// mmm-star in-process: ray casting (with refinement), hull (sphere flip + CGAL), and the whole
// stage, at about 1k, 2k, 5k and 10k base rays, on the real scan and a 100 x 100 m world.
// Run: build/release/bench/bench_star
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
#include <map>

#include "freespace/cast_polytope.hpp"
#include "freespace/convex_hull.hpp"
#include "freespace/star_convex_polytope.hpp"
#include "map/map_io.hpp"
#include "world/world.hpp"

#define SIZES ->Arg(1000)->Arg(2000)->Arg(5000)->Arg(10000)->Unit(benchmark::kMillisecond)

namespace {

using namespace mmm;

std::filesystem::path dataDir() {
  if (const char* d = std::getenv("MMM_DATA_DIR"); d && *d) return d;
  return std::filesystem::path(MMM_SOURCE_DIR) / ".." / "shared" / "data";
}

struct Scene {
  map::VoxelGrid grid;
  std::vector<Vec3> poses;
};

const Scene* scene(const std::string& name) {
  static std::map<std::string, Scene> cache;
  if (auto it = cache.find(name); it != cache.end()) return &it->second;
  Scene s;
  if (name == "world100") {
    world::WorldSpec w;
    auto g = world::generateWorld(w);
    s.grid = std::move(g.grid);
    s.poses = {g.start, g.start + Vec3(12, 7, 0), g.start + Vec3(-20, 15, 0), g.start + Vec3(30, -25, 0)};
  } else {
    const auto p = dataDir() / name;
    if (!std::filesystem::exists(p)) return nullptr;
    s.grid = map::loadMap(p.string());
    s.poses = {Vec3(-3, 0, 0.5), Vec3(-6, 2, 0.8), Vec3(0, -2, 0.6), Vec3(-8, -4, 0.5)};
  }
  // Keep the poses that lie in free space.
  std::vector<Vec3> ok;
  for (const auto& p : s.poses)
    if (s.grid.state(p) == map::Occupancy::free) ok.push_back(p);
  s.poses = ok;
  return &(cache[name] = std::move(s));
}

freespace::StarOptions optionsFor(int rays) {
  freespace::StarOptions o;
  // rings x rays_h x rays_v ~ rays, with 3 rings and about 14 azimuths per height.
  o.rays_v = rays <= 1000 ? 5 : rays <= 2000 ? 7 : rays <= 5000 ? 12 : 16;
  o.rays_h = rays / (3 * o.rays_v);
  return o;
}

void BM_Cast(benchmark::State& st, const std::string& name) {
  const Scene* s = scene(name);
  if (!s || s->poses.empty()) return st.SkipWithError("missing map or free pose");
  const auto o = optionsFor(int(st.range(0)));
  std::size_t i = 0, rays = 0;
  for (auto _ : st) {
    auto rec = freespace::castPolytope(s->grid, name, s->poses[i++ % s->poses.size()], 0, o, {});
    rays += rec.rayCount();
    benchmark::DoNotOptimize(rec.range.data());
  }
  st.counters["rays"] = double(rays) / double(st.iterations());
}

void BM_Hull(benchmark::State& st, const std::string& name) {
  const Scene* s = scene(name);
  if (!s || s->poses.empty()) return st.SkipWithError("missing map or free pose");
  const auto o = optionsFor(int(st.range(0)));
  std::vector<formats::PolytopeRecord> recs;
  for (const auto& p : s->poses) recs.push_back(freespace::castPolytope(s->grid, name, p, 0, o, {}));
  std::size_t i = 0, facets = 0;
  for (auto _ : st) {
    auto poly = freespace::buildPolytope(recs[i++ % recs.size()]);
    facets += poly.facets.size();
    benchmark::DoNotOptimize(poly.facets.data());
  }
  st.counters["facets"] = double(facets) / double(st.iterations());
}

// The hull alone on the flipped points: ours, CGAL's and Qhull, side by side.
enum class Backend { ours, cgal, qhull };
void BM_HullOnly(benchmark::State& st, const std::string& name, Backend backend, double jitter) {
  const Scene* s = scene(name);
  if (!s || s->poses.empty()) return st.SkipWithError("missing map or free pose");
  const auto o = optionsFor(int(st.range(0)));
  const auto rec = freespace::castPolytope(s->grid, name, s->poses[0], 0, o, {});
  const auto offsets = formats::sampleOffsets(rec);
  std::vector<Vec3> flipped;
  for (std::size_t i = 0; i < offsets.size(); ++i)
    flipped.push_back(offsets[i].normalized() *
                      (2 * 100.0 * o.range - rec.range[i] * rec.quantum - jitter * double((i * 2654435761u) % 1000) / 1000));
  flipped.push_back(Vec3::Zero());
  for (auto _ : st) {
    auto f = backend == Backend::qhull  ? freespace::convexHullFacetsQhull(flipped)
             : backend == Backend::cgal ? freespace::convexHullFacetsCgal(flipped)
                                        : freespace::convexHullFacets(flipped);
    benchmark::DoNotOptimize(f.data());
  }
  st.counters["points"] = double(flipped.size());
}
const std::string kFr078 = "fr_078_tidyup.bt";
BENCHMARK_CAPTURE(BM_HullOnly, ours_fr078, kFr078, Backend::ours, 0.0) SIZES;
BENCHMARK_CAPTURE(BM_HullOnly, cgal_fr078, kFr078, Backend::cgal, 0.0) SIZES;
BENCHMARK_CAPTURE(BM_HullOnly, qhull_fr078, kFr078, Backend::qhull, 0.0) SIZES;
BENCHMARK_CAPTURE(BM_HullOnly, ours_jitter_fr078, kFr078, Backend::ours, 1e-4) SIZES;
BENCHMARK_CAPTURE(BM_HullOnly, cgal_jitter_fr078, kFr078, Backend::cgal, 1e-4) SIZES;
BENCHMARK_CAPTURE(BM_HullOnly, qhull_jitter_fr078, kFr078, Backend::qhull, 1e-4) SIZES;

void BM_Total(benchmark::State& st, const std::string& name) {
  const Scene* s = scene(name);
  if (!s || s->poses.empty()) return st.SkipWithError("missing map or free pose");
  const auto o = optionsFor(int(st.range(0)));
  std::size_t i = 0, rays = 0;
  // What mmm-star does per pose: cast (with the safety rounds) and keep the mesh it built.
  for (auto _ : st) {
    freespace::StarConvexPolytope poly;
    freespace::castPolytope(s->grid, name, s->poses[i++ % s->poses.size()], 0, o, {}, nullptr, &poly);
    rays += poly.record.rayCount();
    benchmark::DoNotOptimize(poly.facets.data());
  }
  st.counters["rays"] = double(rays) / double(st.iterations());  // in the record: base, refinement and safety rays
}

BENCHMARK_CAPTURE(BM_Cast, fr078, std::string("fr_078_tidyup.bt")) SIZES;
BENCHMARK_CAPTURE(BM_Hull, fr078, std::string("fr_078_tidyup.bt")) SIZES;
BENCHMARK_CAPTURE(BM_Total, fr078, std::string("fr_078_tidyup.bt")) SIZES;
BENCHMARK_CAPTURE(BM_Cast, world100, std::string("world100")) SIZES;
BENCHMARK_CAPTURE(BM_Hull, world100, std::string("world100")) SIZES;
BENCHMARK_CAPTURE(BM_Total, world100, std::string("world100")) SIZES;

}  // namespace

BENCHMARK_MAIN();
