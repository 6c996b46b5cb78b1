// mmm-info: what a file is and holds (any mmm file, OctoMap .bt/.ot, PCD, PLY), as text or JSON.
#include <iostream>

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
  cli.add_option("--resolution", opt.resolution, "Voxel size for describing point clouds as worlds, metres")
      ->capture_default_str()->check(CLI::Range(0.005, 10.0));
  return tool.run(argc, argv, nullptr, [&] {
    nlohmann::json all = nlohmann::json::array();
    for (const auto& f : files) {
      const mmm::Bytes bytes = mmm::readInput(f);
      all.push_back(mmm::info::describeFile(bytes, mmm::isStdio(f) ? "<stdin>" : f, opt));
    }
    // Everything is described before anything is printed: a bad file leaves no partial output.
    if (json) {
      std::cout << (all.size() == 1 ? all[0] : all).dump(2) << '\n';
    } else {
      for (const auto& d : all) std::cout << mmm::info::formatText(d);
    }
  });
}
