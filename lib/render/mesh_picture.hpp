#pragma once
// Pictures of libraries, polytopes, missions and routes (mmm-render LIB.mmm; issue 10): the mesh
// mmm-export builds (exporter::libraryMesh or polytopesMesh, with addMission / addRoute), drawn as
// a plan seen from above (x right, y up) or from the side (x right, z up). Layers, bottom to top:
// the free space each robot's polytopes cover (its colour, light), their obstacle facets (its
// colour, dark), the live frontier facets (orange, or their cluster's colour), routes (the robot's
// colour), viewpoints (small magenta discs), super viewpoints (yellow) and the rendezvous (white
// disc, with its time when known); then a legend and a scale bar.
#include <string>

#include "core/bytes.hpp"
#include "export/mesh_export.hpp"

namespace mmm::render {

enum class View { top, side };

struct MeshPictureOptions {
  View view = View::top;
  double pixels_per_metre = 0;  // 0: the longer side of the drawing becomes `longest_side` pixels
  int longest_side = 1000;
  std::string title;            // the legend's first line
  double meeting_time = -1;     // the rendezvous' time T_c, s (< 0: not shown)
};

// The picture of `m` as SVG or PNG (`name` for messages). Throws UsageError when the picture would
// be larger than 100 megapixels, DataError (naming `name`) when `m` has nothing to draw.
Bytes renderMeshSvg(const exporter::ExportMesh& m, const std::string& name, const MeshPictureOptions& o = {});
Bytes renderMeshPng(const exporter::ExportMesh& m, const std::string& name, const MeshPictureOptions& o = {});

}  // namespace mmm::render
