// mmm-info: what a file is and holds (any mmm file, OctoMap .bt/.ot, PCD, PLY), as text or JSON.
#include <iostream>

#include "core/error.hpp"
#include "core/file_io.hpp"
#include "core/tool.hpp"
#include "info/describe.hpp"

int main(int argc, char** argv) {
  mmm::Tool tool("mmm-info", "Describe mmm files and maps: kind, version, counts, bounds, resolution, chunks.",
                 /*json_summary=*/false);
  std::vector<std::string> files;
  bool json = false;
  mmm::info::DescribeOptions opt;
  auto& cli = tool.cli();
  cli.add_option("files", files, "Files to describe (- for stdin)")->required()->type_name("FILE...");
  cli.add_flag("--json", json, "Print JSON on stdout instead of text (one object, or an array for several files)");
  cli.add_flag("--full", opt.full, "Include every record (ranges, obstacle bits, ...)");
  bool versions = false;
  cli.add_flag("--versions", versions,
               "Print only the version vector of a library or packet as ROBOT:NEXT[,ROBOT:NEXT...] (none when empty), the "
               "form mmm-merge --for takes");
  cli.add_option("--resolution", opt.resolution, "Voxel size for describing point clouds as worlds, metres")
      ->capture_default_str()->check(mmm::Range(0.005, 10.0));
  return tool.run(argc, argv, nullptr, [&] {
    nlohmann::json all = nlohmann::json::array();
    for (const auto& f : files) {
      const mmm::Bytes bytes = mmm::readInput(f);
      all.push_back(mmm::info::describeFile(bytes, mmm::isStdio(f) ? "<stdin>" : f, opt));
    }
    // Everything is described before anything is printed: a bad file leaves no partial output.
    if (versions) {
      for (const auto& d : all) {
        if (!d.contains("version_vector"))
          throw mmm::DataError(d["file"].get<std::string>(), "has no version vector (not a library or a packet)");
        std::string text;
        for (const auto& e : d["version_vector"]) {
          if (!text.empty()) text += ',';
          text += std::to_string(e["robot"].get<std::uint32_t>());
          text += ':';
          text += std::to_string(e["next_sequence"].get<std::uint32_t>());
        }
        std::cout << (text.empty() ? "none" : text) << '\n';
      }
    } else if (json) {
      std::cout << (all.size() == 1 ? all[0] : all).dump(2) << '\n';
    } else {
      for (const auto& d : all) std::cout << mmm::info::formatText(d);
    }
  });
}
