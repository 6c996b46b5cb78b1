#pragma once
// How mmm-star samples a polytope (paper III-A, DESIGN.md section 4 "Free space").
#include <optional>
#include <utility>

namespace mmm::freespace {

struct StarOptions {
  double range = 10.0;   // R_sensor: radius of the outer ring, metres
  double fov_h = 360.0;  // horizontal field of view, degrees
  double fov_v = 30.0;   // vertical field of view, degrees
  // Absolute height band z_min..z_max of the sampled region; when absent, 1 m below to 1 m above
  // the robot (a 2 m band, as the public code's 0.1-2.0 m for a robot flying at 1 m).
  std::optional<std::pair<double, double>> band;
  int rings = 3;     // ring radii R, R/2, R/4, ...: more directions toward floor and ceiling near the robot
  int rays_h = 96;   // azimuths per ring
  int rays_v = 7;    // heights per ring and azimuth
  double refine_distance = 2.0;  // bisect neighbours whose end points are further apart, metres
  double refine_angle = 30.0;    // and neighbours whose directions are further apart, degrees
  int refine_depth = 5;          // at most this many bisections of one neighbour pair
  int safety_rounds = 20;  // at most this many rounds of probing hull edges and facets against the map (0: none)
  // Rays that stop at an obstacle or unknown voxel end this far short of it; negative: two voxels
  // of the map. Keeps facets laid on voxelised walls out of the wall.
  double margin = -1;
  double quantum = 0.01;         // range quantisation of the stored form, metres
};

}  // namespace mmm::freespace
