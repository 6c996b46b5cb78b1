// mmm-world: a seeded random building like the paper's, as an OctoMap .bt, a .pcd or a .ply.
#include <chrono>

#include "core/error.hpp"
#include "core/file_io.hpp"
#include "core/parse.hpp"
#include "core/tool.hpp"
#include "map/map_io.hpp"
#include "world/world.hpp"

int main(int argc, char** argv) {
  mmm::Tool tool("mmm-world", "Generate a seeded random world: floor, ceiling, outer walls, boxes and pillars, "
                              "a clear start area, all free space reachable from the start.");
  std::string size, preset, output, format, start;
  mmm::world::WorldSpec spec;
  auto& cli = tool.cli();
  cli.add_option("--size", size, "World size in metres, XxYxZ (default 100x100x3)")->type_name("XxYxZ");
  cli.add_option("--preset", preset, "The paper's buildings: small (2,500 m^2), medium (5,500 m^2), large (10,000 m^2)")
      ->check(mmm::IsMember({"small", "medium", "large"}));
  cli.add_option("--obstacles", spec.obstacles, "Number of boxes and pillars")->capture_default_str();
  cli.add_option("--seed", spec.seed, "Random seed")->capture_default_str();
  cli.add_option("--resolution", spec.resolution, "Voxel size, metres")->capture_default_str();
  cli.add_option("--start", start, "Start position x,y kept clear of obstacles (default: the centre)")->type_name("X,Y");
  cli.add_option("--start-clear", spec.start_clear, "Radius kept free around the start, metres")->capture_default_str();
  cli.add_option("-o,--output", output, "Output file: .bt, .pcd or .ply (- for stdout with --format)")->required();
  cli.add_option("--format", format, "Output format when it cannot be told from the file name")
      ->check(mmm::IsMember({"bt", "pcd", "ply"}));
  return tool.run(
      argc, argv,
      [&] {
        if (!preset.empty()) {
          const auto p = mmm::world::presetSpec(preset);
          spec.size = p.size;
          if (cli.count("--obstacles") == 0) spec.obstacles = p.obstacles;
        }
        if (!size.empty()) {
          const auto v = mmm::parseNumbers(size, 'x', 3, 3, "--size");
          spec.size = mmm::Vec3(v[0], v[1], v[2]);
        }
        if (!start.empty()) {
          const auto v = mmm::parseNumbers(start, ',', 2, 2, "--start");
          spec.start_x = v[0];
          spec.start_y = v[1];
        }
        if (format.empty()) {
          const std::string ext = mmm::extensionOf(output);
          if (ext == ".bt" || ext == ".pcd" || ext == ".ply") format = ext.substr(1);
          else throw mmm::UsageError("-o: cannot tell the format from '" + output + "'; name a .bt, .pcd or .ply file or give --format");
        }
      },
      [&] {
        const auto t0 = std::chrono::steady_clock::now();
        const mmm::world::World w = mmm::world::generateWorld(spec);
        tool.setTiming("generate", mmm::msSince(t0));
        const std::string comment = "mmm-world seed " + std::to_string(spec.seed);
        mmm::Bytes bytes;
        if (format == "bt") bytes = mmm::map::writeOctomapBinary(w.grid);
        else if (format == "pcd") bytes = mmm::map::writePcdBinary(mmm::map::occupiedCentres(w.grid), comment);
        else bytes = mmm::map::writePlyPoints(mmm::map::occupiedCentres(w.grid), comment);
        mmm::writeOutput(output, bytes);
        tool.setCount("pillars", w.pillars);
        tool.setCount("boxes", w.boxes);
        tool.setCount("obstacles_skipped", w.skipped);
        tool.setCount("filled_pocket_voxels", w.filled_pockets);
        tool.setCount("voxels_free", w.grid.count(mmm::map::Occupancy::free));
        tool.setCount("voxels_occupied", w.grid.count(mmm::map::Occupancy::occupied));
        tool.summary()["start"] = {w.start.x(), w.start.y(), w.start.z()};
        tool.summary()["size"] = {spec.size.x(), spec.size.y(), spec.size.z()};
        tool.summary()["bytes"] = bytes.size();
        if (w.skipped > 0) tool.warn(std::to_string(w.skipped) + " obstacles found no place outside the start area");
      });
}
