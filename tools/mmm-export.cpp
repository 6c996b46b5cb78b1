// mmm-export: polytopes (a polytope file, a stream, or a library), missions and routes as a mesh for
// viewers. The format follows the output's extension: .ply (ours, binary, with scalar_* properties and
// custom elements), .obj (+ .mtl) and .glb through assimp.
#include <algorithm>
#include <filesystem>

#include "core/error.hpp"
#include "core/file_io.hpp"
#include "core/tool.hpp"
#include "export/mesh_export.hpp"
#include "export/route_lines.hpp"
#include "formats/container.hpp"
#include "formats/records.hpp"

namespace {
const std::vector<std::string> kLayers = {"polytopes", "frontiers", "clusters", "viewpoints", "super-viewpoints", "routes", "mission"};
}

int main(int argc, char** argv) {
  mmm::Tool tool("mmm-export", "Export polytopes, a library, missions and routes as a mesh: PLY (binary, with scalar_obstacle, "
                               "scalar_frontier, scalar_robot, scalar_polytope, scalar_cluster and the elements edge, viewpoint, "
                               "super_viewpoint and rendezvous), OBJ with its .mtl, or glTF binary (viewpoints as arrows), by the "
                               "output's extension.");
  std::string input, output, format, colour, mission_path;
  std::vector<std::string> include, route_paths;
  mmm::frontier::FrontierRule rule;
  auto& cli = tool.cli();
  cli.add_option("input", input, "A polytope file, a stream of them, or a library (- for stdin)")->required();
  cli.add_option("-o,--output", output, "Output .ply, .obj or .glb (- for stdout with --format ply)")->required();
  cli.add_option("--format", format, "Output format when the name does not tell")->check(mmm::IsMember({"ply", "obj", "glb"}));
  cli.add_option("--include", include,
                 "What goes in, comma-separated: polytopes (facets that are not live frontiers), frontiers, clusters "
                 "(the clustered frontiers), viewpoints, super-viewpoints, routes, mission (default: all the inputs have)")
      ->delimiter(',')
      ->check(mmm::IsMember(kLayers));
  cli.add_option("--colour", colour,
                 "Facet colours: kind (frontier orange, surface grey, other light blue; a polytope's default), robot, or "
                 "cluster (as robot, clustered frontiers a colour per cluster; a library's default)")
      ->check(mmm::IsMember({"kind", "robot", "cluster"}));
  cli.add_option("--mission", mission_path, "A mission (mmm-plan meeting): its routes as lines, its rendezvous as a marker");
  cli.add_option("--route", route_paths, "A lonely route (mmm-plan lonely) as a line; repeat for several");
  cli.add_option("--d-thr", rule.d_thr, "Frontier rule: an edge longer than this spans a depth discontinuity, metres")
      ->capture_default_str();
  cli.add_option("--steep-angle", rule.steep_angle, "Frontier rule: a facet seen this far from face-on is edge-on, degrees")
      ->capture_default_str();
  mmm::exporter::ExportContent content;
  bool routes = true, mission = true;
  return tool.run(
      argc, argv,
      [&] {
        if (format.empty()) {
          const std::string ext = mmm::extensionOf(output);
          if (ext == ".ply" || ext == ".obj" || ext == ".glb") format = ext.substr(1);
          else throw mmm::UsageError(std::string("-o: cannot tell the format from '").append(output).append("' (.ply, .obj or .glb)"));
        }
        if (mmm::isStdio(output) && format == "obj") throw mmm::UsageError("OBJ needs a file name for its .mtl");
        if (!(rule.d_thr > 0) || !(rule.steep_angle > 0 && rule.steep_angle <= 90))
          throw mmm::UsageError("--d-thr must be positive and --steep-angle in (0, 90]");
        if (!include.empty()) {
          auto has = [&](const char* k) { return std::find(include.begin(), include.end(), k) != include.end(); };
          content = {has("polytopes"), has("frontiers"), has("clusters"), has("viewpoints"), has("super-viewpoints")};
          routes = has("routes");
          mission = has("mission");
          if (routes && route_paths.empty()) throw mmm::UsageError("--include routes: give the routes with --route");
          if (mission && mission_path.empty()) throw mmm::UsageError("--include mission: give the mission with --mission");
        }
      },
      [&] {
        const std::string name = mmm::isStdio(input) ? "<stdin>" : input;
        const mmm::Bytes bytes = mmm::readInput(input);
        tool.addInput(name);
        const auto containers = mmm::formats::parseStream(bytes, name);
        mmm::exporter::ExportMesh all;
        std::size_t polytopes = 0;
        const bool explicit_layers = !include.empty();
        if (containers.size() == 1 && containers[0].kind == mmm::formats::Kind::library) {
          // A library: its live frontiers after deletion (computed now if it kept none), its
          // clusters, viewpoints and super viewpoints when it has them.
          auto file = mmm::formats::readLibraryFile(containers[0], name);
          const mmm::formats::SfiRecords sfi = std::move(file.sfi);
          if (explicit_layers && content.clusters && !sfi.has_clusters)
            throw mmm::DataError(name, "--include clusters: the library has no clusters (mmm-cluster adds them)");
          if (explicit_layers && (content.viewpoints || content.super_viewpoints) && !sfi.has_viewpoints)
            throw mmm::DataError(name, "--include viewpoints: the library has no viewpoints (mmm-viewpoint adds them)");
          const auto lib = mmm::frontier::EnvironmentLibrary::fromFile(std::move(file), name, rule);
          const auto how = colour == "kind" ? mmm::exporter::Colouring::kind
                           : colour == "robot" ? mmm::exporter::Colouring::robot
                                               : mmm::exporter::Colouring::cluster;
          all = mmm::exporter::libraryMesh(lib, &sfi, content, how);
          polytopes = lib.size();
          tool.setCount("frontiers", lib.frontierCount());
          tool.setCount("clusters", sfi.clusters.size());
          tool.setCount("viewpoints", sfi.viewpoints.size());
          tool.setCount("super_viewpoints", sfi.super_viewpoints.size());
        } else {
          if (explicit_layers && (content.clusters || content.viewpoints || content.super_viewpoints))
            throw mmm::UsageError(name + ": polytopes have no clusters or viewpoints (export a library for them)");
          if (colour == "cluster") throw mmm::UsageError(name + ": polytopes have no clusters: --colour kind or robot");
          std::vector<mmm::formats::PolytopeRecord> recs;
          for (const auto& c : containers) {
            if (c.kind != mmm::formats::Kind::polytope)
              throw mmm::DataError(name, c.offset, std::string("cannot export a ") + mmm::formats::kindName(c.kind) +
                                                       (c.kind == mmm::formats::Kind::library ? " inside a stream" : ""));
            recs.push_back(mmm::formats::readPolytopeFile(c, name).polytope);
          }
          all = mmm::exporter::polytopesMesh(recs, rule, name, content,
                                             colour == "robot" ? mmm::exporter::Colouring::robot : mmm::exporter::Colouring::kind);
          polytopes = recs.size();
        }
        if (mission && !mission_path.empty()) {
          mmm::exporter::addMission(all, mmm::plan::loadMissionFile(mission_path));
          tool.addInput(mission_path);
        }
        if (routes)
          for (const auto& r : route_paths) {
            mmm::exporter::addRoute(all, mmm::plan::loadRouteFile(r));
            tool.addInput(r);
          }
        std::size_t markers = 0;
        for (const auto& e : all.elements) markers += e.markers.size();
        if (all.faces.empty() && all.edges.empty() && markers == 0)
          throw mmm::UsageError(name + ": nothing to export (--include leaves no facets, lines or markers)");
        tool.setCount("polytopes", polytopes);
        if (format == "ply") {
          mmm::writeOutput(output, mmm::exporter::writePly(all, std::string("mmm-export ").append(mmm::version())));
          tool.setCount("vertices", all.vertices.size());
          tool.setCount("faces", all.faces.size());
          tool.setCount("edges", all.edges.size());
          tool.setCount("markers", markers);
        } else {
          const std::filesystem::path out(output);
          const std::string mtl = out.stem().string() + ".mtl";
          // OBJ and glTF have no custom elements: viewpoints become arrows.
          const auto res = mmm::exporter::writeWithAssimp(mmm::exporter::withMarkerArrows(all), format, mtl);
          if (format == "obj") mmm::writeOutput((out.parent_path() / mtl).string(), res.mtl, false);
          mmm::writeOutput(output, res.main);
          // What a reader finds in the file: vertices per colour group, arrows' triangles included.
          tool.setCount("vertices", res.vertices);
          tool.setCount("faces", res.triangles);
          tool.setCount("edges", res.lines);
          tool.setCount("meshes", res.meshes);
          tool.setCount("markers", markers);
        }
      });
}
