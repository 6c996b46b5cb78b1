#pragma once
// MeshTable (paper III-B): point-in-polytope queries for a star-convex polytope in a few tetrahedron
// tests instead of one per facet. The unit sphere of directions from the polytope's origin is
// rasterised as a cube map (six faces of res x res cells: no poles and no azimuth seam, unlike a
// latitude-longitude grid); each cell lists every facet whose cone (origin + facet) meets the cell,
// found conservatively, so the answer is exactly the brute-force answer over every tetrahedron.
#include <cstdint>
#include <vector>

#include "core/geometry.hpp"
#include "freespace/star_convex_polytope.hpp"

namespace mmm::frontier {

// A point closer than this to a polytope's surface is not inside it: a frontier on the shared
// surface of two identical polytopes survives. Metres.
inline constexpr double kInsideMargin = 1e-9;

// The one inside test, shared by MeshTable and the brute force. a, b, c: an outward facet's vertices,
// d: the point, all relative to the polytope's origin; the tetrahedron (0, a, b, c) must have
// volume (hasVolume). True when d lies in the facet's cone (boundary included) and on the origin's
// side of the facet's plane by more than kInsideMargin. Two facets sharing an edge compute that
// edge's cone plane as exact negatives (a x b = -(b x a) in floating point), so no point falls
// between neighbouring cones.
// The second half of insideTetrahedron: d on the origin's side of the facet's plane by more than
// kInsideMargin (MeshTable::contains, which keeps the cone planes, calls it directly).
inline bool belowFacetPlane(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
  const Vec3 n = (b - a).cross(c - a);
  const double s = (d - a).dot(n);
  return s < 0 && s * s > kInsideMargin * kInsideMargin * n.squaredNorm();
}
inline bool insideTetrahedron(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
  if (d.dot(a.cross(b)) < 0 || d.dot(b.cross(c)) < 0 || d.dot(c.cross(a)) < 0) return false;
  return belowFacetPlane(a, b, c, d);
}
inline bool hasVolume(const Vec3& a, const Vec3& b, const Vec3& c) { return a.dot(b.cross(c)) > 0; }

// The reference: insideTetrahedron over every facet of `p` with volume.
bool insideByBruteForce(const freespace::StarConvexPolytope& p, const Vec3& x);

class MeshTable {
 public:
  MeshTable() = default;
  // Rasterises the facets of `p`, which must outlive the table and not change (the table reads its
  // origin, vertices and facets at query time). `resolution`: cells per cube-face side; 0 picks
  // about one cell per two facets (BENCHMARKS.md, "MeshTable resolution").
  explicit MeshTable(const freespace::StarConvexPolytope& p, int resolution = 0);

  // Whether `x` is inside the polytope (exactly insideByBruteForce).
  bool contains(const Vec3& x) const;

  int resolution() const { return res_; }
  const Vec3& origin() const { return origin_; }
  std::size_t cellCount() const { return start_.empty() ? 0 : start_.size() - 1; }
  std::size_t entryCount() const { return facet_.size(); }
  std::size_t memoryBytes() const {
    return (start_.capacity() + facet_.capacity()) * sizeof(std::uint32_t) + radii_.capacity() * sizeof(Radii) +
           decisive_.capacity();
  }
  // Cell of direction d (not zero): face * res^2 + row * res + column.
  std::uint32_t cellOf(const Vec3& d) const;

 private:
  struct Radii {
    float near2, far2;  // squared radii below which (inside) / above which (outside) a cell's answer is certain
  };
  // The fields a query reads first, together.
  Vec3 origin_ = Vec3::Zero();
  const Radii* radii_data_ = nullptr;
  const freespace::StarConvexPolytope* p_ = nullptr;
  int res_ = 0;
  double reach2_ = 0;          // (max radius + 1 micrometre)^2: nothing farther is inside
  bool origin_inside_ = false; // the answer for x == origin (no direction to look up)
  bool covers_all_ = false;    // every facet has volume: the cones cover all directions
  std::vector<std::uint32_t> start_;  // CSR: cell c's facets are facet_[start_[c] .. start_[c+1])
  std::vector<std::uint32_t> facet_;
  std::vector<Radii> radii_;  // per cell
  // Per cell, 1 when every facet it lists is well shaped (no edge or corner angle below the bounds
  // of wellShaped in mesh_table.cpp): then a point well inside one facet's cone lies in no other's,
  // and that facet alone decides.
  std::vector<std::uint8_t> decisive_;
};

}  // namespace mmm::frontier
