#pragma once
// A star-convex polytope rebuilt from its compact record (paper III-A): ray end points flipped
// through a sphere around the origin, their convex hull (plus the origin), facets mapped back.
// Every reader of the same record builds the same mesh, facet for facet.
#include <array>
#include <cstdint>
#include <random>
#include <vector>

#include "core/geometry.hpp"
#include "formats/records.hpp"

namespace mmm::freespace {

struct StarConvexPolytope {
  formats::PolytopeRecord record;
  Vec3 origin = Vec3::Zero();
  // vertices[i] for i < N is ray i's end point; vertices[N] is the origin.
  std::vector<Vec3> vertices;
  std::vector<std::uint8_t> obstacle;  // per vertex: 1 for an obstacle vertex (S_obs); the origin 0
  // Triangles of the surface, outward (counter-clockwise seen from outside), each rotated so its
  // smallest index comes first, sorted: a canonical order.
  std::vector<std::array<std::uint32_t, 3>> facets;
  double max_radius = 0.0;  // largest distance from the origin to a vertex

  std::uint32_t originIndex() const { return std::uint32_t(vertices.size() - 1); }
  bool touchesOrigin(const std::array<std::uint32_t, 3>& f) const {
    return f[0] == originIndex() || f[1] == originIndex() || f[2] == originIndex();
  }
  // Vertices used by at least one facet (the others lie inside).
  std::vector<std::uint32_t> usedVertices() const;
  double volume() const;
  // Brute force over every tetrahedron (origin, facet); inclusive of the boundary up to `eps`.
  bool contains(const Vec3& p, double eps = 1e-9) const;
  // `n` points uniform in the polytope's volume (a tetrahedron by volume, then uniform inside it).
  std::vector<Vec3> sampleInside(std::mt19937_64& rng, std::size_t n) const;
};

// The points whose convex hull gives the mesh: ray i's end point flipped through a sphere about the
// origin (P' = d (2r - |P|), r = 100 x the longest ray, a per-ray jitter of at most 0.1 mm), and
// the origin last. In the origin's frame (the origin at zero).
std::vector<Vec3> flippedPoints(const formats::PolytopeRecord& record, const std::string& file = "<polytope>");

// Rebuilds the mesh. Throws DataError (naming `file`) when the rays are degenerate (all in a plane,
// no volume).
StarConvexPolytope buildPolytope(const formats::PolytopeRecord& record, const std::string& file = "<polytope>");

// The pieces of buildPolytope, for castPolytope, which grows the hull across its safety rounds
// instead of rebuilding it. `offsets` are formats::sampleOffsets(record), one per ray.
// flipRadius: r above (100 x the longest ray). flipRay: ray i's flipped point for that r.
// polytopeFromHull: the mesh from hull facets over the flipped points (ray indices, the origin as N).
double flipRadius(const formats::PolytopeRecord& record);
// The space polytope `p` saw: every obstacle ray lengthened by `margin` (mmm-star stops a ray that
// much short of the voxel it hit, so that facets keep clear of voxelised walls; the space between
// was seen all the same). The same facets, the same directions, so still star-convex about the
// origin, and it holds `p`. For `margin` <= the margin the rays were cast with, it ends within one
// range quantum of the voxels they hit.
StarConvexPolytope seenPolytope(const StarConvexPolytope& p, double margin);
Vec3 flipRay(const formats::PolytopeRecord& record, const Vec3& offset, std::size_t i, double radius);
std::vector<Vec3> flippedPoints(const formats::PolytopeRecord& record, const std::vector<Vec3>& offsets);
StarConvexPolytope polytopeFromHull(const formats::PolytopeRecord& record, const std::vector<Vec3>& offsets,
                                    std::vector<std::array<std::uint32_t, 3>> facets, const std::string& file);
// The facets as StarConvexPolytope keeps them: each rotated so its smallest index comes first, all
// sorted. `vertices`: one more than the largest index (rays plus the origin).
std::vector<std::array<std::uint32_t, 3>> canonicalFacets(std::vector<std::array<std::uint32_t, 3>> facets, std::size_t vertices);
// polytopeFromHull for facets already in that order (castPolytope keeps them so across its rounds).
StarConvexPolytope polytopeFromCanonicalFacets(const formats::PolytopeRecord& record, const std::vector<Vec3>& offsets,
                                               std::vector<std::array<std::uint32_t, 3>> facets, const std::string& file);

}  // namespace mmm::freespace
