// mmm-viewpoint: a viewpoint for each frontier cluster (paper III-D, Algorithm 1 minimised) and the
// super viewpoints that group them. Free space is the library's own (its polytopes) unless --map
// names a map to decide it.
#include <chrono>
#include <cmath>
#include <optional>

#include "core/error.hpp"
#include "core/file_io.hpp"
#include "core/tool.hpp"
#include "formats/records.hpp"
#include "frontier/environment_library.hpp"
#include "map/map_io.hpp"
#include "sfi/super_frontier_information.hpp"

int main(int argc, char** argv) {
  mmm::Tool tool("mmm-viewpoint", "Find each frontier cluster's viewpoint (paper III-D, Algorithm 1 with the "
                                  "minimisation fix) and group them into super viewpoints.");
  std::string input, output, map_path;
  mmm::sfi::ViewpointOptions o;
  auto& cli = tool.cli();
  cli.add_option("input", input, "The library, clustered by mmm-cluster (- for stdin)")->required();
  cli.add_option("-o,--output", output, "Output library (may name the input; - for stdout)")->required();
  cli.add_option("--map", map_path, "A map (.bt, .ot, .pcd, .ply) that decides what is free; default: the library's "
                                    "own polytopes");
  cli.add_option("--r-min", o.r_min, "Smallest candidate distance from the cluster centre, metres")->capture_default_str();
  cli.add_option("--r-max", o.r_max, "Largest candidate distance from the cluster centre, metres")->capture_default_str();
  cli.add_option("--r-opt", o.r_opt, "Best distance R_opt, metres")->capture_default_str();
  cli.add_option("--w-theta", o.w_theta, "Weight of the angle error (radians) in the score")->capture_default_str();
  cli.add_option("--w-r", o.w_r, "Weight of the distance error |r - R_opt| (metres) in the score")->capture_default_str();
  cli.add_option("--clearance", o.clearance, "Free radius a viewpoint needs around it, metres")->capture_default_str();
  cli.add_option("--svp-radius", o.svp_radius, "Radius of a super viewpoint's sphere, metres")->capture_default_str();
  return tool.run(
      argc, argv,
      [&] {
        auto in = [](float v, float lo, float hi) { return std::isfinite(v) && v >= lo && v <= hi; };
        if (!in(o.r_min, 0.01f, 1e3f) || !in(o.r_max, o.r_min, 1e3f))
          throw mmm::UsageError("--r-min and --r-max must satisfy 0.01 <= r-min <= r-max <= 1000 metres");
        if (!in(o.r_opt, 0, 1e3f)) throw mmm::UsageError("--r-opt must be in [0, 1000] metres");
        if (!in(o.w_theta, 0, 1e6f) || !in(o.w_r, 0, 1e6f)) throw mmm::UsageError("--w-theta and --w-r must be in [0, 1e6]");
        if (!in(o.clearance, 0, 100)) throw mmm::UsageError("--clearance must be in [0, 100] metres");
        if (!in(o.svp_radius, 0, 1e6f)) throw mmm::UsageError("--svp-radius must be in [0, 1e6] metres");
        if (mmm::isStdio(map_path)) throw mmm::UsageError("--map must name a file");
      },
      [&] {
        auto t0 = std::chrono::steady_clock::now();
        mmm::formats::LibraryFile file = mmm::formats::loadLibraryFile(input);
        const std::string name = mmm::isStdio(input) ? "<stdin>" : input;
        tool.addInput(name);
        if (!file.sfi.has_clusters)
          throw mmm::DataError(name, "the library has no frontier clusters (CLST); run mmm-cluster first");
        mmm::formats::SfiRecords sfi = std::move(file.sfi);
        const mmm::frontier::EnvironmentLibrary lib = mmm::frontier::EnvironmentLibrary::fromFile(std::move(file), name);
        std::optional<mmm::map::VoxelGrid> grid;
        if (!map_path.empty()) {
          grid = mmm::map::loadMap(map_path);
          tool.addInput(map_path);
        }
        tool.setTiming("load", mmm::msSince(t0));

        t0 = std::chrono::steady_clock::now();
        o.map_checked = grid ? 1 : 0;
        double z_min = -1e7, z_max = 1e7;
        if (lib.region()) {
          z_min = lib.region()->min.z();
          z_max = lib.region()->max.z();
        }
        const mmm::sfi::LibraryFreeSpace known(lib);
        std::optional<mmm::sfi::MapFreeSpace> mapped;
        if (grid) mapped.emplace(*grid);
        const mmm::sfi::FreeSpace& free = mapped ? static_cast<const mmm::sfi::FreeSpace&>(*mapped) : known;
        const auto u = mmm::sfi::updateViewpoints(sfi, free, o, z_min, z_max, mmm::sfi::viewingElevationLimit(lib));
        tool.setTiming("viewpoints", mmm::msSince(t0));

        t0 = std::chrono::steady_clock::now();
        mmm::formats::LibraryFile out = lib.toFile();
        out.sfi = std::move(sfi);
        mmm::writeOutput(output, mmm::formats::writeLibraryFile(out));
        tool.setTiming("write", mmm::msSince(t0));
        tool.summary()["full"] = u.full;
        if (u.without > 0)
          tool.warn(std::to_string(u.without) + " of " + std::to_string(out.sfi.clusters.size()) +
                    " clusters have no valid viewpoint (kept, without one)");
        tool.setCount("clusters", out.sfi.clusters.size());
        tool.setCount("viewpoints", out.sfi.viewpoints.size());
        tool.setCount("clusters_without_viewpoint", u.without);
        tool.setCount("super_viewpoints", out.sfi.super_viewpoints.size());
        tool.setCount("searched", u.generated);
        tool.setCount("candidates_tested", u.candidates);
      });
}
