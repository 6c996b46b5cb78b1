#pragma once
// MeshTable (paper III-B): point-in-polytope queries for a star-convex polytope in a few tetrahedron
// tests instead of one per facet. The unit sphere of directions from the polytope's origin is
// rasterised as a cube map (six faces of res x res cells: no poles and no azimuth seam, unlike a
// latitude-longitude grid); each cell lists every facet whose cone (origin + facet) meets the cell,
// found conservatively, so the answer is the brute-force answer over every tetrahedron (but in the
// brute force's own rounding gaps: see contains).
#include <algorithm>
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
  // The table of `p` when `p` is `same_cones`'s polytope with vertices moved only along their own
  // directions from the same origin (freespace::seenPolytope): the facets' cones, so the cells'
  // entries, are the same, and only each cell's radii are computed anew (300 against 534 us for
  // 4,200 facets: BENCHMARKS.md, issue 4).
  // Checked, not assumed: otherwise (another origin, other facets, a vertex off its direction, a
  // facet's volume changed in sign) this is MeshTable(p, same_cones.resolution()). Answers as
  // contains says either way. `same_cones` need not outlive the result.
  MeshTable(const freespace::StarConvexPolytope& p, const MeshTable& same_cones);
  // Moves keep the vectors' storage, which the query's pointers name; a copy would not.
  MeshTable(MeshTable&&) noexcept = default;
  MeshTable& operator=(MeshTable&&) noexcept = default;
  MeshTable(const MeshTable&) = delete;
  MeshTable& operator=(const MeshTable&) = delete;

  // Whether `x` is inside the polytope: insideByBruteForce's answer, except along a vertex's direction
  // (within about 1e-16 rad), where rounding can put x outside every cone through that vertex and the
  // brute force says outside; a cell's radii may answer inside there (test_frontier counts such points).
  bool contains(const Vec3& x) const;

  int resolution() const { return res_; }
  const Vec3& origin() const { return origin_; }
  std::size_t cellCount() const { return cells_.size(); }
  std::size_t entryCount() const { return entries_.size(); }
  std::size_t memoryBytes() const { return cells_.capacity() * sizeof(Cell) + entries_.capacity() * sizeof(Entry); }
  // Cell of direction d (not zero): face * res^2 + row * res + column.
  std::uint32_t cellOf(const Vec3& d) const;

 private:
  // What a query reads of its cell, in one place: the squared radii below which (inside) and above
  // which (outside) the cell's answer is certain, and its entries.
  struct Cell {
    float near2 = 0, far2 = 0;
    std::uint32_t begin = 0;
    std::uint32_t count : 31 = 0;
    // Every facet listed is well shaped (the bounds of wellShaped in mesh_table.cpp): a point
    // well inside one facet's cone lies in no other's, and that facet alone decides.
    std::uint32_t decisive : 1 = 0;
  };
  // A facet listed in a cell, with the box its footprint covers of the cell's 256 x 256 sub-cells
  // (the whole cell for a facet whose cone crosses faces): a direction outside it is outside the cone.
  struct Entry {
    std::uint32_t facet = 0;
    std::uint8_t u0 = 0, u1 = 255, v0 = 0, v1 = 255;
  };
  // A direction's cell (face, row, column) and its sub-cell within it.
  struct CellPosition {
    int face, row, col;
    std::uint8_t su, sv;
  };
  CellPosition position(const Vec3& d) const;
  // The build's three steps (mesh_table.cpp): each facet's bounds and the facets with volume; the
  // cells' entries (needs res_); each cell's radii and decisive flag (needs both).
  void measureFacets(const freespace::StarConvexPolytope& p);
  void listEntries(const freespace::StarConvexPolytope& p);
  void setRadii();
  // t: a face coordinate in cells ((u + 1) res / 2); subCells(t) = int(256 t) its sub-cell along the
  // face, and subCellOf(s, col) that sub-cell's place in cell col. Both are monotone in t, so a
  // footprint box quantised by them holds every direction quantised by them that the footprint holds.
  static int subCells(double t) { return int(t * 256); }
  // A face coordinate u in [-1, 1] in cells: the one expression the query and the build share, so
  // that both round it alike.
  double inCells(double u) const { return (u + 1) * 0.5 * res_; }
  static std::uint8_t subCellOf(int s, int col) { return std::uint8_t(std::clamp(s - 256 * col, 0, 255)); }

  // The fields a query reads first, together.
  Vec3 origin_ = Vec3::Zero();
  const Cell* cells_data_ = nullptr;
  const Entry* entries_data_ = nullptr;
  const freespace::StarConvexPolytope* p_ = nullptr;
  int res_ = 0;
  double reach2_ = 0;          // (max radius + 1 micrometre)^2: nothing farther is inside
  bool origin_inside_ = false; // the answer for x == origin (no direction to look up)
  bool covers_all_ = false;    // every facet has volume: the cones cover all directions
  std::vector<Cell> cells_;     // face * res^2 + row * res + column
  std::vector<Entry> entries_;  // cell c's: entries_[begin .. begin + count)
};

}  // namespace mmm::frontier
