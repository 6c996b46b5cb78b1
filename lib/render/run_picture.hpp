#pragma once
// A top-down picture of a simulated run (mmm-render; issue 9): the floor plan of run.json coloured
// by the robot that explored each part first, the robots' trajectories, the start, the meetings
// (where, when, who) and a legend with a scale bar. One drawing, two outputs: SVG (text, every
// label) and PNG (libpng; labels in a built-in 5x7 pixel font).
#include <string>

#include <nlohmann/json.hpp>

#include "core/bytes.hpp"

namespace mmm::render {

struct PictureOptions {
  double pixels_per_metre = 0;  // 0: the longer side of the floor plan becomes `longest_side` pixels
  int longest_side = 1000;
  bool meeting_labels = true;
};

// The picture of `run` (run.json as mmm-sim writes it; `name` for messages). Throws DataError naming
// the field when run.json lacks what the picture needs.
Bytes renderRunSvg(const nlohmann::json& run, const std::string& name, const PictureOptions& o = {});
Bytes renderRunPng(const nlohmann::json& run, const std::string& name, const PictureOptions& o = {});

}  // namespace mmm::render
