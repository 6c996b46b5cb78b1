#pragma once
// 3D convex hull of points, as triangles of input indices oriented outward. Three backends: our
// quickhull over flat arrays with CGAL's exact orientation predicate (what buildPolytope uses: the
// fastest on the thin shells of flipped points, see BENCHMARKS.md), CGAL's convex_hull_3 and Qhull
// (the independent implementations the tests compare against). None leaks into this header.
#include <array>
#include <cstdint>
#include <vector>

#include "core/geometry.hpp"

namespace mmm::freespace {

// Input: points (N x 3). Output: triangles (F x 3 indices into `points`), counter-clockwise seen
// from outside. Duplicate points contribute one vertex. Fewer than 4 triangles when the points
// span no volume.
std::vector<std::array<std::uint32_t, 3>> convexHullFacets(const std::vector<Vec3>& points);
// The same through CGAL's convex_hull_3 (exact predicates).
std::vector<std::array<std::uint32_t, 3>> convexHullFacetsCgal(const std::vector<Vec3>& points);
// The same through Qhull (quickhull in C, triangulated output).
std::vector<std::array<std::uint32_t, 3>> convexHullFacetsQhull(const std::vector<Vec3>& points);

}  // namespace mmm::freespace
