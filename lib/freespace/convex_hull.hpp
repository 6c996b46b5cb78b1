#pragma once
// 3D convex hull of points, as triangles of input indices oriented outward. Two backends: CGAL
// with exact predicates (what buildPolytope uses: on our jittered point sets the faster of the two,
// see BENCHMARKS.md) and Qhull (the second implementation the tests compare against). Neither
// leaks into this header.
#include <array>
#include <cstdint>
#include <vector>

#include "core/geometry.hpp"

namespace mmm::freespace {

// Input: points (N x 3). Output: triangles (F x 3 indices into `points`), counter-clockwise seen
// from outside. Duplicate points contribute one vertex. Fewer than 4 triangles when the points
// span no volume.
std::vector<std::array<std::uint32_t, 3>> convexHullFacets(const std::vector<Vec3>& points);
// The same through Qhull (quickhull in C, triangulated output).
std::vector<std::array<std::uint32_t, 3>> convexHullFacetsQhull(const std::vector<Vec3>& points);

}  // namespace mmm::freespace
