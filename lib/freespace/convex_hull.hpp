#pragma once
// 3D convex hull of points, as triangles of input indices oriented outward. Three backends: our
// quickhull over flat arrays with CGAL's exact orientation predicate (what buildPolytope uses: the
// fastest on the thin shells of flipped points, see BENCHMARKS.md), CGAL's convex_hull_3 and Qhull
// (the independent implementations the tests compare against). None leaks into this header.
#include <array>
#include <cstdint>
#include <memory>
#include <optional>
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

// A hull that grows, for castPolytope's safety rounds: built as convexHullFacets builds it, then each
// added point is inserted where it lies (found by walking from the last change) instead of building
// the whole hull again (BENCHMARKS.md: a rebuild was a third of the stage).
//
// Input: points (N x 3), which take the ids 0..N-1. add(point, id) adds a new id, or gives an id a
// new place (a ray pulled in moves its flipped point outward). facets(): triangles of ids,
// counter-clockwise seen from outside, when they are the same set as convexHullFacets gives for
// the latest places; nothing when that cannot be vouched for (a point exactly in a face's plane,
// two neighbouring faces in one plane, an id's old place still a vertex): then build afresh.
class GrowingHull {
 public:
  explicit GrowingHull(const std::vector<Vec3>& points);
  ~GrowingHull();
  GrowingHull(GrowingHull&&) noexcept;
  GrowingHull& operator=(GrowingHull&&) noexcept;
  // `near`: an id whose point lies close to this one (the id itself for a moved point), where the
  // search for the point's place starts; any id, or none (~0u), is correct, only slower.
  void add(const Vec3& point, std::uint32_t id, std::uint32_t near = ~0u);
  std::optional<std::vector<std::array<std::uint32_t, 3>>> facets();

 private:
  struct State;
  std::unique_ptr<State> s_;
};

}  // namespace mmm::freespace
