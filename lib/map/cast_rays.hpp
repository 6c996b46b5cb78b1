#pragma once
// Many rays at once: the same hits as VoxelGrid::castRay, ray by ray, bit for bit.
#include <span>

#include "map/voxel_grid.hpp"

namespace mmm::map {

// One ray to cast: from a point along the unit vector `dir` for at most `max_length` metres.
struct RayQuery {
  Vec3 from;
  Vec3 dir;
  double max_length = 0;
};

// Which vector lanes walk the rays: none (one ray after the other) or four (AVX2). Eight lanes of
// AVX-512 were slower (BENCHMARKS.md): a lane stops twice as often, and each stop costs the loop.
enum class RayLanes { none, avx2 };
// Whether this CPU has them, and the widest it has (the default of castRays).
bool rayLanesSupported(RayLanes lanes);
RayLanes bestRayLanes();

// Inputs: `queries` (n rays). Output: `hits` (n, resized), where hits[i] is exactly what
// grid.castRay(queries[i].from, queries[i].dir, queries[i].max_length) returns (stop, distance and
// steps, bit for bit). One ray's walk is a chain of dependent steps that leaves most of a core idle,
// so rays walk side by side in vector lanes, a lane taking the next ray as soon as its own stops.
// `lanes` that the CPU lacks fall back to one by one.
void castRays(const VoxelGrid& grid, std::span<const RayQuery> queries, std::vector<RayHit>& hits,
              RayLanes lanes = bestRayLanes());

// The same, one ray after the other: the reference.
void castRaysOneByOne(const VoxelGrid& grid, std::span<const RayQuery> queries, std::vector<RayHit>& hits);

}  // namespace mmm::map
