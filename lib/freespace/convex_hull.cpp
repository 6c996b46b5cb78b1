#include "freespace/convex_hull.hpp"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Extreme_points_traits_adapter_3.h>
#include <CGAL/convex_hull_3.h>
#include <CGAL/property_map.h>

#include <numeric>

namespace mmm::freespace {

std::vector<std::array<std::uint32_t, 3>> convexHullFacetsCgal(const std::vector<Vec3>& points) {
  using K = CGAL::Exact_predicates_inexact_constructions_kernel;
  std::vector<K::Point_3> pts;
  pts.reserve(points.size());
  for (const auto& p : points) pts.emplace_back(p.x(), p.y(), p.z());
  // Fewer than three dimensions (all points on a plane, a line, or one spot): no facets. CGAL's
  // output for such input does not follow the layout of a 3D hull, so it is not asked.
  {
    std::size_t a = 0, b = 1, c = 0;
    while (b < pts.size() && pts[b] == pts[a]) ++b;
    if (b >= pts.size()) return {};
    for (c = b + 1; c < pts.size() && CGAL::collinear(pts[a], pts[b], pts[c]); ++c) {}
    if (c >= pts.size()) return {};
    std::size_t d = c + 1;
    while (d < pts.size() && CGAL::orientation(pts[a], pts[b], pts[c], pts[d]) == CGAL::COPLANAR) ++d;
    if (d >= pts.size()) return {};
  }
  // Hull over indices (exact predicates on the points they name), so facets come back as indices.
  std::vector<std::size_t> idx(points.size());
  std::iota(idx.begin(), idx.end(), std::size_t(0));
  std::vector<std::size_t> hull_vertices;
  std::vector<std::array<std::size_t, 3>> hull_faces;
  const auto traits = CGAL::make_extreme_points_traits_adapter(CGAL::make_property_map(pts));
  // CGAL 5.5's overload for an indexed triangle set has an undeducible template parameter P:
  // name the arguments.
  using It = std::vector<std::size_t>::iterator;
  CGAL::convex_hull_3<It, std::size_t, decltype(hull_vertices), decltype(hull_faces), std::decay_t<decltype(traits)>>(
      idx.begin(), idx.end(), hull_vertices, hull_faces, traits);
  std::vector<std::array<std::uint32_t, 3>> out;
  out.reserve(hull_faces.size());
  for (const auto& f : hull_faces) {
    if (f[0] >= hull_vertices.size() || f[1] >= hull_vertices.size() || f[2] >= hull_vertices.size()) return {};
    out.push_back({std::uint32_t(hull_vertices[f[0]]), std::uint32_t(hull_vertices[f[1]]), std::uint32_t(hull_vertices[f[2]])});
  }
  return out;
}

}  // namespace mmm::freespace
