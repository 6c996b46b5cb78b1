// mmm-render: a top-down picture of a simulated run (run.json from mmm-sim): the area each robot
// explored first in its colour, the trajectories, the start, the meetings with their times, a
// legend and a scale bar. SVG or PNG, by the output's extension or --format.
#include <nlohmann/json.hpp>

#include "core/error.hpp"
#include "core/file_io.hpp"
#include "core/tool.hpp"
#include "render/run_picture.hpp"

int main(int argc, char** argv) {
  mmm::Tool tool("mmm-render", "Draw a top-down picture of a simulated run (run.json from mmm-sim) as SVG or PNG.");
  std::string input, output, format;
  mmm::render::PictureOptions o;
  bool no_labels = false;
  auto& cli = tool.cli();
  cli.add_option("run", input, "run.json from mmm-sim --json (- for stdin)")->required();
  cli.add_option("-o,--output", output, "The picture: .svg or .png (- for stdout with --format)")->required();
  cli.add_option("--format", format, "svg or png, when the output's name does not tell")->check(CLI::IsMember({"svg", "png"}));
  cli.add_option("--pixels-per-metre", o.pixels_per_metre, "Scale (default: the longer side of the floor plan --longest-side pixels)");
  cli.add_option("--longest-side", o.longest_side, "Pixels along the floor plan's longer side when no scale is given")->capture_default_str();
  cli.add_flag("--no-meeting-labels", no_labels, "Mark the meetings without their numbers and times");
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
        nlohmann::json run;
        try {
          run = nlohmann::json::parse(in.begin(), in.end());
        } catch (const nlohmann::json::parse_error& e) {
          throw mmm::DataError(name, e.byte, std::string("not JSON: ") + e.what());
        }
        const mmm::Bytes picture = format == "svg" ? mmm::render::renderRunSvg(run, name, o) : mmm::render::renderRunPng(run, name, o);
        mmm::writeOutput(output, picture);
        tool.setCount("bytes", picture.size());
      });
}
