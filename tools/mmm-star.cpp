// mmm-star: star-convex free-space polytopes from a map and one or many poses (paper III-A).
#include <chrono>
#include <cmath>

#include "core/error.hpp"
#include "core/file_io.hpp"
#include "core/parse.hpp"
#include "core/tool.hpp"
#include "formats/records.hpp"
#include "freespace/cast_polytope.hpp"
#include "freespace/star_convex_polytope.hpp"
#include "map/map_io.hpp"

namespace {

struct Pose {
  mmm::Vec3 p;
  double yaw = 0;
};

Pose poseFrom(const std::vector<double>& v) {
  return Pose{mmm::Vec3(v[0], v[1], v[2]), v.size() > 3 ? v[3] : 0.0};
}

// One pose a line, x,y,z[,yaw]; blank lines and '#' comments skipped.
std::vector<Pose> readPoses(const std::string& path) {
  const mmm::Bytes b = mmm::readInput(path);
  std::vector<Pose> out;
  mmm::forEachDataLine(std::string(b.begin(), b.end()), path, [&](const std::string& line, const std::string&) {
    out.push_back(poseFrom(mmm::parseNumbers(line, ',', 3, 4, "pose")));
  });
  if (out.empty()) throw mmm::Error(mmm::ExitCode::data, path + ": no poses");
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  mmm::Tool tool("mmm-star", "Sample star-convex free-space polytopes in a map (paper III-A) and write them in "
                             "the compact ray encoding.");
  std::string map_path, pose_text, poses_path, output, band_text, layout = "stream";
  mmm::freespace::StarOptions o;
  mmm::map::MapLoadOptions mo;
  std::uint32_t robot = 0, sequence = 0;
  double stamp = 0;
  auto& cli = tool.cli();
  cli.add_option("--map", map_path, "Map: .bt, .ot, .pcd or .ply (- for stdin)")->required();
  cli.add_option("--pose", pose_text, "Robot position and yaw (radians): x,y,z[,yaw]")->type_name("X,Y,Z[,YAW]");
  cli.add_option("--poses", poses_path, "File of poses, one x,y,z[,yaw] a line: one polytope each, one map load");
  cli.add_option("--robot", robot, "Robot id")->capture_default_str();
  cli.add_option("--sequence", sequence, "Sequence number of the (first) polytope; --poses counts up from it")
      ->capture_default_str();
  cli.add_option("--stamp", stamp, "Time stamp, seconds")->capture_default_str();
  cli.add_option("--range", o.range, "Sensor range R: radius of the outer ring, metres")->capture_default_str();
  cli.add_option("--fov-h", o.fov_h, "Horizontal field of view, degrees")->capture_default_str();
  cli.add_option("--fov-v", o.fov_v, "Vertical field of view, degrees")->capture_default_str();
  cli.add_option("--band", band_text, "Height band z_min,z_max (absolute, metres); default: the robot's height -1 m to +1 m")
      ->type_name("ZMIN,ZMAX");
  cli.add_option("--rings", o.rings, "Rings of sample points, radii R, R/2, R/4, ...")->capture_default_str();
  cli.add_option("--rays-h", o.rays_h, "Azimuths per ring")->capture_default_str();
  cli.add_option("--rays-v", o.rays_v, "Heights per ring and azimuth")->capture_default_str();
  cli.add_option("--refine-distance", o.refine_distance, "Bisect neighbouring rays whose end points are further apart, metres")
      ->capture_default_str();
  cli.add_option("--refine-angle", o.refine_angle, "Bisect neighbouring rays whose directions are further apart, degrees")
      ->capture_default_str();
  cli.add_option("--refine-depth", o.refine_depth, "At most this many bisections of one neighbour pair")->capture_default_str();
  cli.add_option("--margin", o.margin, "Rays stopped by a voxel end this far short of it, metres (negative: two voxels)")
      ->capture_default_str();
  cli.add_option("--safety-rounds", o.safety_rounds, "At most this many rounds of probing hull edges and facets against the map (they stop at one that changes nothing)")
      ->capture_default_str();
  cli.add_option("--quantum", o.quantum, "Range quantum of the stored form, metres")->capture_default_str();
  cli.add_option("--resolution", mo.resolution, "Voxel size for point-cloud maps, metres")->capture_default_str();
  cli.add_option("--inflate", mo.inflate, "Grow the map's obstacles by this radius first (the robot's size), metres")
      ->capture_default_str();
  cli.add_option("--layout", layout, "With --poses: write a stream of polytope files, or one library")
      ->check(mmm::IsMember({"stream", "library"}))->capture_default_str();
  cli.add_option("-o,--output", output, "Output file (- for stdout)")->required();
  std::vector<Pose> poses;
  return tool.run(
      argc, argv,
      [&] {
        if (pose_text.empty() == poses_path.empty()) throw mmm::UsageError("give exactly one of --pose and --poses");
        if (!pose_text.empty()) poses.push_back(poseFrom(mmm::parseNumbers(pose_text, ',', 3, 4, "--pose")));
        if (!band_text.empty()) {
          const auto b = mmm::parseNumbers(band_text, ',', 2, 2, "--band");
          o.band = std::make_pair(b[0], b[1]);
        }
        if (!std::isfinite(stamp)) throw mmm::UsageError("--stamp must be a finite number");
        mmm::map::checkLoadOptions(mo);
        mmm::freespace::validateOptions(o);
      },
      [&] {
        if (!poses_path.empty()) {
          poses = readPoses(poses_path);
          tool.addInput(poses_path);
        }
        auto t0 = std::chrono::steady_clock::now();
        const std::string map_name = mmm::isStdio(map_path) ? "<stdin>" : map_path;
        const mmm::map::VoxelGrid grid = mmm::map::loadMap(map_path, mo);
        tool.addInput(map_name);
        tool.setTiming("map_load", mmm::msSince(t0));
        t0 = std::chrono::steady_clock::now();
        mmm::Bytes out;
        mmm::formats::LibraryFile lib;
        lib.header.owner = robot;
        // The map's voxel grid (VGRD), for the packets that will carry these polytopes (ZPVC).
        lib.voxels = mmm::freespace::voxelFacesOf(grid, o.margin);
        double volume = 0;
        std::size_t rays = 0, refinement = 0;
        for (std::size_t i = 0; i < poses.size(); ++i) {
          mmm::freespace::CastStats st;
          const mmm::freespace::PolytopeId id{robot, sequence + std::uint32_t(i), stamp};
          // The mesh comes back as every reader will rebuild it: a degenerate polytope is refused here.
          mmm::freespace::StarConvexPolytope poly;
          auto rec = mmm::freespace::castPolytope(grid, map_name, poses[i].p, poses[i].yaw, o, id, &st, &poly);
          volume += poly.volume();
          rays += rec.rayCount();
          refinement += st.refinement_rays;
          if (layout == "library" && !poses_path.empty()) {
            lib.polytopes.push_back(std::move(rec));
          } else {
            const mmm::Bytes b = mmm::formats::writePolytopeFile(rec, lib.voxels);
            out.insert(out.end(), b.begin(), b.end());
          }
        }
        if (layout == "library" && !poses_path.empty()) {
          lib.versions = {{robot, sequence + std::uint32_t(poses.size())}};
          out = mmm::formats::writeLibraryFile(lib);
        }
        tool.setTiming("polytopes", mmm::msSince(t0));
        mmm::writeOutput(output, out);
        tool.setCount("polytopes", poses.size());
        tool.setCount("rays", rays);
        tool.setCount("refinement_rays", refinement);
        tool.setCount("volume_m3", volume);
        tool.summary()["bytes"] = out.size();
      });
}
