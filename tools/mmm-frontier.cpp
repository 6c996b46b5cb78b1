// mmm-frontier: adds polytopes to a robot's Environment Library, keeping its live frontier facets
// (paper III-B): new frontiers inside a polytope already held die at birth, old frontiers inside the
// new polytope are deleted. Frontier clusters that lost a member are dissolved (mmm-cluster).
#include <chrono>
#include <filesystem>
#include <optional>

#include "core/huge_page_malloc.hpp"
#include "core/error.hpp"
#include "core/file_io.hpp"
#include "core/parse.hpp"
#include "core/tool.hpp"
#include "formats/container.hpp"
#include "formats/records.hpp"
#include "frontier/environment_library.hpp"
#include "sfi/super_frontier_information.hpp"

int main(int argc, char** argv) {
  mmm::useHugePageMalloc(argv);  // its libraries grow: see core/huge_page_malloc.hpp
  mmm::Tool tool("mmm-frontier", "Add polytopes to an Environment Library and keep its live frontier facets "
                                 "(paper III-B).");
  std::string library, output, region_text;
  std::optional<std::uint32_t> robot;
  std::vector<std::string> inputs;
  std::optional<mmm::Box3> region;
  auto& cli = tool.cli();
  cli.add_option("--library", library, "The library to add to; a file that does not exist yet counts as empty")
      ->required();
  cli.add_option("--robot", robot, "Owner robot id of a new library (default 0); an existing library must match");
  cli.add_option("--region", region_text,
                 "Exploration region of a new library, a box (default: unbounded); an existing library must match")
      ->type_name("X0,Y0,Z0,X1,Y1,Z1");
  cli.add_option("inputs", inputs, "Polytope files, streams of them (mmm-star --poses) or libraries; - for stdin");
  cli.add_option("-o,--output", output, "Output library (may name the --library file; - for stdout)")->required();
  return tool.run(
      argc, argv,
      [&] {
        if (mmm::isStdio(library)) throw mmm::UsageError("--library must name a file (it may not exist yet)");
        if (std::count(inputs.begin(), inputs.end(), "-") > 1) throw mmm::UsageError("stdin (-) can be read only once");
        if (!region_text.empty()) {
          const auto v = mmm::parseNumbers(region_text, ',', 6, 6, "--region");
          mmm::Box3 b;
          b.min = mmm::Vec3(v[0], v[1], v[2]);
          b.max = mmm::Vec3(v[3], v[4], v[5]);
          if (b.empty()) throw mmm::UsageError("--region: the maximum corner is below the minimum");
          if (b.min.cwiseAbs().maxCoeff() > 1e7 || b.max.cwiseAbs().maxCoeff() > 1e7)
            throw mmm::UsageError("--region: coordinates beyond 1e7 m");
          region = b;
        }
      },
      [&] {
        auto t0 = std::chrono::steady_clock::now();
        mmm::frontier::EnvironmentLibrary lib;
        mmm::formats::SfiRecords sfi;  // clusters and viewpoints, carried across the change
        if (std::filesystem::exists(library)) {
          mmm::formats::LibraryFile file = mmm::formats::loadLibraryFile(library);
          sfi = std::move(file.sfi);
          lib = mmm::frontier::EnvironmentLibrary::fromFile(std::move(file), library);
          tool.addInput(library);
          if (robot && *robot != lib.owner())
            throw mmm::UsageError("--robot " + std::to_string(*robot) + ": " + library + " belongs to robot " +
                                  std::to_string(lib.owner()));
          if (region && (!lib.region() || lib.region()->min != region->min || lib.region()->max != region->max))
            throw mmm::UsageError("--region: " + library + " has the region " + mmm::formats::regionText(lib.region()) +
                                  " (a library's region is set when it is created)");
        } else {
          lib = mmm::frontier::EnvironmentLibrary(robot.value_or(0), region);
        }
        // The frontier set before the change, for carrying clusters across (only a clustered library needs it).
        const auto frontiers_before = sfi.has_clusters ? lib.frontiers() : std::vector<mmm::frontier::FrontierFacet>{};
        tool.setTiming("library_load", mmm::msSince(t0));

        t0 = std::chrono::steady_clock::now();
        std::size_t added = 0, duplicates = 0, frontiers_added = 0, frontiers_deleted = 0;
        auto addOne = [&](const mmm::formats::PolytopeRecord& rec, const std::string& name) {
          const auto r = lib.add(rec, name);
          if (r.duplicate) {
            ++duplicates;
            tool.warn(name + ": polytope (robot " + std::to_string(rec.robot) + ", sequence " + std::to_string(rec.sequence) +
                      ") is already in the library; ignored");
            return;
          }
          ++added;
          frontiers_added += r.added;
          frontiers_deleted += r.deleted;
        };
        // A library keeps the voxel grid it has (VGRD: its owner's map's); one without takes the
        // first an input names (mmm-star writes its map's).
        auto takeVoxels = [&](const std::optional<mmm::formats::VoxelFaces>& v) {
          if (!lib.voxels() && v) lib.setVoxels(v);
        };
        for (const auto& in : inputs) {
          const std::string name = mmm::isStdio(in) ? "<stdin>" : in;
          const mmm::Bytes bytes = mmm::readInput(in);
          tool.addInput(name);
          for (const auto& c : mmm::formats::parseStream(bytes, name)) {
            if (c.kind == mmm::formats::Kind::polytope) {
              const auto f = mmm::formats::readPolytopeFile(c, name);
              takeVoxels(f.voxels);
              addOne(f.polytope, name);
            } else if (c.kind == mmm::formats::Kind::library) {
              const auto f = mmm::formats::readLibraryFile(c, name);
              takeVoxels(f.voxels);
              for (const auto& rec : f.polytopes) addOne(rec, name);
            } else {
              throw mmm::DataError(name, c.offset + 12, std::string("expected polytopes, found a ") +
                                                            mmm::formats::kindName(c.kind));
            }
          }
        }
        tool.setTiming("update", mmm::msSince(t0));

        t0 = std::chrono::steady_clock::now();
        mmm::formats::LibraryFile out = lib.toFile();
        // Clusters that lost a member are dissolved (mmm-cluster clusters their frontiers again).
        const std::size_t dissolved = mmm::sfi::reconcile(sfi, frontiers_before, out.frontiers);
        out.sfi = std::move(sfi);
        mmm::writeOutput(output, mmm::formats::writeLibraryFile(out));
        tool.setTiming("write", mmm::msSince(t0));
        tool.setCount("polytopes", lib.size());
        tool.setCount("polytopes_added", added);
        tool.setCount("duplicates", duplicates);
        tool.setCount("frontiers", lib.frontierCount());
        tool.setCount("frontiers_added", frontiers_added);
        tool.setCount("frontiers_deleted", frontiers_deleted);
        tool.setCount("clusters", out.sfi.clusters.size());
        tool.setCount("clusters_dissolved", dissolved);
        tool.setCount("unclustered", out.sfi.has_clusters ? std::size_t(std::count(out.sfi.cluster_of.begin(), out.sfi.cluster_of.end(),
                                                                                   mmm::formats::kNoId))
                                                          : out.frontiers.size());
      });
}
