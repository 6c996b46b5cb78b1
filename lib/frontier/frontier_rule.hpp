#pragma once
// Which facets of a polytope are frontiers (paper III-B, corrected by DESIGN.md section 4): a facet
// is a frontier when a vertex is free (full range or unknown) or when it spans a depth
// discontinuity (an edge longer than d_thr, or a facet seen edge-on), and not when its centre lies
// outside the region, it is a near-horizontal cap of the sampled band, or it touches the robot.
#include <cstdint>
#include <optional>
#include <vector>

#include "core/geometry.hpp"
#include "freespace/star_convex_polytope.hpp"

namespace mmm::frontier {

struct FrontierRule {
  double d_thr = 2.0;           // an edge longer than this spans a depth discontinuity, metres
  double steep_angle = 80.0;    // a facet whose normal is this far from the ray to its centre is seen edge-on, degrees
  double cap_abs_nz = 0.8;      // |n_z| above this: a cap of the sampled band
  // Deletion tests a frontier's centre against each polytope's seen space (seenPolytope): its
  // obstacle rays lengthened by this much, metres. mmm-star stops rays two voxels (0.2 m on a 0.1 m
  // map) short of what they hit; a wall seen edge-on then leaves facets closer to it than any
  // polytope that faced it reaches, frontiers that nothing deleted (BENCHMARKS.md, issue 8). 0.25:
  // those two voxels and 5 cm (so at most 5 cm into a wall on such a map).
  double seen_margin = 0.25;
  std::optional<Box3> region;   // exploration region; none: unbounded
};

enum class FacetKind : std::uint8_t {
  surface = 0,        // three obstacle vertices, short edges, seen face-on
  frontier = 1,
  outside_region = 2,
  cap = 3,
  touches_robot = 4,  // a vertex at the robot: the origin, or a ray cut to zero length
};

// One kind per facet of `p`, in facet order.
std::vector<FacetKind> classifyFacets(const freespace::StarConvexPolytope& p, const FrontierRule& rule);

// Unit normal of facet `f` pointing toward the polytope's origin (the paper's choice of sign).
Vec3 inwardNormal(const freespace::StarConvexPolytope& p, const std::array<std::uint32_t, 3>& f);

}  // namespace mmm::frontier
