// A meeting's cost (issue 6): merging two robots' libraries (content, then the SFI from scratch),
// and packing and unpacking the packets, at 20, 50 and 100 polytopes a robot. The libraries are two
// greedy explorers' (bench/exploration.hpp) in the 100 x 100 m world with mmm-star's default sampling,
// each clustered and given viewpoints as a robot keeps them.
// Run: build/release/bench/bench_merge
#include <benchmark/benchmark.h>

#include <map>

#include "exploration.hpp"
#include "formats/packet.hpp"
#include "frontier/environment_library.hpp"
#include "merge/library_merge.hpp"
#include "sfi/super_frontier_information.hpp"
#include "sfi/viewpoints.hpp"
#include "world/world.hpp"

namespace {

using namespace mmm;

constexpr std::size_t kMaxPolytopes = 100;

const formats::LibraryFile& library(std::uint32_t robot, std::size_t n);

const world::World& benchWorld() {
  static const world::World w = world::generateWorld(world::WorldSpec{});
  return w;
}

const std::vector<freespace::StarConvexPolytope>& explorer(std::uint32_t robot) {
  static const auto all = [] {
    const world::World& w = benchWorld();
    return std::array{bench::greedyExploration(w, 0, kMaxPolytopes, 1), bench::greedyExploration(w, 1, kMaxPolytopes, 2, 20)};
  }();
  return all[robot];
}

// Robot 0's packet of its first n polytopes for a peer that holds nothing: ZPLY (layout 0), or with
// the world's voxel grid ZPVC (1, as mmm-merge --packet --map and the simulator write it) or 1.5's
// ZPVX (2).
formats::PacketFile packetOf(std::size_t n, std::int64_t layout) {
  auto p = merge::makePacket(library(0, n), {});
  if (layout != 0) p.voxels = freespace::voxelFacesOf(benchWorld().grid, freespace::StarOptions{}.margin);
  if (layout == 2) p.layout = formats::kPackedVoxelPolytopesChunk;
  return p;
}

// Robot `robot`'s library of its first n polytopes, with its SFI.
const formats::LibraryFile& library(std::uint32_t robot, std::size_t n) {
  static std::map<std::pair<std::uint32_t, std::size_t>, formats::LibraryFile> cache;
  auto& f = cache[{robot, n}];
  if (f.polytopes.empty()) {
    frontier::EnvironmentLibrary lib(robot);
    for (std::size_t i = 0; i < n; ++i) lib.add(explorer(robot)[i]);
    f = lib.toFile();
    sfi::updateClusters(f.sfi, f.frontiers, sfi::ClusteringOptions{});
    sfi::updateViewpoints(f.sfi, sfi::LibraryFreeSpace(lib), sfi::ViewpointOptions{}, -1e7, 1e7, sfi::viewingElevationLimit(lib));
  }
  return f;
}

void MergeTwoLibraries(benchmark::State& state) {
  const std::size_t n = std::size_t(state.range(0));
  const std::vector<merge::NamedLibrary> in = {{library(0, n), "a"}, {library(1, n), "b"}};
  merge::MergeReport r;
  for (auto _ : state) benchmark::DoNotOptimize(merge::mergeLibraries(in, {}, {}, &r));
  state.counters["polytopes"] = double(r.polytopes);
  state.counters["frontiers"] = double(r.frontiers);
}
BENCHMARK(MergeTwoLibraries)->Arg(20)->Arg(50)->Arg(100)->Unit(benchmark::kMillisecond);

void PackPacket(benchmark::State& state) {
  const std::size_t n = std::size_t(state.range(0));
  const auto p = packetOf(n, state.range(1));
  std::size_t bytes = 0;
  for (auto _ : state) bytes = formats::writePacketFile(p).size();
  state.counters["bytes_per_polytope"] = double(bytes) / double(n);
  state.counters["us_per_polytope"] = benchmark::Counter(double(n), benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}
// Second argument: 0 ZPLY, 1 ZPVC, 2 ZPVX (packetOf).
BENCHMARK(PackPacket)->ArgsProduct({{20, 100}, {0, 1, 2}})->Unit(benchmark::kMillisecond);

void UnpackPacket(benchmark::State& state) {
  const std::size_t n = std::size_t(state.range(0));
  const Bytes wire = formats::writePacketFile(packetOf(n, state.range(1)));
  for (auto _ : state) benchmark::DoNotOptimize(formats::readPacketFile(formats::parseContainer(wire, "p"), "p"));
  state.counters["us_per_polytope"] = benchmark::Counter(double(n), benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}
BENCHMARK(UnpackPacket)->ArgsProduct({{20, 100}, {0, 1, 2}})->Unit(benchmark::kMillisecond);

// Applying robot 0's packet of 20 new polytopes to robot 1's library of 100 (plus robot 0's first 80).
void ApplyPacket(benchmark::State& state) {
  static const auto setup = [] {
    frontier::EnvironmentLibrary lib(1);
    for (std::size_t i = 0; i < kMaxPolytopes; ++i) lib.add(explorer(1)[i]);
    for (std::size_t i = 0; i < 80; ++i) lib.add(explorer(0)[i]);
    formats::LibraryFile f = lib.toFile();
    sfi::updateClusters(f.sfi, f.frontiers, sfi::ClusteringOptions{});
    sfi::updateViewpoints(f.sfi, sfi::LibraryFreeSpace(lib), sfi::ViewpointOptions{}, -1e7, 1e7, sfi::viewingElevationLimit(lib));
    const Bytes wire = formats::writePacketFile(merge::makePacket(library(0, kMaxPolytopes), f.versions));
    return std::pair{f, formats::readPacketFile(formats::parseContainer(wire, "p"), "p")};
  }();
  const std::vector<merge::NamedLibrary> in = {{setup.first, "lib"}};
  const std::vector<merge::NamedPacket> packets = {{setup.second, "p"}};
  for (auto _ : state) benchmark::DoNotOptimize(merge::mergeLibraries(in, packets));
  state.counters["packet_polytopes"] = double(setup.second.polytopes.size());
}
BENCHMARK(ApplyPacket)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
