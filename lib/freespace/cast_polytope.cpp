#include "freespace/cast_polytope.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <unordered_set>

#include "core/error.hpp"
#include "freespace/star_convex_polytope.hpp"

namespace mmm::freespace {
namespace {

constexpr double kPi = 3.14159265358979323846;

void check(bool ok, const std::string& what) {
  if (!ok) throw UsageError(what);
}

// A facet's three rays and their ranges, mixed (FNV-1a over the six words) for the probed set.
struct FacetKeyHash {
  std::size_t operator()(const std::array<std::uint32_t, 6>& k) const {
    std::uint64_t h = 1469598103934665603ull;
    for (auto v : k) h = (h ^ v) * 1099511628211ull;
    return std::size_t(h);
  }
};

std::string posText(const Vec3& p) {
  char b[96];
  std::snprintf(b, sizeof b, "%g,%g,%g", p.x(), p.y(), p.z());
  return b;
}

}  // namespace

void validateOptions(const StarOptions& o) {
  check(std::isfinite(o.range) && o.range >= 0.1 && o.range <= 100, "--range must be between 0.1 and 100 m");
  check(std::isfinite(o.fov_h) && o.fov_h > 0 && o.fov_h <= 360, "--fov-h must be in (0, 360] degrees");
  check(std::isfinite(o.fov_v) && o.fov_v > 0 && o.fov_v < 179, "--fov-v must be in (0, 179) degrees");
  check(o.rings >= 1 && o.rings <= 8, "--rings must be between 1 and 8");
  check(o.rays_h >= 3 && o.rays_h <= 4096, "--rays-h must be between 3 and 4096");
  check(o.rays_v >= 2 && o.rays_v <= 512, "--rays-v must be between 2 and 512");
  check(std::int64_t(o.rings) * o.rays_h * o.rays_v <= 200000, "--rings x --rays-h x --rays-v must be at most 200,000 rays");
  check(std::isfinite(o.refine_distance) && o.refine_distance >= 0.05 && o.refine_distance <= 1000,
        "--refine-distance must be between 0.05 and 1000 m");
  check(std::isfinite(o.refine_angle) && o.refine_angle > 0 && o.refine_angle <= 180,
        "--refine-angle must be in (0, 180] degrees");
  check(o.refine_depth >= 0 && o.refine_depth <= 12, "--refine-depth must be between 0 and 12");
  check(o.safety_rounds >= 0 && o.safety_rounds <= 20, "--safety-rounds must be between 0 and 20");
  check(std::isfinite(o.margin) && o.margin <= 5, "--margin must be at most 5 m (negative: two voxels of the map)");
  check(std::isfinite(o.quantum) && o.quantum >= 0.001 && o.quantum <= 0.1, "--quantum must be between 0.001 and 0.1 m");
  check(o.range / o.quantum < 65000, "--range / --quantum must stay below 65,000 (ranges are 16-bit)");
  if (o.band) {
    check(std::isfinite(o.band->first) && std::isfinite(o.band->second), "--band must be two finite heights");
    check(o.band->first < o.band->second, "--band: z_min must be below z_max");
  }
}

formats::PolytopeRecord castPolytope(const map::VoxelGrid& grid, const std::string& map_name, const Vec3& position,
                                     double yaw, const StarOptions& o, const PolytopeId& id, CastStats* stats,
                                     StarConvexPolytope* polytope) {
  validateOptions(o);
  if (!position.allFinite() || !std::isfinite(yaw)) throw UsageError("the pose has a NaN or infinite number");
  const map::Occupancy here = grid.state(position);
  if (!grid.bounds().contains(position))
    throw Error(ExitCode::data, map_name + ": pose " + posText(position) + " lies outside the map");
  if (here == map::Occupancy::occupied)
    throw Error(ExitCode::data, map_name + ": pose " + posText(position) + " is inside an obstacle");
  if (here == map::Occupancy::unknown)
    throw Error(ExitCode::data, map_name + ": pose " + posText(position) + " is in unknown space");

  formats::PolytopeRecord rec;
  rec.robot = id.robot;
  rec.sequence = id.sequence;
  rec.stamp = id.stamp;
  rec.origin = position;
  rec.quantum = float(o.quantum);
  auto& p = rec.pattern;
  p.range = float(o.range);
  p.yaw = float(std::remainder(yaw, 2 * kPi));
  p.fov_h = float(o.fov_h);
  p.fov_v = float(o.fov_v);
  const auto band = o.band ? *o.band : std::make_pair(position.z() - 1.0, position.z() + 1.0);
  if (position.z() < band.first || position.z() > band.second)
    throw UsageError("--band " + std::to_string(band.first) + "," + std::to_string(band.second) +
                     " does not contain the robot's height " + std::to_string(position.z()));
  p.z_min = float(band.first);
  p.z_max = float(band.second);
  p.rings = std::uint16_t(o.rings);
  p.rays_h = std::uint16_t(o.rays_h);
  p.rays_v = std::uint16_t(o.rays_v);
  p.refine_distance = float(o.refine_distance);
  p.refine_angle = float(o.refine_angle);

  std::vector<Vec3> offsets;
  try {
    offsets = formats::sampleOffsets(rec, map_name);
  } catch (const DataError&) {
    throw UsageError("degenerate sampling: the band does not meet the vertical field of view");
  }
  const std::size_t base = offsets.size();
  std::vector<Vec3> dirs;
  std::vector<double> dist;
  std::vector<std::uint8_t> obstacle;
  dirs.reserve(base * 2);
  dist.reserve(base * 2);
  obstacle.reserve(base * 2);
  std::size_t steps = 0;
  const double q = o.quantum;
  const double margin = o.margin < 0 ? 2 * grid.resolution() : o.margin;
  auto cast = [&](const Vec3& offset) {
    const Vec3 d = offset.normalized();
    const double len = formats::maxRayLength(rec, d);
    const map::RayHit h = grid.castRay(position, d, len);
    steps += h.steps;
    // Stop `margin` (default two voxels) short of the first non-free voxel, floored to the quantum:
    // the stored end point never passes it, and facets between such points stay clear of voxelised
    // (staircase) surfaces.
    const double reach = h.stop == map::Occupancy::free ? len : std::max(0.0, h.distance - margin);
    const double units = std::floor(std::min(reach, len) / q);
    dirs.push_back(d);
    dist.push_back(units * q);
    obstacle.push_back(h.stop == map::Occupancy::occupied ? 1 : 0);
    rec.range.push_back(std::uint16_t(units));
  };
  for (const Vec3& s : offsets) cast(s);
  // A refinement ray: the mid-point of two rays' offsets (the decoder's formula, bit for bit).
  auto addMidRay = [&](std::uint32_t a, std::uint32_t b) {
    rec.extra.push_back({a, b});
    const Vec3 mid = 0.5 * (offsets[a] + offsets[b]);
    cast(mid);
    offsets.push_back(mid);
  };
  // Distance from the origin along the unit `d` to the plane through `p` with normal `n`; negative
  // when `d` runs parallel to the plane.
  auto alongToPlane = [](const Vec3& p, const Vec3& n, const Vec3& d) {
    const double denom = d.dot(n);
    return std::abs(denom) < 1e-12 ? -1.0 : p.dot(n) / denom;
  };

  // Refinement: bisect neighbouring rays (next azimuth, next height, same ring) whose end points
  // are more than refine_distance apart or whose directions are more than refine_angle apart.
  const double cos_limit = std::cos(o.refine_angle * kPi / 180.0);
  std::vector<std::array<std::uint32_t, 3>> work;  // a, b, depth
  const bool circle = o.fov_h >= 360.0;
  for (int r = 0; r < o.rings; ++r)
    for (int j = 0; j < o.rays_h; ++j)
      for (int k = 0; k < o.rays_v; ++k) {
        const std::uint32_t i = std::uint32_t((r * o.rays_h + j) * o.rays_v + k);
        if (j + 1 < o.rays_h || circle) work.push_back({i, std::uint32_t((r * o.rays_h + (j + 1) % o.rays_h) * o.rays_v + k), 0});
        if (k + 1 < o.rays_v) work.push_back({i, i + 1, 0});
      }
  // Depth-first, in a fixed order, so the same input gives the same rays.
  std::reverse(work.begin(), work.end());
  while (!work.empty()) {
    const auto [a, b, depth] = work.back();
    work.pop_back();
    if (int(depth) >= o.refine_depth) continue;
    const Vec3 pa = dirs[a] * dist[a], pb = dirs[b] * dist[b];
    if ((pa - pb).norm() <= o.refine_distance && dirs[a].dot(dirs[b]) >= cos_limit) continue;
    if (rec.range.size() >= formats::kMaxRays) break;
    const std::uint32_t m = std::uint32_t(rec.range.size());
    addMidRay(a, b);
    work.push_back({m, b, depth + 1});
    work.push_back({a, m, depth + 1});
  }
  rec.obstacle = obstacle;

  // Safety: a hull edge between two rays is a chord; where the map is shorter than the chord in
  // the mid direction, the polytope would cut into an obstacle or unknown space. Probe the
  // mid-point ray of every hull edge that could (an obstacle end or a depth change) and add the
  // ones that fall short as refinement rays; probe facet centres and pull in the facets that fall
  // short; rebuild; a few rounds at most.
  const double tol = 0.5 * grid.resolution();
  // Membership only (the probes run in facet order), so hash sets: the ordered sets' nodes and
  // rebalancing were about 5% of the stage.
  std::unordered_set<std::uint64_t> probed;
  std::unordered_set<std::array<std::uint32_t, 6>, FacetKeyHash> probed_facets;
  probed.reserve(8 * base);
  probed_facets.reserve(4 * base);
  StarConvexPolytope poly = buildPolytope(rec, map_name);
  for (int round = 0; round < o.safety_rounds; ++round) {
    std::vector<std::pair<std::uint32_t, std::uint32_t>> add;
    for (const auto& f : poly.facets)
      for (int k = 0; k < 3; ++k) {
        std::uint32_t a = f[k], b = f[(k + 1) % 3];
        if (a > b) std::swap(a, b);
        if (b == poly.originIndex() || !probed.insert(std::uint64_t(a) << 32 | b).second) continue;
        if (!obstacle[a] && !obstacle[b] && std::abs(dist[a] - dist[b]) <= tol) continue;
        const Vec3 d = (0.5 * (offsets[a] + offsets[b])).normalized();
        // Where the chord Pa-Pb meets the ray of direction d (d lies in the plane of the two rays):
        // the plane through the chord, perpendicular to that plane.
        const Vec3 pa = dirs[a] * dist[a], pb = dirs[b] * dist[b];
        const Vec3 e = pb - pa;
        const double chord = alongToPlane(pa, e.cross(d.cross(e)), d);
        if (chord < 0) continue;
        const map::RayHit h = grid.castRay(position, d, std::min(formats::maxRayLength(rec, d), chord));
        steps += h.steps;
        if (h.stop != map::Occupancy::free && h.distance < chord - tol) add.push_back({a, b});
      }
    // Facet interiors: where the map is shorter than a risky facet along its centre direction, pull
    // the facet's vertices in so that it passes there. Ranges only shrink, so safety only grows.
    bool pulled = false;
    for (const auto& f : poly.facets) {
      if (poly.touchesOrigin(f) || !(obstacle[f[0]] || obstacle[f[1]] || obstacle[f[2]])) continue;
      // A facet that passed before with the same three ranges passes again: probe it once.
      const std::array<std::uint32_t, 6> key = {f[0], f[1], f[2], rec.range[f[0]], rec.range[f[1]], rec.range[f[2]]};
      if (!probed_facets.insert(key).second) continue;
      const Vec3 pa = dirs[f[0]] * dist[f[0]], pb = dirs[f[1]] * dist[f[1]], pc = dirs[f[2]] * dist[f[2]];
      const Vec3 d = (pa + pb + pc).normalized();
      const double surface = alongToPlane(pa, (pb - pa).cross(pc - pa), d);  // to the facet along d
      if (!(surface > tol)) continue;
      const map::RayHit h = grid.castRay(position, d, surface);
      steps += h.steps;
      if (h.stop == map::Occupancy::free || h.distance >= surface - tol) continue;
      const double scale = std::max(0.0, h.distance - tol) / surface;
      for (auto v : f) {
        const double units = std::floor(dist[v] * scale / q);
        if (units * q < dist[v]) {
          dist[v] = units * q;
          rec.range[v] = std::uint16_t(units);
          pulled = true;
        }
      }
    }
    if (add.empty() && !pulled) break;
    for (const auto& [a, b] : add) {
      if (rec.range.size() >= formats::kMaxRays) break;
      addMidRay(a, b);
    }
    rec.obstacle = obstacle;
    poly = buildPolytope(rec, map_name);
  }
  if (polytope) *polytope = std::move(poly);
  if (stats) {
    stats->base_rays = base;
    stats->refinement_rays = rec.extra.size();
    stats->voxel_steps = steps;
  }
  return rec;
}

}  // namespace mmm::freespace
