#pragma once
// Meshes for people and viewers (DESIGN.md section 3): our strict binary PLY, and OBJ / glTF
// binary through assimp's exporter. Property names every export uses: vertex `scalar_obstacle`;
// face `scalar_obstacle`, `scalar_frontier` (and, for libraries, `scalar_robot`, `scalar_polytope`,
// `scalar_cluster`); elements `viewpoint` and `super_viewpoint`.
#include <array>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "core/bytes.hpp"
#include "core/geometry.hpp"
#include "freespace/star_convex_polytope.hpp"
#include "frontier/environment_library.hpp"
#include "frontier/frontier_rule.hpp"

namespace mmm::exporter {

using Rgb = std::array<std::uint8_t, 3>;

// A point with a viewing direction: a viewpoint or super viewpoint, written as a PLY element of its
// own after `face` (float x y z nx ny nz, int <id_name>) and drawn as an arrow in OBJ and glTF.
struct Marker {
  Vec3 position = Vec3::Zero();
  Vec3 direction = Vec3::UnitX();  // unit
  std::int32_t id = 0;
};
struct MarkerElement {
  std::string element;  // "viewpoint", "super_viewpoint"
  std::string id_name;  // "cluster", "id"
  Rgb colour{0, 0, 0};  // of its arrows in OBJ and glTF
  std::vector<Marker> markers;
};

struct ExportMesh {
  std::vector<Vec3> vertices;
  std::vector<Rgb> vertex_colour;
  std::vector<std::pair<std::string, std::vector<float>>> vertex_scalars;  // name without "scalar_"
  std::vector<std::array<std::uint32_t, 3>> faces;
  std::vector<Rgb> face_colour;
  std::vector<std::pair<std::string, std::vector<float>>> face_scalars;
  // Line segments (routes): PLY's standard `edge` element (int vertex1 vertex2, uchar red green blue,
  // float scalar_robot), OBJ `l` lines and glTF LINES.
  std::vector<std::array<std::uint32_t, 2>> edges;
  std::vector<Rgb> edge_colour;
  std::vector<float> edge_robot;
  std::vector<MarkerElement> elements;
};

// What goes into an export (mmm-export --include). A live frontier facet is kept when `frontiers`,
// or when `clusters` and it belongs to a cluster; every other facet when `polytopes`.
struct ExportContent {
  bool polytopes = true, frontiers = true, clusters = true;
  bool viewpoints = true, super_viewpoints = true;
};

// How facets are coloured (mmm-export --colour). kind: frontier orange, surface grey, other facets
// light blue (a polytope's own export); robot: every facet in its robot's colour, live frontiers
// orange; cluster: as robot, but clustered frontiers in their cluster's colour.
enum class Colouring { kind, robot, cluster };

// One polytope: its used vertices (re-indexed from 0), its facets, obstacle flags, and the frontier
// rule applied to it alone. Colours: frontier facets orange, surface facets grey, others (caps,
// facets touching the robot, outside the region) light blue; obstacle vertices red, free green.
ExportMesh polytopeMesh(const freespace::StarConvexPolytope& p, const frontier::FrontierRule& rule);

// Several polytopes as one mesh: each as polytopeMesh, concatenated, with the face scalars `robot`
// (the polytope's robot id) and `polytope` (its index in `records`); only the facets `content` asks
// for (frontiers by the rule on each polytope alone), coloured by `colouring` (kind or robot).
// Throws DataError naming `file` for a degenerate polytope.
ExportMesh polytopesMesh(const std::vector<formats::PolytopeRecord>& records, const frontier::FrontierRule& rule,
                         const std::string& file, const ExportContent& content = {}, Colouring colouring = Colouring::kind);

// A whole Environment Library: every polytope's facets in canonical (robot, sequence) order,
// coloured by robot, with `frontier` 1 for the live frontier facets (after deletion; coloured
// orange), and the face scalars `obstacle`, `robot`, `polytope` (index in canonical order) and
// `cluster` (the live frontier's cluster id, -1 for other facets and unclustered frontiers). With
// `sfi` (its cluster_of parallel to lib.frontiers()), clustered frontiers take a colour per
// cluster, and the viewpoints and super viewpoints become the elements `viewpoint` (int cluster)
// and `super_viewpoint` (int id). `content` and `colouring` choose what goes in and its colours;
// vertices no kept facet uses are left out.
ExportMesh libraryMesh(const frontier::EnvironmentLibrary& lib, const formats::SfiRecords* sfi = nullptr,
                       const ExportContent& content = {}, Colouring colouring = Colouring::cluster);

// The colour of cluster `id` in exports (distinct hues, none of them the frontier orange).
Rgb clusterColour(std::uint32_t id);
// The colour of robot `id` in exports (eight colours, by id modulo 8; none is the frontier orange).
Rgb robotColour(std::uint32_t id);

// Appends a polyline (a route through free space) to `m` as edges in `colour`, with scalar_robot
// `robot`; its vertices take the colour too and 0 for every vertex scalar.
void addPolyline(ExportMesh& m, const std::vector<Vec3>& points, Rgb colour, std::uint32_t robot);

// `m` with each marker drawn as a small arrow (a four-sided pyramid, 0.6 m long, pointing along
// its direction) in its element's colour: for OBJ and glTF, which have no custom elements.
ExportMesh withMarkerArrows(const ExportMesh& m);

// Binary little-endian PLY: vertex float x y z, uchar red green blue, float scalar_*; face
// list uchar int vertex_indices, uchar red green blue, float scalar_*; `edge` (when there are
// edges); then each marker element.
Bytes writePly(const ExportMesh& m, const std::string& comment = "");

// OBJ (with its material library) or glTF 2.0 binary, through assimp. `format` is "obj" or "glb".
// Faces (and edges) are grouped by colour, one mesh and material each, since OBJ and glTF colour by
// material; each group is indexed over the distinct positions it uses, so a vertex shared by groups
// of two colours is written once per group, and coinciding vertices (two polytopes from one pose)
// once. Returns the main file's bytes, for OBJ the .mtl bytes (named
// `mtl_name` in the OBJ), and what the file holds, as a reader counts it.
struct AssimpOutput {
  Bytes main;
  Bytes mtl;
  std::size_t vertices = 0, triangles = 0, lines = 0, meshes = 0;
};
AssimpOutput writeWithAssimp(const ExportMesh& m, const std::string& format, const std::string& mtl_name);

}  // namespace mmm::exporter
