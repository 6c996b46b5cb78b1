// Ray casting on the voxel grid: rays/s and voxel steps/s on the real scan and a surface map,
// plus the map load itself. Run: build/release/bench/bench_raycast
// Data from ../shared/data (or $MMM_DATA_DIR); a map that is missing is reported and skipped.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
#include <random>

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

// Rays of `length` metres from random free voxels in random directions.
void BM_CastRays(benchmark::State& state, const std::string& name, double length) {
  const map::VoxelGrid* g = gridFor(name);
  if (!g) {
    state.SkipWithError(("missing " + name).c_str());
    return;
  }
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
BENCHMARK_CAPTURE(BM_LoadMap, fr078, std::string("fr_078_tidyup.bt"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_LoadMap, office, std::string("office_surface.pcd"))->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
