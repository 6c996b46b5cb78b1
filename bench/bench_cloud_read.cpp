// Point-cloud reading: our PCD and PLY readers (lib/map/pcd_reader.cpp, ply_reader.cpp) against PCL's,
// side by side on the same files: the real scans of ../shared/data (ascii and binary_compressed PCD)
// and binary and ascii PLY written from one of them. Both read from the file into x, y, z.
// Run: build/release/bench/bench_cloud_read
#include <benchmark/benchmark.h>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>
#include <pcl/point_types.h>

#include <cstdlib>
#include <filesystem>

#include "core/file_io.hpp"
#include "map/detail.hpp"
#include "map/map_io.hpp"

namespace {

using namespace mmm;

std::filesystem::path dataDir() {
  if (const char* d = std::getenv("MMM_DATA_DIR"); d && *d) return d;
  return std::filesystem::path(MMM_SOURCE_DIR) / ".." / "shared" / "data";
}

// The file to read: a scan as it is, or room_scan1's points written as PLY (binary or ascii) by PCL.
std::string input(const std::string& name) {
  if (!name.ends_with(".ply")) return (dataDir() / name).string();
  const auto path = std::filesystem::temp_directory_path() / ("mmm-bench-" + name);
  if (!std::filesystem::exists(path)) {
    pcl::PointCloud<pcl::PointXYZ> cloud;
    if (pcl::io::loadPCDFile((dataDir() / "room_scan1.pcd").string(), cloud) != 0) return "";
    pcl::PLYWriter().write(path.string(), cloud, name == "binary.ply");
  }
  return path.string();
}

void BM_Ours(benchmark::State& state, const std::string& name) {
  const std::string path = input(name);
  if (path.empty() || !std::filesystem::exists(path)) return state.SkipWithError(("missing " + name).c_str());
  const auto format = name.ends_with(".ply") ? map::MapFormat::ply : map::MapFormat::pcd;
  for (auto _ : state) {
    map::MapInfo info;
    const auto pts = map::detail::readPointCloud(readInput(path), path, format, info);
    benchmark::DoNotOptimize(pts.data());
  }
}

void BM_Pcl(benchmark::State& state, const std::string& name) {
  const std::string path = input(name);
  if (path.empty() || !std::filesystem::exists(path)) return state.SkipWithError(("missing " + name).c_str());
  for (auto _ : state) {
    pcl::PointCloud<pcl::PointXYZ> cloud;
    const int rc = name.ends_with(".ply") ? pcl::io::loadPLYFile(path, cloud) : pcl::io::loadPCDFile(path, cloud);
    if (rc != 0) return state.SkipWithError("PCL cannot read it");
    benchmark::DoNotOptimize(cloud.points.data());
  }
}

#define CLOUD(tag, file)                                                                            \
  BENCHMARK_CAPTURE(BM_Ours, tag, std::string(file))->Unit(benchmark::kMillisecond)->MinTime(0.5); \
  BENCHMARK_CAPTURE(BM_Pcl, tag, std::string(file))->Unit(benchmark::kMillisecond)->MinTime(0.5)
CLOUD(office_ascii, "office_surface.pcd");
CLOUD(room1_compressed, "room_scan1.pcd");
CLOUD(room1_binary_ply, "binary.ply");
CLOUD(room1_ascii_ply, "ascii.ply");

}  // namespace
BENCHMARK_MAIN();
