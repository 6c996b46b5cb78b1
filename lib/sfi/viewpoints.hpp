#pragma once
// Viewpoints and super viewpoints (paper III-D, Algorithm 1; DESIGN.md section 4, "Viewpoints").
//
// Algorithm 1 with the minimisation fix: candidates on cylinders around the cluster centre C
// (radii r_min..r_max every 0.25 m, azimuths every 5 degrees, heights C.z + {0, -0.5, +0.5, -1, +1}
// m, kept inside the library's height band), each scored by w_theta * angle_error + w_r * |r - r_opt|,
// where angle_error is the angle between (candidate - C) and the cluster normal N (which points
// into the known free space). The best candidate that is valid wins: free with the clearance, with a
// free segment to C, seeing C within the sensor's vertical field of view. Candidates are tried best
// score first, so the first valid one is the exact minimum over the candidate set.
//
// Super viewpoints: viewpoints taken in order of (x, y, z, cluster id); each one not yet grouped
// seeds a super viewpoint at its own position, which takes every ungrouped viewpoint within
// svp_radius of it. Each viewpoint (so each cluster with one) belongs to exactly one.
#include <cstdint>
#include <vector>

#include "core/geometry.hpp"
#include "formats/records.hpp"

namespace mmm::frontier { class EnvironmentLibrary; }
namespace mmm::map { class VoxelGrid; }

namespace mmm::sfi {

using ViewpointOptions = formats::ViewpointParameters;

// The concept a user implements to say what is free (nanoflann-style: two queries).
class FreeSpace {
 public:
  virtual ~FreeSpace() = default;
  // x is free, and so is everything within `clearance` of it.
  virtual bool isFree(const Vec3& x, double clearance) const = 0;
  // The segment from `viewpoint` to `target` is free; `target` is a frontier's centre, on the
  // boundary of the known space, so the last `tail` metres before it need not be known.
  virtual bool segmentFree(const Vec3& viewpoint, const Vec3& target, double tail) const = 0;
  // Optional, for free space that only grows (a library gains polytopes, never loses one): a count
  // that rises as it grows, and whether it may have grown within `radius` of `centre` since it
  // stood at `since`. The defaults say it may always have: nothing is taken as still failing.
  virtual std::size_t revision() const { return 0; }
  virtual bool grewNear(const Vec3& centre, double radius, std::size_t since) const {
    (void)centre, (void)radius, (void)since;
    return true;
  }
};

// Known free space of a library: a point is free when it lies inside one of its polytopes; with
// a clearance, when its 26 neighbours at that distance (cube corners, edges and faces, scaled to
// the sphere) are inside too; a segment, when its points every 0.05 m are inside.
class LibraryFreeSpace final : public FreeSpace {
 public:
  explicit LibraryFreeSpace(const frontier::EnvironmentLibrary& lib) : lib_(lib) {}
  bool isFree(const Vec3& x, double clearance) const override;
  bool segmentFree(const Vec3& viewpoint, const Vec3& target, double tail) const override;
  // The polytopes held; grown near `centre` when a polytope added since could hold a point within
  // `radius` of it (its origin within its own radius plus `radius`).
  std::size_t revision() const override;
  bool grewNear(const Vec3& centre, double radius, std::size_t since) const override;

 private:
  const frontier::EnvironmentLibrary& lib_;
};

// A voxel map: a point is free when every voxel that meets the ball of radius `clearance` around
// it is free; a segment, when every voxel it crosses is free (unknown allowed in the tail).
class MapFreeSpace final : public FreeSpace {
 public:
  explicit MapFreeSpace(const map::VoxelGrid& grid) : grid_(grid) {}
  bool isFree(const Vec3& x, double clearance) const override;
  bool segmentFree(const Vec3& viewpoint, const Vec3& target, double tail) const override;

 private:
  const map::VoxelGrid& grid_;
};

// A viewpoint must see its cluster's centre within the sensor's vertical field of view: the segment
// from the viewpoint to the centre at most `max_elevation` (radians) above or below the horizontal.
// A viewpoint 1 m below a cluster 2 m away (29.7 degrees) sees nothing of it with a sensor of
// +-15 degrees: the robot goes there, scans, and the frontier stays (17% of the viewpoints of a
// 2-robot run on the small world were such, and exploration could stall on them). The limit of a
// library is half the smallest vertical field of view of its polytopes (each records its sensor's),
// so every reader derives the same; kAnyElevation (no polytope) sets none.
inline constexpr double kAnyElevation = 3.14159265358979323846 / 2;
double viewingElevationLimit(const frontier::EnvironmentLibrary& lib);

// The candidate set of Algorithm 1 around a cluster (centre, unit normal), each with its score,
// best first (ties by candidate order). Heights outside [z_min, z_max] are left out, and so are
// candidates that see the centre more than max_elevation above or below the horizontal.
struct ViewpointCandidate {
  Vec3 position;
  double score;
  double angle_error;  // radians
  double distance;     // from the cluster centre
};
std::vector<ViewpointCandidate> viewpointCandidates(const Vec3& centre, const Vec3& normal, const ViewpointOptions& o,
                                                   double z_min, double z_max, double max_elevation);
// The candidate spacing, for tests: radial step (m) and azimuth step (radians).
inline constexpr double kRadialStep = 0.25, kAzimuthStep = 5.0 * 3.14159265358979323846 / 180.0;
inline constexpr double kSegmentTail = 0.3;  // metres before the cluster centre that need not be known

// How far from a cluster's centre generateViewpoint looks (candidates, their clearance balls and
// segments to the centre), metres.
double viewpointReach(const ViewpointOptions& o);

// The best valid viewpoint of a cluster, or none. `tried` (when given) counts candidates tested.
bool generateViewpoint(const formats::ClusterRecord& cluster, const FreeSpace& free, const ViewpointOptions& o,
                       double z_min, double z_max, double max_elevation, formats::ViewpointRecord& out,
                       std::size_t* tried = nullptr);

// Groups viewpoints (their super_viewpoint fields are set) into super viewpoints with ids 0..m-1.
// `clusters` (ascending id) gives each cluster's frontier area.
std::vector<formats::SuperViewpointRecord> groupSuperViewpoints(std::vector<formats::ViewpointRecord>& viewpoints,
                                                                const std::vector<formats::ClusterRecord>& clusters,
                                                                double radius);

}  // namespace mmm::sfi
