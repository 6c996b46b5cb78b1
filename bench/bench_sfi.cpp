// Super Frontier Information (issue 5): clustering time at 500, 2,000 and 10,000 frontier facets
// with each eigensolver side by side (dense, Spectra, Spectra with CHOLMOD shift-invert), the
// similarity graph alone, viewpoint generation per cluster, and a whole SFI refresh (reconcile,
// cluster, viewpoints) after one new polytope.
// The frontier sets are real: two robots' exploration of the 100 x 100 m world (mmm-world's
// default) with mmm-star's default sampling, their library's live frontiers, and of those the n
// nearest to the start (a library of that many frontiers, spatially contiguous).
// Run: build/release/bench/bench_sfi  (the first call casts 500 polytopes: about half a minute)
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <random>

#include "freespace/cast_polytope.hpp"
#include "freespace/star_convex_polytope.hpp"
#include "frontier/environment_library.hpp"
#include "sfi/frontier_clustering.hpp"
#include "sfi/super_frontier_information.hpp"
#include "sfi/viewpoints.hpp"
#include "world/world.hpp"
#include "exploration.hpp"

namespace {

using namespace mmm;

constexpr std::size_t kPolytopes = 200;  // per robot
constexpr std::size_t kRefreshes = 100;  // more polytopes of robot 0, one per refresh

struct Exploration {
  world::World world;
  std::vector<freespace::StarConvexPolytope> polytopes[2];  // per robot, in the order visited
};

// Two greedy explorers (exploration.hpp) from the start: robot 0 spreads out at once, robot 1 first
// heads +x for 20 poses. One robot alone leaves at most about 9,800 live frontiers in this world.
const Exploration& exploration() {
  static const Exploration e = [] {
    Exploration out{world::generateWorld(world::WorldSpec{}), {}};
    out.polytopes[0] = bench::greedyExploration(out.world, 0, kPolytopes + kRefreshes, 1);
    out.polytopes[1] = bench::greedyExploration(out.world, 1, kPolytopes, 2, 20);
    return out;
  }();
  return e;
}

frontier::EnvironmentLibrary makeLibrary() {
  frontier::EnvironmentLibrary l(0);
  for (std::uint32_t robot = 0; robot < 2; ++robot)
    for (std::size_t i = 0; i < kPolytopes; ++i) l.add(exploration().polytopes[robot][i]);
  return l;
}

frontier::EnvironmentLibrary& library() {
  static frontier::EnvironmentLibrary lib = makeLibrary();
  return lib;
}

// The n live frontiers nearest to the start, in canonical order.
std::vector<sfi::FrontierFacet> frontiers(std::size_t n) {
  auto all = library().frontiers();
  const Vec3 s = exploration().world.start;
  n = std::min(n, all.size());
  std::nth_element(all.begin(), all.begin() + std::ptrdiff_t(n), all.end(),
                   [&](const auto& a, const auto& b) { return (a.centre - s).squaredNorm() < (b.centre - s).squaredNorm(); });
  all.resize(n);
  std::sort(all.begin(), all.end());
  return all;
}

void Cluster(benchmark::State& state, sfi::Eigensolver solver) {
  const auto f = frontiers(std::size_t(state.range(0)));
  const sfi::ClusteringOptions o;
  std::size_t clusters = 0;
  sfi::ClusteringStats st;
  for (auto _ : state) {
    st = {};
    const auto label = sfi::clusterFrontiers(f, o, solver, &st);
    clusters = label.empty() ? 0 : *std::max_element(label.begin(), label.end()) + 1;
    benchmark::DoNotOptimize(label.data());
  }
  state.counters["facets"] = double(f.size());
  state.counters["clusters"] = double(clusters);
  state.counters["components"] = double(st.components);
  state.counters["eigensolves"] = double(st.eigensolves);
  state.counters["geometric_cuts"] = double(st.geometric_cuts);
}
void ClusterAutomatic(benchmark::State& s) { Cluster(s, sfi::Eigensolver::automatic); }
void ClusterShiftInvert(benchmark::State& s) { Cluster(s, sfi::Eigensolver::shift_invert); }
void ClusterSpectra(benchmark::State& s) { Cluster(s, sfi::Eigensolver::spectra); }
void ClusterDense(benchmark::State& s) { Cluster(s, sfi::Eigensolver::dense); }
BENCHMARK(ClusterAutomatic)->Arg(500)->Arg(2000)->Arg(10000)->Unit(benchmark::kMillisecond);
BENCHMARK(ClusterShiftInvert)->Arg(500)->Arg(2000)->Arg(10000)->Unit(benchmark::kMillisecond);
BENCHMARK(ClusterSpectra)->Arg(500)->Arg(2000)->Arg(10000)->Unit(benchmark::kMillisecond);
// Dense is cubic in the component size (the largest component at 10,000 facets has 774).
BENCHMARK(ClusterDense)->Arg(500)->Arg(2000)->Arg(10000)->Unit(benchmark::kMillisecond)->Iterations(2);

void SimilarityGraph(benchmark::State& state) {
  const auto f = frontiers(std::size_t(state.range(0)));
  const sfi::ClusteringOptions o;
  for (auto _ : state) benchmark::DoNotOptimize(sfi::similarityGraph(f, o).targets.data());
  state.counters["facets"] = double(f.size());
}
BENCHMARK(SimilarityGraph)->Arg(500)->Arg(2000)->Arg(10000)->Unit(benchmark::kMillisecond);

// The largest connected component's spectrum (11 eigenpairs), each solver, at 2,000 facets.
void Spectrum(benchmark::State& state, sfi::Eigensolver solver) {
  const auto f = frontiers(std::size_t(state.range(0)));
  const sfi::ClusteringOptions o;
  const auto g = sfi::similarityGraph(f, o);
  // Components by a plain search.
  std::vector<int> comp(f.size(), -1);
  std::vector<std::vector<std::uint32_t>> comps;
  for (std::uint32_t s = 0; s < f.size(); ++s) {
    if (comp[s] >= 0) continue;
    comps.emplace_back();
    std::vector<std::uint32_t> stack{s};
    comp[s] = int(comps.size()) - 1;
    while (!stack.empty()) {
      const auto v = stack.back();
      stack.pop_back();
      comps.back().push_back(v);
      for (auto e = g.offsets[v]; e < g.offsets[v + 1]; ++e)
        if (comp[g.targets[e]] < 0) comp[g.targets[e]] = comp[s], stack.push_back(g.targets[e]);
    }
  }
  auto& big = *std::max_element(comps.begin(), comps.end(), [](const auto& a, const auto& b) { return a.size() < b.size(); });
  std::sort(big.begin(), big.end());
  for (auto _ : state) benchmark::DoNotOptimize(sfi::laplacianSpectrum(g, big, 11, solver).values.data());
  state.counters["component"] = double(big.size());
}
void SpectrumDense(benchmark::State& s) { Spectrum(s, sfi::Eigensolver::dense); }
void SpectrumSpectra(benchmark::State& s) { Spectrum(s, sfi::Eigensolver::spectra); }
void SpectrumShiftInvert(benchmark::State& s) { Spectrum(s, sfi::Eigensolver::shift_invert); }
BENCHMARK(SpectrumDense)->Arg(2000)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(SpectrumSpectra)->Arg(2000)->Arg(10000)->Unit(benchmark::kMillisecond);
BENCHMARK(SpectrumShiftInvert)->Arg(2000)->Arg(10000)->Unit(benchmark::kMillisecond);

// Viewpoint generation per cluster, in the library's known free space (no map).
void ViewpointPerCluster(benchmark::State& state) {
  formats::SfiRecords s;
  sfi::updateClusters(s, library().frontiers(), sfi::ClusteringOptions{});
  const sfi::LibraryFreeSpace free(library());
  const sfi::ViewpointOptions o;
  std::size_t found = 0, tried = 0;
  for (auto _ : state) {
    found = tried = 0;
    for (const auto& c : s.clusters) {
      formats::ViewpointRecord v;
      found += sfi::generateViewpoint(c, free, o, -1e3, 1e3, sfi::viewingElevationLimit(library()), v, &tried);
    }
  }
  state.SetItemsProcessed(std::int64_t(state.iterations() * s.clusters.size()));
  state.counters["clusters"] = double(s.clusters.size());
  state.counters["found"] = double(found);
  state.counters["candidates_per_cluster"] = double(tried) / double(s.clusters.size());
  state.counters["us_per_cluster"] = benchmark::Counter(double(s.clusters.size()), benchmark::Counter::kIsIterationInvariantRate |
                                                                                    benchmark::Counter::kInvert);
}
BENCHMARK(ViewpointPerCluster)->Unit(benchmark::kMillisecond);

// Grouping viewpoints into super viewpoints (each SFI refresh does it): n viewpoints at random over
// 100 x 100 m at robot height, one cluster each, the default radius of 3 m.
void GroupSuperViewpoints(benchmark::State& state) {
  const std::size_t n = std::size_t(state.range(0));
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0, 100);
  std::vector<formats::ClusterRecord> clusters(n);
  std::vector<formats::ViewpointRecord> viewpoints(n);
  for (std::size_t i = 0; i < n; ++i) {
    clusters[i].id = std::uint32_t(i);
    clusters[i].area = 1 + float(i % 7);
    viewpoints[i].cluster = std::uint32_t(i);
    viewpoints[i].position = Vec3(u(rng), u(rng), 1.0);
  }
  std::size_t groups = 0;
  for (auto _ : state) groups = sfi::groupSuperViewpoints(viewpoints, clusters, formats::ViewpointParameters{}.svp_radius).size();
  state.counters["super_viewpoints"] = double(groups);
  state.SetItemsProcessed(std::int64_t(state.iterations() * n));
}
BENCHMARK(GroupSuperViewpoints)->Arg(300)->Arg(1000)->Arg(3000)->Unit(benchmark::kMicrosecond);

// A whole SFI refresh after one new polytope: reconcile, incremental clustering, viewpoints for
// the clusters that need one, super viewpoints. Each iteration adds the next polytope of the
// exploration (not timed: that is mmm-frontier's work) to a library that starts at 2 x 200.
void SfiRefreshAfterOnePolytope(benchmark::State& state) {
  static frontier::EnvironmentLibrary lib = makeLibrary();
  static formats::SfiRecords s;
  static std::size_t next = kPolytopes;
  const sfi::ClusteringOptions co;
  const sfi::ViewpointOptions vo;
  auto before = lib.frontiers();
  if (!s.has_clusters) {
    sfi::updateClusters(s, before, co);
    sfi::updateViewpoints(s, sfi::LibraryFreeSpace(lib), vo, -1e3, 1e3, sfi::viewingElevationLimit(lib));
  }
  std::size_t reclustered = 0, generated = 0, frontiers = 0;
  double ms[3] = {0, 0, 0};  // reconcile, cluster, viewpoints
  std::vector<double> each;
  for (auto _ : state) {
    if (next >= exploration().polytopes[0].size()) {
      state.SkipWithError("out of polytopes");
      break;
    }
    lib.add(exploration().polytopes[0][next++]);
    const auto after = lib.frontiers();
    const auto t0 = std::chrono::steady_clock::now();
    sfi::reconcile(s, before, after);
    const auto t1 = std::chrono::steady_clock::now();
    const auto cu = sfi::updateClusters(s, after, co);
    const auto t2 = std::chrono::steady_clock::now();
    const auto vu = sfi::updateViewpoints(s, sfi::LibraryFreeSpace(lib), vo, -1e3, 1e3, sfi::viewingElevationLimit(lib));
    const auto t3 = std::chrono::steady_clock::now();
    state.SetIterationTime(std::chrono::duration<double>(t3 - t0).count());
    each.push_back(std::chrono::duration<double, std::milli>(t3 - t0).count());
    ms[0] += std::chrono::duration<double, std::milli>(t1 - t0).count();
    ms[1] += std::chrono::duration<double, std::milli>(t2 - t1).count();
    ms[2] += std::chrono::duration<double, std::milli>(t3 - t2).count();
    reclustered += cu.reclustered;
    generated += vu.generated;
    frontiers = after.size();
    before = after;
  }
  state.counters["frontiers"] = double(frontiers);
  state.counters["reclustered_per_update"] = double(reclustered) / double(state.iterations());
  state.counters["viewpoints_per_update"] = double(generated) / double(state.iterations());
  state.counters["clusters"] = double(s.clusters.size());
  std::sort(each.begin(), each.end());
  if (!each.empty()) {
    state.counters["median_ms"] = each[each.size() / 2];
    state.counters["max_ms"] = each.back();
  }
  state.counters["reconcile_ms"] = ms[0] / double(state.iterations());
  state.counters["cluster_ms"] = ms[1] / double(state.iterations());
  state.counters["viewpoints_ms"] = ms[2] / double(state.iterations());
}
BENCHMARK(SfiRefreshAfterOnePolytope)->UseManualTime()->Iterations(30)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
