#pragma once
// Samples one star-convex polytope's rays in a map (paper III-A): rays from the robot toward
// sample points in cylindrical coordinates stop at the first occupied voxel (an obstacle vertex),
// the first unknown voxel or the sensor region's boundary (free vertices); neighbouring rays whose
// end points are far apart are bisected. The result is the compact record of formats/SPEC.md.
#include <cstdint>
#include <optional>
#include <string>

#include "core/geometry.hpp"
#include "formats/records.hpp"
#include "freespace/star_options.hpp"
#include "map/voxel_grid.hpp"

namespace mmm::freespace {

struct PolytopeId {
  std::uint32_t robot = 0;
  std::uint32_t sequence = 0;
  double stamp = 0.0;
};

struct CastStats {
  std::size_t base_rays = 0, refinement_rays = 0, voxel_steps = 0;
  // Safety rounds: hulls built from scratch (the first one included) and hulls grown instead.
  std::size_t hull_builds = 0, hull_growths = 0;
  // Safety rounds: facet probes walked, and looks at the map one voxel inside a facet.
  std::size_t facet_probes = 0, facet_looks = 0;
};

// Inputs: the map (named `map_name` in errors), the robot position and yaw (radians), options.
// Output: the record, with every range floored to the quantum (never past the first non-free voxel),
// and, when `polytope` is given, the mesh built from it (what buildPolytope(record) returns).
// Throws UsageError for options out of bounds or degenerate sampling, and Error(data) naming the
// map when the position is outside it, in an obstacle or in unknown space.
formats::PolytopeRecord castPolytope(const map::VoxelGrid& grid, const std::string& map_name, const Vec3& position,
                                     double yaw, const StarOptions& options, const PolytopeId& id,
                                     CastStats* stats = nullptr, struct StarConvexPolytope* polytope = nullptr);

// Checks the options alone (bounds of every number); throws UsageError naming the option.
void validateOptions(const StarOptions& options);

// How far short of the voxel that stopped it a ray ends: `margin` (StarOptions::margin), or two of
// the grid's voxels when it is negative.
double stopMargin(double margin, const map::VoxelGrid& grid);
// The voxel grid rays cast with `margin` (StarOptions::margin) in `grid` entered voxels on, as a
// file (VGRD) and a packet (ZPVC) name it: the grid's origin and voxel size, and stopMargin(margin,
// grid). None for a grid no file can name (voxels below 1e-4 m, a margin beyond 10 m: a map of
// voxels over 5 m with the default margin), whose packets then go without it.
std::optional<formats::VoxelFaces> voxelFacesOf(const map::VoxelGrid& grid, double margin);

}  // namespace mmm::freespace
