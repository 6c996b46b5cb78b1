// mmm-render: pictures for people. A simulated run (run.json from mmm-sim): the area each robot
// explored first in its colour, the trajectories, the start, the meetings with their times. A
// library, polytopes or a mission (with --mission and --route on top): the free space by robot, the
// frontiers, viewpoints, routes and rendezvous, seen from above or from the side. Each with a legend
// and a scale bar; SVG or PNG, by the output's extension or --format.
#include <algorithm>
#include <cctype>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "core/error.hpp"
#include "core/file_io.hpp"
#include "core/json_input.hpp"
#include "core/tool.hpp"
#include "export/mesh_export.hpp"
#include "export/route_lines.hpp"
#include "formats/container.hpp"
#include "formats/records.hpp"
#include "plan/mission.hpp"
#include "render/mesh_picture.hpp"
#include "render/run_picture.hpp"

int main(int argc, char** argv) {
  mmm::Tool tool("mmm-render", "Draw a simulated run (run.json from mmm-sim), a library, polytopes or a mission (.mmm) as an SVG "
                               "or PNG picture with a legend and a scale bar: runs from above, the others from above or the side.");
  std::string input, output, format, view = "top", mission_path;
  std::vector<std::string> route_paths;
  mmm::render::PictureOptions o;
  bool no_labels = false;
  auto& cli = tool.cli();
  cli.add_option("input", input, "run.json from mmm-sim --json, or a library, polytope stream, mission or route .mmm (- for stdin)")->required();
  cli.add_option("-o,--output", output, "The picture: .svg or .png (- for stdout with --format)")->required();
  cli.add_option("--format", format, "svg or png, when the output's name does not tell")->check(mmm::IsMember({"svg", "png"}));
  cli.add_option("--view", view, "For .mmm input: top (x-y) or side (x-z)")->check(mmm::IsMember({"top", "side"}))->capture_default_str();
  cli.add_option("--mission", mission_path, "For .mmm input: a mission to draw over it (routes, rendezvous and its time)");
  cli.add_option("--route", route_paths, "For .mmm input: a lonely route to draw over it; repeat for several");
  cli.add_option("--pixels-per-metre", o.pixels_per_metre, "Scale (default: the longer side of the drawing --longest-side pixels)");
  cli.add_option("--longest-side", o.longest_side, "Pixels along the drawing's longer side when no scale is given")->capture_default_str();
  cli.add_flag("--no-meeting-labels", no_labels, "Runs: mark the meetings without their numbers and times");
  return tool.run(
      argc, argv,
      [&] {
        if (format.empty()) format = mmm::extensionOf(output) == ".svg" ? "svg" : mmm::extensionOf(output) == ".png" ? "png" : "";
        if (format != "svg" && format != "png") throw mmm::UsageError("-o " + output + ": say --format svg or png (the name ends in neither)");
        if (!(o.pixels_per_metre >= 0) || o.pixels_per_metre > 200) throw mmm::UsageError("--pixels-per-metre must be in [0, 200] (0: from --longest-side)");
        if (o.longest_side < 100 || o.longest_side > 20000) throw mmm::UsageError("--longest-side must be in [100, 20000]");
        o.meeting_labels = !no_labels;
      },
      [&] {
        const mmm::Bytes in = mmm::readInput(input);
        const std::string name = mmm::isStdio(input) ? "<stdin>" : input;
        tool.addInput(name);
        mmm::Bytes picture;
        const auto first = std::find_if(in.begin(), in.end(), [](std::uint8_t c) { return !std::isspace(c); });
        if (first != in.end() && *first == '{') {
          if (view != "top" || !mission_path.empty() || !route_paths.empty())
            throw mmm::UsageError(name + ": a run is drawn from above, without --mission or --route");
          const nlohmann::json run = mmm::parseJson(std::string_view(reinterpret_cast<const char*>(in.data()), in.size()), name);
          picture = mmm::interpretJson(name, [&] {
            return format == "svg" ? mmm::render::renderRunSvg(run, name, o) : mmm::render::renderRunPng(run, name, o);
          });
        } else {
          // The same mesh mmm-export writes, drawn.
          const auto containers = mmm::formats::parseStream(in, name);
          mmm::exporter::ExportMesh mesh;
          mmm::render::MeshPictureOptions mo;
          mo.view = view == "top" ? mmm::render::View::top : mmm::render::View::side;
          mo.pixels_per_metre = o.pixels_per_metre;
          mo.longest_side = o.longest_side;
          std::string title;
          auto withMission = [&](const mmm::plan::MissionFile& m) {
            mmm::exporter::addMission(mesh, m);
            mo.meeting_time = m.meeting_time;
          };
          if (containers.size() == 1 && containers[0].kind == mmm::formats::Kind::library) {
            auto file = mmm::formats::readLibraryFile(containers[0], name);
            const mmm::formats::SfiRecords sfi = std::move(file.sfi);
            const auto lib = mmm::frontier::EnvironmentLibrary::fromFile(std::move(file), name);
            mesh = mmm::exporter::libraryMesh(lib, &sfi);
            title = "LIBRARY: " + std::to_string(lib.size()) + " POLYTOPES, " + std::to_string(lib.frontierCount()) + " FRONTIERS";
            tool.setCount("polytopes", lib.size());
          } else if (containers.size() == 1 && containers[0].kind == mmm::formats::Kind::mission) {
            const auto m = mmm::plan::readMissionFile(containers[0], name);
            withMission(m);
            title = "MISSION: " + std::to_string(m.routes.size()) + " ROUTES";
          } else if (containers.size() == 1 && containers[0].kind == mmm::formats::Kind::route) {
            const auto r = mmm::plan::readRouteFile(containers[0], name);
            mmm::exporter::addRoute(mesh, r);
            mo.meeting_time = r.deadline;
            title = "ROUTE OF ROBOT " + std::to_string(r.robot);
          } else {
            std::vector<mmm::formats::PolytopeRecord> recs;
            for (const auto& c : containers) {
              if (c.kind != mmm::formats::Kind::polytope)
                throw mmm::DataError(name, c.offset, std::string("cannot draw a ") + mmm::formats::kindName(c.kind) + " inside a stream");
              recs.push_back(mmm::formats::readPolytopeFile(c, name).polytope);
            }
            mesh = mmm::exporter::polytopesMesh(recs, {}, name, {}, mmm::exporter::Colouring::robot);
            title = std::to_string(recs.size()) + " POLYTOPES";
            tool.setCount("polytopes", recs.size());
          }
          if (!mission_path.empty()) {
            withMission(mmm::plan::loadMissionFile(mission_path));
            tool.addInput(mission_path);
          }
          for (const auto& r : route_paths) {
            mmm::exporter::addRoute(mesh, mmm::plan::loadRouteFile(r));
            tool.addInput(r);
          }
          mo.title = title;
          picture = format == "svg" ? mmm::render::renderMeshSvg(mesh, name, mo) : mmm::render::renderMeshPng(mesh, name, mo);
          tool.setCount("faces", mesh.faces.size());
          tool.setCount("edges", mesh.edges.size());
        }
        mmm::writeOutput(output, picture);
        tool.setCount("bytes", picture.size());
      });
}
