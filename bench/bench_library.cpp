// The Environment Library (issue 4): point-in-library queries, MeshTable against brute force side
// by side, and the update time per added polytope as the library grows to 1,000 polytopes.
// The library is an exploration of the 100 x 100 m world (mmm-world's default) with mmm-star's
// default sampling: each next pose the point of the current polytope, 2 to 4 m away, farthest from
// every pose so far (a greedy explorer), so that the library spreads over the building.
// Run: build/release/bench/bench_library  (the first call casts the 1,000 polytopes: about a minute)
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <map>
#include <random>

#include "freespace/cast_polytope.hpp"
#include "freespace/star_convex_polytope.hpp"
#include "frontier/environment_library.hpp"
#include "frontier/mesh_table.hpp"
#include "world/world.hpp"
#include "exploration.hpp"

namespace {

using namespace mmm;

constexpr std::size_t kPolytopes = 1000;

struct Exploration {
  std::vector<freespace::StarConvexPolytope> polytopes;  // in the order visited
};

const Exploration& exploration() {
  static const Exploration e{bench::greedyExploration(world::generateWorld(world::WorldSpec{}), 0, kPolytopes, 1)};
  return e;
}

// A library of the exploration's first n polytopes, built afresh.
frontier::EnvironmentLibrary buildLibrary(std::size_t n) {
  frontier::EnvironmentLibrary lib(0);
  for (std::size_t i = 0; i < n; ++i) lib.add(exploration().polytopes[i]);
  return lib;
}

// The same, built once and kept (its cells refined by the queries that use it).
const frontier::EnvironmentLibrary& library(std::size_t n) {
  static std::map<std::size_t, frontier::EnvironmentLibrary> cache;
  auto it = cache.find(n);
  if (it == cache.end()) it = cache.emplace(n, buildLibrary(n)).first;
  return it->second;
}

// Query points uniform over the explored area, from the floor band to the ceiling band.
std::vector<Vec3> queries(std::size_t n, std::size_t lib_size) {
  std::mt19937_64 rng(2);
  Box3 b;
  for (std::size_t i = 0; i < lib_size; ++i) b.extend(exploration().polytopes[i].origin);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<Vec3> out;
  for (std::size_t i = 0; i < n; ++i)
    out.push_back(Vec3(b.min.x() - 5 + u(rng) * (b.size().x() + 10), b.min.y() - 5 + u(rng) * (b.size().y() + 10),
                       b.min.z() - 1 + 2 * u(rng)));
  return out;
}

void BM_LibraryQuery_MeshTable(benchmark::State& state) {
  const auto& lib = library(std::size_t(state.range(0)));
  const auto q = queries(1 << 16, lib.size());
  // Rebuild and refine nothing inside the timing: the steady state (a cell is refined after 8
  // queries, and a pass asks each cell about 3 times).
  for (int pass = 0; pass < 16; ++pass)
    for (const auto& x : q) lib.contains(x);
  std::size_t i = 0, inside = 0;
  for (auto _ : state) {
    inside += lib.contains(q[i++ & (q.size() - 1)]);
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["inside_share"] = double(inside) / double(state.iterations());
}
BENCHMARK(BM_LibraryQuery_MeshTable)->Arg(10)->Arg(100)->Arg(1000);

// The same queries from a library just built: the first passes pay for refining the cells (a
// cell is refined after 8 queries). ns per query in each of the first six passes and over all 16:
// what a structure that answers faster once refined costs before it is (BENCHMARKS.md, issue 4).
void BM_LibraryQuery_WhileRefining(benchmark::State& state) {
  const auto q = queries(1 << 16, kPolytopes);
  for (auto _ : state) {
    state.PauseTiming();
    const frontier::EnvironmentLibrary lib = buildLibrary(kPolytopes);
    state.ResumeTiming();
    double total = 0;
    for (int pass = 0; pass < 16; ++pass) {
      const auto t0 = std::chrono::steady_clock::now();
      std::size_t inside = 0;
      for (const auto& x : q) inside += lib.contains(x);
      benchmark::DoNotOptimize(inside);
      const double ns = std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - t0).count() / double(q.size());
      total += ns;
      if (pass < 6) state.counters["ns_pass_" + std::to_string(pass + 1)] = ns;
    }
    state.counters["ns_mean_16"] = total / 16;
  }
}
BENCHMARK(BM_LibraryQuery_WhileRefining)->Iterations(1)->Unit(benchmark::kMillisecond);

void BM_LibraryQuery_BruteForce(benchmark::State& state) {
  const auto& lib = library(std::size_t(state.range(0)));
  const auto q = queries(1 << 16, lib.size());
  std::size_t i = 0, inside = 0;
  for (auto _ : state) inside += lib.containsByBruteForce(q[i++ & (q.size() - 1)]);
  state.SetItemsProcessed(state.iterations());
  state.counters["inside_share"] = double(inside) / double(state.iterations());
}
BENCHMARK(BM_LibraryQuery_BruteForce)->Arg(10)->Arg(100);

// What add() asks: facet centres of polytopes just sensed (here, the last 20 of the exploration,
// against the library of all 1,000 but themselves: the first 980), spatially coherent.
void BM_LibraryQuery_FacetCentres(benchmark::State& state) {
  const auto& lib = library(std::size_t(state.range(0)));
  std::vector<Vec3> q;
  for (std::size_t i = lib.size(); i < lib.size() + 20; ++i) {
    const auto& p = exploration().polytopes[i];
    for (const auto& f : p.facets) q.push_back((p.vertices[f[0]] + p.vertices[f[1]] + p.vertices[f[2]]) / 3.0);
  }
  std::size_t i = 0, inside = 0;
  for (auto _ : state) {
    inside += lib.contains(q[i]);
    if (++i == q.size()) i = 0;
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["inside_share"] = double(inside) / double(state.iterations());
}
BENCHMARK(BM_LibraryQuery_FacetCentres)->Arg(980);

// One polytope: MeshTable against every tetrahedron, points uniform in its bounding box.
void BM_PolytopeQuery(benchmark::State& state) {
  const auto& p = exploration().polytopes[0];
  const frontier::MeshTable t(p);
  Box3 b;
  for (const auto& v : p.vertices) b.extend(v);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<Vec3> q;
  for (int i = 0; i < 4096; ++i) q.push_back(b.min + b.size().cwiseProduct(Vec3(u(rng), u(rng), u(rng))));
  std::size_t i = 0, inside = 0;
  const bool brute = state.range(0) == 1;
  for (auto _ : state) {
    const Vec3& x = q[i++ & 4095];
    inside += brute ? frontier::insideByBruteForce(p, x) : t.contains(x);
  }
  state.SetItemsProcessed(state.iterations());
  state.SetLabel(brute ? "brute force" : "MeshTable");
  state.counters["facets"] = double(p.facets.size());
}
BENCHMARK(BM_PolytopeQuery)->Arg(0)->Arg(1);

void BM_MeshTableBuild(benchmark::State& state) {
  const auto& p = exploration().polytopes[0];
  for (auto _ : state) benchmark::DoNotOptimize(frontier::MeshTable(p));
  state.counters["facets"] = double(p.facets.size());
}
BENCHMARK(BM_MeshTableBuild)->Unit(benchmark::kMicrosecond);

// The seen space's table, as add() builds it: afresh (0), or from the polytope's own table, whose
// cells and entries it takes over (1).
void BM_SeenMeshTableBuild(benchmark::State& state) {
  const auto& p = exploration().polytopes[0];
  const auto seen = freespace::seenPolytope(p, frontier::FrontierRule{}.seen_margin);
  const frontier::MeshTable plain(p);
  const bool from_cells = state.range(0) == 1;
  for (auto _ : state) {
    if (from_cells) benchmark::DoNotOptimize(frontier::MeshTable(seen, plain));
    else benchmark::DoNotOptimize(frontier::MeshTable(seen));
  }
  state.SetLabel(from_cells ? "from the polytope's cells" : "afresh");
}
BENCHMARK(BM_SeenMeshTableBuild)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

// The update time per added polytope (the mesh already built, as in the simulator), as the library
// grows: the median of the adds in a window of 20 around each size.
void BM_GrowLibrary(benchmark::State& state) {
  const auto& ex = exploration();
  for (auto _ : state) {
    frontier::EnvironmentLibrary lib(0);
    std::vector<double> ms;
    for (std::size_t i = 0; i < ex.polytopes.size(); ++i) {
      auto copy = ex.polytopes[i];  // the copy is not the update: outside the clock
      const auto t0 = std::chrono::steady_clock::now();
      lib.add(std::move(copy));
      ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    }
    for (std::size_t n : {10, 50, 100, 250, 500, 750, 1000}) {
      std::vector<double> w(ms.begin() + std::ptrdiff_t(std::max<std::size_t>(n, 20) - 20),
                            ms.begin() + std::ptrdiff_t(std::max<std::size_t>(n, 20)));
      std::nth_element(w.begin(), w.begin() + 10, w.end());
      state.counters["add_ms_at_" + std::to_string(n)] = w[10];
    }
    state.counters["frontiers_at_1000"] = double(lib.frontierCount());
  }
}
BENCHMARK(BM_GrowLibrary)->Iterations(1)->Unit(benchmark::kSecond);

}  // namespace

BENCHMARK_MAIN();
