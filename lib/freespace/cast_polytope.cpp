#include "freespace/cast_polytope.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>
#include <initializer_list>
#include <limits>
#include <optional>

#include "core/error.hpp"
#include "freespace/convex_hull.hpp"
#include "freespace/star_convex_polytope.hpp"
#include "map/cast_rays.hpp"

namespace mmm::freespace {
namespace {

constexpr double kPi = 3.14159265358979323846;

void check(bool ok, const std::string& what) {
  if (!ok) throw UsageError(what);
}

// A set of keys that are never `empty`, by open addressing (linear probing, power-of-two slots, at
// most half full): the probed edges and facets. std::unordered_set's node per insert was about 5%
// of the stage.
template <class Key>
class FlatSet {
 public:
  explicit FlatSet(Key empty) : empty_(empty) {}
  // Empties the set, sized for `expected` keys; the slots' memory is kept from call to call.
  void reset(std::size_t expected) {
    std::size_t n = 16;
    while (n < 2 * expected) n *= 2;
    if (slots_.capacity() > 8 * n) slots_ = std::vector<Key>();  // not the memory of one huge polytope forever
    slots_.assign(n, empty_);
    shift_ = 64 - std::countr_zero(n);
    size_ = 0;
  }
  bool contains(const Key& k) const {
    const std::size_t mask = slots_.size() - 1;
    for (std::size_t i = std::size_t(hash(k) >> shift_);; i = (i + 1) & mask) {
      if (same(slots_[i], empty_)) return false;
      if (same(slots_[i], k)) return true;
    }
  }
  // False when the key was there already.
  bool insert(const Key& k) {
    if (2 * (size_ + 1) > slots_.size()) grow();
    return place(k);
  }

 private:
  static std::uint64_t mix(std::uint64_t k) { return (k ^ (k >> 29)) * 0x9E3779B97F4A7C15ull; }
  static std::uint64_t hash(std::uint64_t k) { return mix(k); }
  static std::uint64_t hash(const std::array<std::uint64_t, 2>& k) { return mix(k[0] ^ mix(k[1])); }
  // Word by word: std::array's == goes through memcmp, a call per probe.
  static bool same(std::uint64_t a, std::uint64_t b) { return a == b; }
  static bool same(const std::array<std::uint64_t, 2>& a, const std::array<std::uint64_t, 2>& b) {
    return a[0] == b[0] && a[1] == b[1];
  }
  bool place(const Key& k) {
    const std::size_t mask = slots_.size() - 1;
    // The product's top bits are the well-mixed ones (Fibonacci hashing).
    for (std::size_t i = std::size_t(hash(k) >> shift_);; i = (i + 1) & mask) {
      if (same(slots_[i], empty_)) {
        slots_[i] = k;
        ++size_;
        return true;
      }
      if (same(slots_[i], k)) return false;
    }
  }
  void grow() {
    std::vector<Key> old(2 * slots_.size(), empty_);
    old.swap(slots_);
    --shift_;
    size_ = 0;
    for (const Key& k : old)
      if (!same(k, empty_)) place(k);
  }
  std::vector<Key> slots_;
  Key empty_;
  std::size_t size_ = 0;
  int shift_ = 60;  // 64 - log2(slots)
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
  check(o.safety_rounds >= 0 && o.safety_rounds <= 100, "--safety-rounds must be between 0 and 100");
  check(std::isfinite(o.margin) && o.margin <= 5, "--margin must be at most 5 m (negative: two voxels of the map)");
  check(std::isfinite(o.quantum) && o.quantum >= 0.001 && o.quantum <= 0.1, "--quantum must be between 0.001 and 0.1 m");
  check(o.range / o.quantum < 65000, "--range / --quantum must stay below 65,000 (ranges are 16-bit)");
  if (o.band) {
    check(std::isfinite(o.band->first) && std::isfinite(o.band->second), "--band must be two finite heights");
    check(o.band->first < o.band->second, "--band: z_min must be below z_max");
  }
}

double stopMargin(double margin, const map::VoxelGrid& grid) { return margin < 0 ? 2 * grid.resolution() : margin; }

std::optional<formats::VoxelFaces> voxelFacesOf(const map::VoxelGrid& grid, double margin) {
  const formats::VoxelFaces v{grid.origin(), grid.resolution(), stopMargin(margin, grid)};
  if (!formats::validVoxelFaces(v, true)) return std::nullopt;
  return v;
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
  std::vector<std::uint8_t> stopped;  // per ray: the map stopped it short (an obstacle or unknown space)
  dirs.reserve(base * 2);
  dist.reserve(base * 2);
  obstacle.reserve(base * 2);
  stopped.reserve(base * 2);
  std::size_t steps = 0;
  const double q = o.quantum;
  const double margin = stopMargin(o.margin, grid);
  // A ray's end point in the record, from what the map says along it: `margin` (default two
  // voxels) short of the first non-free voxel, floored to the quantum:
  // the stored end point never passes it, and facets between such points stay clear of voxelised
  // (staircase) surfaces.
  auto endUnits = [&](const map::RayHit& h, double len) {
    const double reach = h.stop == map::Occupancy::free ? len : std::max(0.0, h.distance - margin);
    return std::floor(std::min(reach, len) / q);
  };
  auto endDistance = [&](const map::RayHit& h, double len) { return endUnits(h, len) * q; };
  auto keep = [&](const Vec3& d, double len, const map::RayHit& h) {
    steps += h.steps;
    const double units = endUnits(h, len);
    dirs.push_back(d);
    dist.push_back(units * q);
    obstacle.push_back(h.stop == map::Occupancy::occupied ? 1 : 0);
    stopped.push_back(h.stop != map::Occupancy::free ? 1 : 0);
    rec.range.push_back(std::uint16_t(units));
  };
  // Rays that do not wait on each other are cast together (map::castRays: several side by side in
  // vector lanes), with the same hits as one by one.
  std::vector<map::RayQuery> queries;
  std::vector<map::RayHit> hits, edge_hits;
  for (const Vec3& s : offsets) {
    const Vec3 d = s.normalized();
    queries.push_back({position, d, formats::maxRayLength(rec, d)});
  }
  map::castRays(grid, queries, hits);
  for (std::size_t i = 0; i < base; ++i) keep(queries[i].dir, queries[i].max_length, hits[i]);
  // A refinement ray: the mid-point of two rays' offsets (the decoder's formula, bit for bit), with
  // what the map gives along its direction (cast by the caller, with the others of its kind, from
  // the same direction d and full length max_length, which the caller passes on).
  auto addMidRay = [&](std::uint32_t a, std::uint32_t b, const Vec3& d, double max_length, const map::RayHit& hit) {
    rec.extra.push_back({a, b});
    keep(d, max_length, hit);
    offsets.push_back(0.5 * (offsets[a] + offsets[b]));
  };
  // Distance from the origin along the unit `d` to the plane through `p` with normal `n`; negative
  // when `d` runs parallel to the plane.
  auto alongToPlane = [](const Vec3& p, const Vec3& n, const Vec3& d) {
    const double denom = d.dot(n);
    return std::abs(denom) < 1e-12 ? -1.0 : p.dot(n) / denom;
  };

  // Refinement: bisect neighbouring rays (next azimuth, next height, same ring) whose end points
  // are more than refine_distance apart or whose directions are more than refine_angle apart.
  // Whether a pair splits depends on its two end points alone, so the bisections grow level by
  // level, each level's new rays cast together; the rays are then numbered depth-first, pair after
  // pair, the order in which one pair at a time would make them (and stop at kMaxRays).
  const double cos_limit = std::cos(o.refine_angle * kPi / 180.0);
  // A pair's ends are base rays (below `base`) or this refinement's new rays (base + k); `mid` is
  // the new ray between them (none: kNone), `left` the first of its two halves in the next level.
  constexpr std::uint32_t kNone = ~0u;
  struct Pair {
    std::uint32_t a, b, mid = kNone, left = 0;
  };
  std::vector<std::vector<Pair>> levels(1);
  const bool circle = o.fov_h >= 360.0;
  for (int r = 0; r < o.rings; ++r)
    for (int j = 0; j < o.rays_h; ++j)
      for (int k = 0; k < o.rays_v; ++k) {
        const std::uint32_t i = std::uint32_t((r * o.rays_h + j) * o.rays_v + k);
        if (j + 1 < o.rays_h || circle) levels[0].push_back({i, std::uint32_t((r * o.rays_h + (j + 1) % o.rays_h) * o.rays_v + k)});
        if (k + 1 < o.rays_v) levels[0].push_back({i, i + 1});
      }
  std::vector<Vec3> new_offset, new_dir;
  std::vector<double> new_dist, new_max_length;
  std::vector<map::RayHit> new_hit;
  for (int depth = 0; depth < o.refine_depth && !levels[depth].empty(); ++depth) {
    auto offsetOf = [&](std::uint32_t id) { return id < base ? offsets[id] : new_offset[id - base]; };
    auto endOf = [&](std::uint32_t id) { return id < base ? Vec3(dirs[id] * dist[id]) : Vec3(new_dir[id - base] * new_dist[id - base]); };
    auto dirOf = [&](std::uint32_t id) { return id < base ? dirs[id] : new_dir[id - base]; };
    std::vector<Pair> halves;
    queries.clear();
    for (Pair& p : levels[depth]) {
      if ((endOf(p.a) - endOf(p.b)).norm() <= o.refine_distance && dirOf(p.a).dot(dirOf(p.b)) >= cos_limit) continue;
      p.mid = std::uint32_t(base + new_offset.size());
      p.left = std::uint32_t(halves.size());
      const Vec3 mid = 0.5 * (offsetOf(p.a) + offsetOf(p.b));
      const Vec3 d = mid.normalized();
      new_offset.push_back(mid);
      new_dir.push_back(d);
      queries.push_back({position, d, formats::maxRayLength(rec, d)});
      halves.push_back({p.a, p.mid});
      halves.push_back({p.mid, p.b});
    }
    map::castRays(grid, queries, hits);
    for (std::size_t i = 0; i < queries.size(); ++i) {
      new_hit.push_back(hits[i]);
      new_dist.push_back(endDistance(hits[i], queries[i].max_length));
      new_max_length.push_back(queries[i].max_length);
    }
    levels.push_back(std::move(halves));
  }
  {
    std::vector<std::uint32_t> index_of(new_offset.size());
    auto indexOf = [&](std::uint32_t id) { return id < base ? id : index_of[id - base]; };
    std::vector<std::pair<std::uint32_t, std::uint32_t>> stack;  // level, pair
    bool full = false;
    for (std::uint32_t first = 0; first < levels[0].size() && !full; ++first) {
      stack.push_back({0, first});
      while (!stack.empty()) {
        const auto [level, i] = stack.back();
        stack.pop_back();
        const Pair& p = levels[level][i];
        if (p.mid == kNone) continue;
        if (rec.range.size() >= formats::kMaxRays) {
          full = true;
          break;
        }
        index_of[p.mid - base] = std::uint32_t(rec.range.size());
        addMidRay(indexOf(p.a), indexOf(p.b), new_dir[p.mid - base], new_max_length[p.mid - base], new_hit[p.mid - base]);
        stack.push_back({level + 1, p.left + 1});
        stack.push_back({level + 1, p.left});
      }
    }
  }
  rec.obstacle = obstacle;

  // Safety: a hull edge between two rays is a chord; where the map is shorter than the chord in
  // the mid direction, the polytope would cut into an obstacle or unknown space. Probe the
  // mid-point ray of every hull edge that could (an obstacle end or a depth change) and add the
  // ones that fall short as refinement rays; probe facet centres and pull in the facets that fall
  // short; grow the hull by them; until a round changes nothing (safety_rounds at most).
  const double tol = 0.5 * grid.resolution();
  // What a probe need not walk. The probe along the unit d runs between rays (two for an edge,
  // three for a facet) that are free as far as their ranges; a point of it at radius r lies within
  // r |d x e| of ray e's segment while r stays within e's range, so up to
  // min(range of e, s / |d x e|) for the nearest such ray e nothing on it is deeper than one
  // voxel s inside an obstacle or unknown space: the facets over it cannot hold the samples safety
  // forbids (issue 3: none deeper than one voxel). The walk starts there; an edge or facet whose
  // rays' end points all lie within a voxel of one another (every point of it and of its cone
  // within s of a ray) is not probed at all. (The farthest of the rays, as this took before,
  // walked more for little: 7.4 against 5.8 ms a polytope on fr_078_tidyup.bt, and 0.020% of the
  // samples not free against 0.027% over 200 random poses there, both far inside the 0.1% bound.)
  const double res = grid.resolution();
  auto probeStart = [&](const Vec3& d, std::initializer_list<std::uint32_t> rays) {
    double start = 0;
    for (auto v : rays) {
      const double sin = d.cross(dirs[v]).norm();
      start = std::max(start, sin * dist[v] <= res ? dist[v] : res / sin);
    }
    return start;
  };
  // Membership only (the probes run in facet order), so hash sets.
  // One pair per thread, kept: fresh tables each call cost page faults and cold caches (8% of the
  // stage in perf).
  thread_local FlatSet<std::uint64_t> probed(~std::uint64_t(0));
  thread_local FlatSet<std::array<std::uint64_t, 2>> probed_facets({~std::uint64_t(0), ~std::uint64_t(0)});
  probed.reset(4 * base);
  probed_facets.reset(4 * base);
  // The hull is built once and then grows: each round's new rays and pulled-in vertices (whose
  // flipped points move outward, so the old hull lies inside the new one) are inserted into it. It
  // is built afresh only when growth cannot vouch for the same facets (GrowingHull) or when the
  // flip radius changes (the longest ray was pulled in).
  std::size_t hull_rays = 0;  // rays in the hull's first build; the origin took the id after them
  double radius = 0;
  std::optional<GrowingHull> hull;
  auto hullId = [&](std::size_t ray) { return std::uint32_t(ray < hull_rays ? ray : ray + 1); };
  std::size_t builds = 0, growths = 0, facet_walks = 0, looks = 0;
  // The rounds need only the hull's facets, in the polytope's canonical order, and which vertex is
  // the origin; the polytope itself (vertices, the record's copy, the volume check) is built once,
  // after the last round.
  struct Mesh {
    std::vector<std::array<std::uint32_t, 3>> facets;
    std::uint32_t origin = 0;  // the origin's vertex index: the ray count when the mesh was made
    bool touchesOrigin(const std::array<std::uint32_t, 3>& f) const { return f[0] == origin || f[1] == origin || f[2] == origin; }
  };
  auto meshOf = [&](std::vector<std::array<std::uint32_t, 3>> facets) {
    if (facets.size() < 4) throw DataError(map_name, "degenerate polytope: its rays span no volume (all in one plane?)");
    return Mesh{canonicalFacets(std::move(facets), rec.range.size() + 1), std::uint32_t(rec.range.size())};
  };
  auto rebuild = [&] {
    ++builds;
    hull.emplace(flippedPoints(rec, offsets));
    hull_rays = rec.range.size();
    radius = flipRadius(rec);
    return meshOf(*hull->facets());
  };
  Mesh poly = rebuild();
  // The last round's facets off the origin, sorted as polytopeFromHull sorts, and the rays it pulled
  // in. A facet this round still has (kKept) has its edges in `probed` already; if none of its rays
  // was pulled in (kUnchanged), its key is in `probed_facets` too (or it needed no walk, and still
  // needs none): nothing to look up. (Facets on the last round's origin are left out: that index is a new
  // ray's now.)
  std::vector<std::array<std::uint32_t, 3>> before;
  std::vector<std::uint8_t> pulled_before;
  std::vector<std::uint8_t> status;
  constexpr std::uint8_t kNew = 0, kKept = 1, kUnchanged = 2;
  for (int round = 0; round < o.safety_rounds; ++round) {
    status.assign(poly.facets.size(), kNew);
    pulled_before.resize(rec.range.size() + 1, 0);  // the rays added since: not pulled in
    for (std::size_t i = 0, j = 0; i < poly.facets.size() && j < before.size(); ++i) {
      const auto& f = poly.facets[i];
      while (j < before.size() && before[j] < f) ++j;
      if (j == before.size() || before[j] != f) continue;
      status[i] = pulled_before[f[0]] || pulled_before[f[1]] || pulled_before[f[2]] ? kKept : kUnchanged;
    }
    std::vector<std::pair<std::uint32_t, std::uint32_t>> edges;
    std::vector<std::size_t> add;  // edges whose probe fell short: the probe is the new ray
    std::vector<double> chords;  // per edge: where the ray of its mid direction meets it
    std::vector<Vec3> edge_dir;
    std::vector<double> edge_start;  // per edge: where its probe's walk starts, along d
    queries.clear();
    for (std::size_t fi = 0; fi < poly.facets.size(); ++fi) {
      if (status[fi] != kNew) continue;
      const auto& f = poly.facets[fi];
      for (int k = 0; k < 3; ++k) {
        std::uint32_t a = f[k], b = f[(k + 1) % 3];
        if (a > b) std::swap(a, b);
        if (b == poly.origin || !probed.insert(std::uint64_t(a) << 32 | b)) continue;
        if (!obstacle[a] && !obstacle[b] && std::abs(dist[a] - dist[b]) <= tol) continue;
        const Vec3 d = (0.5 * (offsets[a] + offsets[b])).normalized();
        // Where the chord Pa-Pb meets the ray of direction d (d lies in the plane of the two rays):
        // the plane through the chord, perpendicular to that plane.
        const Vec3 pa = dirs[a] * dist[a], pb = dirs[b] * dist[b];
        const Vec3 e = pb - pa;
        if (e.squaredNorm() <= 4 * res * res) continue;  // every point of the chord within s of A or B
        const double chord = alongToPlane(pa, e.cross(d.cross(e)), d);
        if (chord < 0) continue;
        // Where the chord falls short of the lower bound, it is the probe's length either way, and the
        // bound spares maxRayLength's hypot (a fifth of an edge probe's set-up).
        const double length = chord < formats::maxRayLengthLowerBound(rec, d) ? chord : std::min(formats::maxRayLength(rec, d), chord);
        const double start = probeStart(d, {a, b});
        if (start >= length || start >= chord - tol) continue;
        edges.push_back({a, b});
        chords.push_back(chord);
        edge_dir.push_back(d);
        edge_start.push_back(start);
        queries.push_back({position + d * start, d, length - start});
      }
    }
    map::castRays(grid, queries, edge_hits);
    for (std::size_t i = 0; i < edges.size(); ++i) {
      const map::RayHit& h = edge_hits[i];
      steps += h.steps;
      if (h.stop != map::Occupancy::free && edge_start[i] + h.distance < chords[i] - tol) add.push_back(i);
    }
    // Facet interiors: where the map is shorter than a facet along a probe's direction, pull the
    // facet's vertices in so that it passes there. Ranges only shrink, so safety only grows.
    std::vector<std::uint32_t> moved;
    // A facet that passed before with the same three ranges passes again: probe it once.
    // (Ray indices are below 2^20 and ranges 16-bit: the six fit in two words.)
    auto facetKey = [&](const std::array<std::uint32_t, 3>& f) {
      return std::array<std::uint64_t, 2>{std::uint64_t(f[0]) << 40 | std::uint64_t(f[1]) << 20 | f[2],
                                          std::uint64_t(rec.range[f[0]]) << 32 | std::uint64_t(rec.range[f[1]]) << 16 |
                                              rec.range[f[2]]};
    };
    // Every facet off the origin is probed. Facets with a ray the map stopped short (at an obstacle
    // or at unknown space) were the only ones once; but three rays free to their full 10 m can
    // hold a pocket of unknown space between them (pillar.pcd: 92 samples deeper than a voxel in
    // one polytope of 200, unknown from 9.82 m under a facet at 10 m). Those are looked at more
    // cheaply (facetProbe).
    // Whether the map is free at a point given relative to the robot: VoxelGrid::state with a product
    // for its division, for looks (not walks), many a facet.
    auto freeAt = [&, from_origin = Vec3(position - grid.origin()), inv = 1.0 / res, dims = grid.dims()](const Vec3& p) {
      const Vec3 u = (from_origin + p) * inv;
      // Outside the grid (or NaN) before the conversion, which a huge value would overflow.
      if (!(u.x() >= 0 && u.y() >= 0 && u.z() >= 0 && u.x() < dims.x() && u.y() < dims.y() && u.z() < dims.z())) return false;
      return map::Occupancy(grid.cells()[grid.linear(map::Index3(int(u.x()), int(u.y()), int(u.z())))]) == map::Occupancy::free;
    };
    // The probes of a facet: directions through it, the distance to the facet along each, and where
    // each walk starts (probeStart); none where a walk need not run. Appends to the three lists;
    // returns how many.
    // - A narrow facet is walked at its centre.
    // - A wide one (corners' rays more than 30 degrees apart: the lid over the unsampled cone above
    //   the steepest rays or below the lowest, or a facet over a gap in the rays) spans directions no
    //   ray looked along, where one probe misses what the map holds nearer its corners and edges
    //   (pillar.pcd: a 60-degree facet over a column of unknown space, free at its centre). It is
    //   walked at points laid in rows along its longest edge, neighbours at most 6 degrees apart (at
    //   most 16 rows of 16: 6 degrees up to 96 across). Most wide facets are needles of the lids'
    //   fans, which one row covers; cut into n x n sub-triangles (n the widest angle over 10 degrees,
    //   2 to 8: the rule before 2026-12-24) they took 64 probes where 8 to 16 do.
    // - A facet whose three rays ran free is also looked at one voxel inside, at points at most two
    //   voxels apart (at most 16 rows of 16), and walked where the map is not free there: a pillar
    //   stood between three rays free to their full 10 m, 0.73 m apart, and poked 0.5 m into the
    //   polytope between its probes (`mmm-world --preset medium --seed 5`: 11 samples deeper than a
    //   voxel in 2 of 400 random poses).
    // Each row covers the band of the facet from it to the next row toward the corner across (its
    // points' shadows fall on the row, the longest edge's two angles being acute), so rows start a
    // quarter of a band from the longest edge: a row through the middle of a needle missed the
    // needle's ends (pillar.pcd: an obstacle 0.16 m inside a 63-degree needle, 7.6 degrees from the
    // nearest probe).
    const double cos_wide = std::cos(30.0 * kPi / 180.0);
    constexpr double kWideStep = 6.0 * kPi / 180.0;
    constexpr int kMaxRows = 16;
    const double look_step = 2 * res;
    auto facetProbe = [&](const std::array<std::uint32_t, 3>& f, std::vector<map::RayQuery>& out_query,
                          std::vector<double>& out_start, std::vector<double>& out_surface) {
      const Vec3 pa = dirs[f[0]] * dist[f[0]], pb = dirs[f[1]] * dist[f[1]], pc = dirs[f[2]] * dist[f[2]];
      // Corners within sqrt(3) s of one another: every point of the facet within s of a corner.
      const double near = 3 * res * res;
      if ((pa - pb).squaredNorm() <= near && (pb - pc).squaredNorm() <= near && (pc - pa).squaredNorm() <= near) return 0;
      const Vec3 n = (pb - pa).cross(pc - pa);
      const double cab = dirs[f[0]].dot(dirs[f[1]]), cbc = dirs[f[1]].dot(dirs[f[2]]), cca = dirs[f[2]].dot(dirs[f[0]]);
      const bool wide = std::min({cab, cbc, cca}) < cos_wide;
      // A facet whose three rays the map did not stop (each free to its full length) is walked only
      // where the map is not free one voxel inside it. Such facets make up most of an open scene;
      // a pocket of unknown space between their rays lies at the rim of what was seen, against the
      // facet; and walking them all cost 16% on the open world, against 3% for this look.
      const bool all_free = !stopped[f[0]] && !stopped[f[1]] && !stopped[f[2]];
      // One voxel along the facet's normal, inward: where a facet over free rays is looked at.
      const Vec3 inward = all_free ? Vec3(n * (-res / n.norm())) : Vec3::Zero();
      int count = 0;
      auto probe = [&](const Vec3& point) {
        if (all_free) {
          ++looks;
          if (freeAt(point + inward)) return;
        }
        const Vec3 d = point.normalized();
        const double surface = alongToPlane(pa, n, d);
        if (!(surface > tol)) return;
        const double start = probeStart(d, {f[0], f[1], f[2]});
        if (start >= surface - tol) return;
        out_query.push_back({position + d * start, d, surface - start});
        out_start.push_back(start);
        out_surface.push_back(surface);
        ++count;
        ++facet_walks;
      };
      if (!wide) probe((pa + pb + pc) / 3);
      if (!wide && !all_free) return count;
      // A-B the longest edge (by angle), C the corner across it; row r at t_r = (r + 1/4) / rows of
      // the way from A-B to C, its points evenly along it.
      const double ab = std::acos(std::clamp(cab, -1.0, 1.0)), bc = std::acos(std::clamp(cbc, -1.0, 1.0)),
                   ca = std::acos(std::clamp(cca, -1.0, 1.0));
      const int longest = ab >= bc && ab >= ca ? 0 : bc >= ca ? 1 : 2;
      const Vec3& A = longest == 0 ? pa : longest == 1 ? pb : pc;
      const Vec3& B = longest == 0 ? pb : longest == 1 ? pc : pa;
      const Vec3& C = longest == 0 ? pc : longest == 1 ? pa : pb;
      const Vec3 e = B - A;
      const Vec3 foot = e.squaredNorm() > 0 ? Vec3(A + e * std::clamp((C - A).dot(e) / e.squaredNorm(), 0.0, 1.0)) : A;
      int along = 1, rows = 1;
      if (wide) {
        along = int(std::ceil(std::max({ab, bc, ca}) / kWideStep));
        rows = int(std::ceil(std::acos(std::clamp(C.normalized().dot(foot.normalized()), -1.0, 1.0)) / kWideStep));
      }
      if (all_free) {
        along = std::max(along, int(std::ceil(e.norm() / look_step)));
        rows = std::max(rows, int(std::ceil((C - foot).norm() / look_step)));
      }
      along = std::clamp(along, 1, kMaxRows);
      rows = std::clamp(rows, 1, kMaxRows);
      if (!wide && along == 1 && rows == 1) return count;  // the centre was enough
      for (int r = 0; r < rows; ++r) {
        const double t = (r + 0.25) / rows;
        const Vec3 a0 = A + t * (C - A), b0 = B + t * (C - B);
        const int m = std::max(1, int(std::ceil((1 - t) * along)));
        // Looked at first when the facet's rays ran free (a narrow facet has rows only then), else
        // walked at every point.
        for (int k = 0; k < m; ++k) probe(a0 + ((k + 0.5) / m) * (b0 - a0));
      }
      return count;
    };
    // The probes are cast together with the ranges as the round found them; a facet whose ranges
    // an earlier facet of this round pulled in is measured and probed again alone, as one by one
    // would. (A facet none of whose rays was pulled has the probes, key and answers of the first pass.)
    queries.clear();
    std::vector<std::uint32_t> first_query(poly.facets.size(), ~0u);  // per facet: its probes' first query
    std::vector<std::uint16_t> probes(poly.facets.size(), 0);         // and how many
    std::vector<double> probe_start, probe_surface;                    // per query
    std::vector<map::RayQuery> again_query;                            // a facet probed again, alone
    std::vector<double> again_start, again_surface;
    for (std::size_t i = 0; i < poly.facets.size(); ++i) {
      const auto& f = poly.facets[i];
      if (status[i] == kUnchanged || poly.touchesOrigin(f) || probed_facets.contains(facetKey(f))) continue;
      const std::uint32_t first = std::uint32_t(queries.size());
      if (const int count = facetProbe(f, queries, probe_start, probe_surface); count > 0) {
        first_query[i] = first;
        probes[i] = std::uint16_t(count);  // at most 1 + 16 x 16
      }
    }
    map::castRays(grid, queries, hits);
    std::vector<std::uint8_t> pulled(rec.range.size() + 1, 0);  // this round's, so far
    for (std::size_t i = 0; i < poly.facets.size(); ++i) {
      const auto& f = poly.facets[i];
      const bool pulled_since = pulled[f[0]] || pulled[f[1]] || pulled[f[2]];
      if (!pulled_since && first_query[i] == ~0u) continue;  // unchanged, on the origin, probed before, or too close
      if (poly.touchesOrigin(f) || !probed_facets.insert(facetKey(f))) continue;
      again_query.clear(), again_start.clear(), again_surface.clear();
      const int count = pulled_since ? facetProbe(f, again_query, again_start, again_surface) : probes[i];
      // The facet passes where every probe reaches it; else all three corners are pulled in by the
      // smallest ratio of the map's distance to the facet's (which scales the facet's plane so).
      double scale = 1;
      bool short_of_it = false;
      for (int k = 0; k < count; ++k) {
        const std::size_t at = first_query[i] + std::size_t(k);
        const map::RayHit h = pulled_since ? grid.castRay(again_query[k].from, again_query[k].dir, again_query[k].max_length) : hits[at];
        steps += h.steps;
        const double start = pulled_since ? again_start[k] : probe_start[at], surface = pulled_since ? again_surface[k] : probe_surface[at];
        const double stop = start + h.distance;
        if (h.stop == map::Occupancy::free || stop >= surface - tol) continue;
        scale = std::min(scale, std::max(0.0, stop - tol) / surface);
        short_of_it = true;
      }
      if (!short_of_it) continue;
      for (auto v : f) {
        const double units = std::floor(dist[v] * scale / q);
        if (units * q < dist[v]) {
          dist[v] = units * q;
          rec.range[v] = std::uint16_t(units);
          moved.push_back(v);
          pulled[v] = 1;
        }
      }
    }
    before.clear();
    for (const auto& f : poly.facets)
      if (!poly.touchesOrigin(f)) before.push_back(f);
    pulled_before = std::move(pulled);
    if (add.empty() && moved.empty()) break;
    const std::size_t old_rays = rec.range.size();
    for (std::size_t i : add) {
      if (rec.range.size() >= formats::kMaxRays) break;
      // The probe walked the new ray's own direction from its start and stopped at a voxel before
      // its shorter length; the new ray is walked from the origin (it may stop sooner, before the
      // probe's start). When the probe started at the origin, that walk is the probe's, steps and
      // all (counted once).
      const double full = formats::maxRayLength(rec, edge_dir[i]);
      map::RayHit walked = edge_hits[i];
      walked.steps = 0;
      if (edge_start[i] > 0) {
        walked = grid.castRay(position, edge_dir[i], full);
        steps += walked.steps;
      }
      addMidRay(edges[i].first, edges[i].second, edge_dir[i], full, walked);
    }
    rec.obstacle = obstacle;
    if (flipRadius(rec) != radius) {
      poly = rebuild();
      continue;
    }
    std::sort(moved.begin(), moved.end());
    moved.erase(std::unique(moved.begin(), moved.end()), moved.end());
    for (auto v : moved) hull->add(flipRay(rec, offsets[v], v, radius), hullId(v), hullId(v));
    for (std::size_t i = old_rays; i < rec.range.size(); ++i)
      hull->add(flipRay(rec, offsets[i], i, radius), hullId(i), hullId(rec.extra[i - base][0]));
    auto facets = hull->facets();
    if (!facets) {
      poly = rebuild();
      continue;
    }
    // Hull ids back to vertex indices: rays after the first build sit one above their index, and
    // the origin (the id after the first build's rays) is the last vertex.
    const std::uint32_t origin = std::uint32_t(rec.range.size());
    for (auto& f : *facets)
      for (auto& v : f) v = v < hull_rays ? v : v == hull_rays ? origin : v - 1;
    ++growths;
    poly = meshOf(std::move(*facets));
  }
  StarConvexPolytope built = polytopeFromCanonicalFacets(rec, offsets, std::move(poly.facets), map_name);
  if (polytope) *polytope = std::move(built);
  if (stats) {
    stats->base_rays = base;
    stats->refinement_rays = rec.extra.size();
    stats->voxel_steps = steps;
    stats->hull_builds = builds;
    stats->hull_growths = growths;
    stats->facet_probes = facet_walks;
    stats->facet_looks = looks;
  }
  return rec;
}

}  // namespace mmm::freespace
