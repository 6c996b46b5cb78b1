#pragma once
// Meshes for people and viewers (DESIGN.md section 3): our strict binary PLY, and OBJ / glTF
// binary through assimp's exporter. Property names every export uses: vertex `scalar_obstacle`;
// face `scalar_obstacle`, `scalar_frontier` (and, for libraries, `scalar_robot`, `scalar_polytope`).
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

struct ExportMesh {
  std::vector<Vec3> vertices;
  std::vector<Rgb> vertex_colour;
  std::vector<std::pair<std::string, std::vector<float>>> vertex_scalars;  // name without "scalar_"
  std::vector<std::array<std::uint32_t, 3>> faces;
  std::vector<Rgb> face_colour;
  std::vector<std::pair<std::string, std::vector<float>>> face_scalars;
};

// One polytope: its used vertices (re-indexed from 0), its facets, obstacle flags, and the frontier
// rule applied to it alone. Colours: frontier facets orange, surface facets grey, others (caps,
// facets touching the robot, outside the region) light blue; obstacle vertices red, free green.
ExportMesh polytopeMesh(const freespace::StarConvexPolytope& p, const frontier::FrontierRule& rule);

// Several polytopes as one mesh: each as polytopeMesh, concatenated, with the face scalars `robot`
// (the polytope's robot id) and `polytope` (its index in `records`). Throws DataError naming `file`
// for a degenerate polytope.
ExportMesh polytopesMesh(const std::vector<formats::PolytopeRecord>& records, const frontier::FrontierRule& rule,
                         const std::string& file);

// A whole Environment Library: every polytope's facets in canonical (robot, sequence) order,
// coloured by robot, with `frontier` 1 for the live frontier facets (after deletion; coloured
// orange), and the face scalars `obstacle`, `robot` and `polytope` (index in canonical order).
ExportMesh libraryMesh(const frontier::EnvironmentLibrary& lib);

// Binary little-endian PLY: vertex float x y z, uchar red green blue, float scalar_*; face
// list uchar int vertex_indices, uchar red green blue, float scalar_*.
Bytes writePly(const ExportMesh& m, const std::string& comment = "");

// OBJ (with its material library) or glTF 2.0 binary, through assimp. `format` is "obj" or "glb".
// Returns the main file's bytes and, for OBJ, the .mtl bytes (named `mtl_name` in the OBJ).
struct AssimpOutput {
  Bytes main;
  Bytes mtl;
};
AssimpOutput writeWithAssimp(const ExportMesh& m, const std::string& format, const std::string& mtl_name);

}  // namespace mmm::exporter
