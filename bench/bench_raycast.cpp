// Ray casting on the voxel grid: rays/s and voxel steps/s on the real scan and a surface map,
// plus the map load itself. Run: build/release/bench/bench_raycast
// Data from ../shared/data (or $MMM_DATA_DIR); a map that is missing is reported and skipped.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
#include <random>

#include "map/cast_rays.hpp"
#include "map/map_io.hpp"
#include "world/world.hpp"

namespace {

using namespace mmm;

std::filesystem::path dataDir() {
  if (const char* d = std::getenv("MMM_DATA_DIR"); d && *d) return d;
  return std::filesystem::path(MMM_SOURCE_DIR) / ".." / "shared" / "data";
}

const map::VoxelGrid* gridFor(const std::string& name) {
  static std::map<std::string, map::VoxelGrid> cache;
  if (auto it = cache.find(name); it != cache.end()) return &it->second;
  if (name == "world-100x100") {
    world::WorldSpec s;
    cache[name] = world::generateWorld(s).grid;
  } else {
    const auto p = dataDir() / name;
    if (!std::filesystem::exists(p)) return nullptr;
    cache[name] = map::loadMap(p.string());
  }
  return &cache[name];
}

// 4,096 rays of `length` metres from random free voxels in random directions.
std::vector<std::pair<Vec3, Vec3>> randomRays(const map::VoxelGrid* g) {
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<std::pair<Vec3, Vec3>> rays;
  const Box3 b = g->bounds();
  while (rays.size() < 4096) {
    Vec3 p;
    for (int a = 0; a < 3; ++a) p[a] = b.min[a] + u(rng) * (b.max[a] - b.min[a]);
    if (g->state(p) != map::Occupancy::free) continue;
    const double phi = 2 * M_PI * u(rng), z = 2 * u(rng) - 1;
    rays.push_back({p, Vec3(std::sqrt(1 - z * z) * std::cos(phi), std::sqrt(1 - z * z) * std::sin(phi), z)});
  }
  return rays;
}

// One ray at a time (VoxelGrid::castRay).
void BM_CastRays(benchmark::State& state, const std::string& name, double length) {
  const map::VoxelGrid* g = gridFor(name);
  if (!g) {
    state.SkipWithError(("missing " + name).c_str());
    return;
  }
  const auto rays = randomRays(g);
  std::size_t i = 0, steps = 0;
  for (auto _ : state) {
    const auto& [p, d] = rays[i++ & 4095];
    const auto h = g->castRay(p, d, length);
    steps += h.steps;
    benchmark::DoNotOptimize(h);
  }
  state.counters["rays/s"] = benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["steps/s"] = benchmark::Counter(double(steps), benchmark::Counter::kIsRate);
  state.counters["steps/ray"] = double(steps) / double(state.iterations());
}

// The same rays in batches of `batch` through map::castRays (four in vector lanes where the CPU
// has AVX2), and through castRaysOneByOne for the side-by-side ratio.
void BM_CastRayBatches(benchmark::State& state, const std::string& name, double length, map::RayLanes lanes) {
  const map::VoxelGrid* g = gridFor(name);
  if (!g) {
    state.SkipWithError(("missing " + name).c_str());
    return;
  }
  const auto rays = randomRays(g);
  std::vector<map::RayQuery> q;
  for (const auto& [p, d] : rays) q.push_back({p, d, length});
  const std::size_t batch = std::size_t(state.range(0));
  std::vector<map::RayHit> hits;
  std::size_t i = 0, steps = 0, n = 0;
  for (auto _ : state) {
    const std::span<const map::RayQuery> part(q.data() + (i++ * batch) % q.size(), batch);
    map::castRays(*g, part, hits, lanes);
    for (const auto& h : hits) steps += h.steps;
    n += batch;
    benchmark::DoNotOptimize(hits.data());
  }
  state.counters["rays/s"] = benchmark::Counter(double(n), benchmark::Counter::kIsRate);
  state.counters["steps/s"] = benchmark::Counter(double(steps), benchmark::Counter::kIsRate);
  if (!map::rayLanesSupported(lanes)) state.SetLabel("not on this CPU: one by one");
}

void BM_LoadMap(benchmark::State& state, const std::string& name) {
  const auto p = dataDir() / name;
  if (!std::filesystem::exists(p)) {
    state.SkipWithError(("missing " + name).c_str());
    return;
  }
  for (auto _ : state) {
    auto g = map::loadMap(p.string());
    benchmark::DoNotOptimize(g.cells().data());
  }
}

BENCHMARK_CAPTURE(BM_CastRays, fr078_10m, std::string("fr_078_tidyup.bt"), 10.0);
BENCHMARK_CAPTURE(BM_CastRays, office_10m, std::string("office_surface.pcd"), 10.0);
BENCHMARK_CAPTURE(BM_CastRays, world100_10m, std::string("world-100x100"), 10.0);
BENCHMARK_CAPTURE(BM_CastRayBatches, fr078_one_by_one, std::string("fr_078_tidyup.bt"), 10.0, map::RayLanes::none)->Arg(256)->Arg(2048);
BENCHMARK_CAPTURE(BM_CastRayBatches, fr078_avx2, std::string("fr_078_tidyup.bt"), 10.0, map::RayLanes::avx2)->Arg(256)->Arg(2048);
BENCHMARK_CAPTURE(BM_CastRayBatches, office_one_by_one, std::string("office_surface.pcd"), 10.0, map::RayLanes::none)->Arg(2048);
BENCHMARK_CAPTURE(BM_CastRayBatches, office_avx2, std::string("office_surface.pcd"), 10.0, map::RayLanes::avx2)->Arg(2048);
BENCHMARK_CAPTURE(BM_CastRayBatches, world100_one_by_one, std::string("world-100x100"), 10.0, map::RayLanes::none)->Arg(2048);
BENCHMARK_CAPTURE(BM_CastRayBatches, world100_avx2, std::string("world-100x100"), 10.0, map::RayLanes::avx2)->Arg(2048);
BENCHMARK_CAPTURE(BM_LoadMap, fr078, std::string("fr_078_tidyup.bt"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_LoadMap, office, std::string("office_surface.pcd"))->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
