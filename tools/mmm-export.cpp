// mmm-export: polytopes (a polytope file, a stream, or a library) as a mesh for viewers. The format
// follows the output's extension: .ply (ours, binary, with scalar_* properties), .obj (+ .mtl), .glb.
#include <filesystem>

#include "core/error.hpp"
#include "core/file_io.hpp"
#include "core/tool.hpp"
#include "export/mesh_export.hpp"
#include "formats/container.hpp"
#include "formats/records.hpp"

int main(int argc, char** argv) {
  mmm::Tool tool("mmm-export", "Export polytopes or a library as a mesh: PLY (binary, with scalar_obstacle, "
                               "scalar_frontier, scalar_robot, scalar_polytope, scalar_cluster and the elements viewpoint "
                               "and super_viewpoint), OBJ or glTF binary (viewpoints as arrows), by the output's extension.");
  std::string input, output, format;
  mmm::frontier::FrontierRule rule;
  auto& cli = tool.cli();
  cli.add_option("input", input, "A polytope file, a stream of them, or a library (- for stdin)")->required();
  cli.add_option("-o,--output", output, "Output .ply, .obj or .glb (- for stdout with --format ply)")->required();
  cli.add_option("--format", format, "Output format when the name does not tell")->check(CLI::IsMember({"ply", "obj", "glb"}));
  cli.add_option("--d-thr", rule.d_thr, "Frontier rule: an edge longer than this spans a depth discontinuity, metres")
      ->capture_default_str();
  cli.add_option("--steep-angle", rule.steep_angle, "Frontier rule: a facet seen this far from face-on is edge-on, degrees")
      ->capture_default_str();
  return tool.run(
      argc, argv,
      [&] {
        if (format.empty()) {
          const std::string ext = mmm::extensionOf(output);
          if (ext == ".ply" || ext == ".obj" || ext == ".glb") format = ext.substr(1);
          else throw mmm::UsageError("-o: cannot tell the format from '" + output + "' (.ply, .obj or .glb)");
        }
        if (mmm::isStdio(output) && format == "obj") throw mmm::UsageError("OBJ needs a file name for its .mtl");
        if (!(rule.d_thr > 0) || !(rule.steep_angle > 0 && rule.steep_angle <= 90))
          throw mmm::UsageError("--d-thr must be positive and --steep-angle in (0, 90]");
      },
      [&] {
        const std::string name = mmm::isStdio(input) ? "<stdin>" : input;
        const mmm::Bytes bytes = mmm::readInput(input);
        tool.addInput(name);
        const auto containers = mmm::formats::parseStream(bytes, name);
        mmm::exporter::ExportMesh all;
        std::size_t polytopes = 0;
        if (containers.size() == 1 && containers[0].kind == mmm::formats::Kind::library) {
          // A library: its live frontiers after deletion (computed now if it kept none), its
          // clusters, viewpoints and super viewpoints when it has them.
          auto file = mmm::formats::readLibraryFile(containers[0], name);
          const mmm::formats::SfiRecords sfi = std::move(file.sfi);
          const auto lib = mmm::frontier::EnvironmentLibrary::fromFile(std::move(file), name, rule);
          all = mmm::exporter::libraryMesh(lib, &sfi);
          polytopes = lib.size();
          tool.setCount("frontiers", lib.frontierCount());
          tool.setCount("clusters", sfi.clusters.size());
          tool.setCount("viewpoints", sfi.viewpoints.size());
          tool.setCount("super_viewpoints", sfi.super_viewpoints.size());
        } else {
          std::vector<mmm::formats::PolytopeRecord> recs;
          for (const auto& c : containers) {
            if (c.kind != mmm::formats::Kind::polytope)
              throw mmm::DataError(name, c.offset, std::string("cannot export a ") + mmm::formats::kindName(c.kind) +
                                                       (c.kind == mmm::formats::Kind::library ? " inside a stream" : ""));
            recs.push_back(mmm::formats::readPolytopeFile(c, name).polytope);
          }
          all = mmm::exporter::polytopesMesh(recs, rule, name);
          polytopes = recs.size();
        }
        if (format == "ply") {
          mmm::writeOutput(output, mmm::exporter::writePly(all, "mmm-export " + std::string(mmm::version())));
        } else {
          const std::filesystem::path out(output);
          const std::string mtl = out.stem().string() + ".mtl";
          // OBJ and glTF have no custom elements: viewpoints become arrows.
          const auto res = mmm::exporter::writeWithAssimp(mmm::exporter::withMarkerArrows(all), format, mtl);
          if (format == "obj") mmm::writeOutput((out.parent_path() / mtl).string(), res.mtl, false);
          mmm::writeOutput(output, res.main);
        }
        tool.setCount("polytopes", polytopes);
        tool.setCount("vertices", all.vertices.size());
        tool.setCount("faces", all.faces.size());
      });
}
