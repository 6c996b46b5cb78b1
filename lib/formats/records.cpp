#include "formats/records.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "core/error.hpp"
#include "core/file_io.hpp"

namespace mmm::formats {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr std::size_t kPolytopeFixed = 88;  // bytes before the extra-ray table

void expectEnd(const ByteReader& r, const char* what) {
  if (r.remaining() != 0)
    r.fail(r.offset(), std::to_string(r.remaining()) + " unexpected bytes after the " + what + " record");
}

template <class T>
T checkedRange(ByteReader& r, const char* what, T lo, T hi) {
  const std::uint64_t at = r.offset();
  T v = std::is_floating_point_v<T> ? r.getFinite<T>(what) : r.get<T>(what);
  if (v < lo || v > hi)
    r.fail(at, std::string(what) + " = " + std::to_string(v) + " is outside [" + std::to_string(lo) + ", " +
                   std::to_string(hi) + "]");
  return v;
}

// Unit length within 1e-3: what every reader of a stored direction asks, and the FRNT writer checks.
bool isUnit(const std::array<float, 3>& d) {
  const double len = std::sqrt(double(d[0]) * d[0] + double(d[1]) * d[1] + double(d[2]) * d[2]);
  return std::abs(len - 1.0) <= 1e-3;
}

}  // namespace

std::vector<Vec3> sampleOffsets(const PolytopeRecord& rec, const std::string& file, std::uint64_t offset) {
  const SamplingPattern& p = rec.pattern;
  std::vector<Vec3> out;
  out.reserve(rec.rayCount());
  const double half_v = double(p.fov_v) * kPi / 360.0;
  const bool full_circle = p.fov_h >= 360.0f;
  for (std::uint32_t i = 0; i < p.rings; ++i) {
    const double rho = double(p.range) / double(1u << i);
    const double reach = rho * std::tan(half_v);
    const double h_lo = std::max(double(p.z_min) - rec.origin.z(), -reach);
    const double h_hi = std::min(double(p.z_max) - rec.origin.z(), reach);
    if (h_lo > h_hi)
      throw DataError(file, offset, "the height band " + std::to_string(p.z_min) + ".." + std::to_string(p.z_max) +
                                        " does not meet the vertical field of view at ring " + std::to_string(i));
    for (std::uint32_t j = 0; j < p.rays_h; ++j) {
      double phi = p.yaw;
      if (full_circle)
        phi += 2.0 * kPi * j / p.rays_h;
      else if (p.rays_h > 1)
        phi += (double(p.fov_h) * kPi / 180.0) * (double(j) / (p.rays_h - 1) - 0.5);
      const double c = std::cos(phi), s = std::sin(phi);
      for (std::uint32_t k = 0; k < p.rays_v; ++k) {
        const double h = p.rays_v == 1 ? 0.5 * (h_lo + h_hi) : h_lo + (h_hi - h_lo) * k / (p.rays_v - 1);
        out.emplace_back(rho * c, rho * s, h);
      }
    }
  }
  for (const auto& e : rec.extra) {
    const Vec3 mid = 0.5 * (out[e[0]] + out[e[1]]);
    if (mid.norm() == 0.0) throw DataError(file, offset, "refinement ray " + std::to_string(out.size()) + " has no direction");
    out.push_back(mid);
  }
  return out;
}

namespace {
// How far a ray of direction d runs before it leaves the band (infinite along it).
double bandLength(const PolytopeRecord& rec, const Vec3& d) {
  if (d.z() > 0) return (double(rec.pattern.z_max) - rec.origin.z()) / d.z();
  if (d.z() < 0) return (double(rec.pattern.z_min) - rec.origin.z()) / d.z();
  return std::numeric_limits<double>::infinity();
}
}  // namespace

double maxRayLength(const PolytopeRecord& rec, const Vec3& d) {
  const double horizontal = std::hypot(d.x(), d.y());
  const double len = horizontal > 0 ? double(rec.pattern.range) / horizontal : std::numeric_limits<double>::infinity();
  return std::max(std::min(len, bandLength(rec, d)), 0.0);
}

double maxRayLengthLowerBound(const PolytopeRecord& rec, const Vec3& d) {
  return std::max(std::min(double(rec.pattern.range) * (1 - 1e-12), bandLength(rec, d)), 0.0);
}

std::vector<Vec3> rayEndPoints(const PolytopeRecord& rec, const std::vector<Vec3>& offsets) {
  std::vector<Vec3> out;
  out.reserve(offsets.size());
  for (std::size_t i = 0; i < offsets.size(); ++i)
    out.push_back(rec.origin + offsets[i].normalized() * (double(rec.range[i]) * rec.quantum));
  return out;
}

Bytes encodePolytope(const PolytopeRecord& rec) {
  const std::uint32_t n = rec.rayCount();
  if (rec.range.size() != n || rec.obstacle.size() != n)
    throw Error(ExitCode::software, "polytope record: range/obstacle arrays do not match the ray count");
  Bytes out;
  out.reserve(kPolytopeFixed + rec.extra.size() * 8 + n * 2 + (n + 7) / 8);
  ByteWriter w(out);
  const SamplingPattern& p = rec.pattern;
  w.put(rec.robot);
  w.put(rec.sequence);
  w.put(rec.stamp);
  for (int a = 0; a < 3; ++a) w.put(rec.origin[a]);
  w.put(p.range);
  w.put(p.yaw);
  w.put(p.fov_h);
  w.put(p.fov_v);
  w.put(p.z_min);
  w.put(p.z_max);
  w.put(p.rings);
  w.put(p.rays_h);
  w.put(p.rays_v);
  w.put<std::uint16_t>(0);
  w.put(p.refine_distance);
  w.put(p.refine_angle);
  w.put(rec.quantum);
  w.put<std::uint32_t>(static_cast<std::uint32_t>(rec.extra.size()));
  for (const auto& e : rec.extra) {
    w.put(e[0]);
    w.put(e[1]);
  }
  for (std::uint16_t r : rec.range) w.put(r);
  std::uint8_t byte = 0;
  for (std::uint32_t i = 0; i < n; ++i) {
    if (rec.obstacle[i]) byte |= std::uint8_t(1u << (i % 8));
    if (i % 8 == 7) {
      w.put(byte);
      byte = 0;
    }
  }
  if (n % 8 != 0) w.put(byte);
  return out;
}

PolytopeRecord decodePolytope(const Chunk& chunk, const std::string& file) {
  ByteReader r(chunk.payload, file, chunk.payload_offset);
  PolytopeRecord rec;
  SamplingPattern& p = rec.pattern;
  rec.robot = r.get<std::uint32_t>("robot id");
  rec.sequence = r.get<std::uint32_t>("sequence number");
  rec.stamp = r.getFinite<double>("time stamp");
  for (int a = 0; a < 3; ++a) rec.origin[a] = checkedRange<double>(r, "origin coordinate", -1e7, 1e7);
  p.range = checkedRange<float>(r, "range", 1e-3f, 1e3f);
  p.yaw = checkedRange<float>(r, "yaw", -100.0f, 100.0f);
  p.fov_h = checkedRange<float>(r, "horizontal field of view", 1e-3f, 360.0f);
  p.fov_v = checkedRange<float>(r, "vertical field of view", 0.0f, 179.0f);
  p.z_min = checkedRange<float>(r, "band z_min", -1e7f, 1e7f);
  const std::uint64_t zmax_at = r.offset();
  p.z_max = checkedRange<float>(r, "band z_max", -1e7f, 1e7f);
  if (p.z_max < p.z_min) r.fail(zmax_at, "band z_max is below z_min");
  p.rings = checkedRange<std::uint16_t>(r, "ring count", 1, kMaxRings);
  p.rays_h = checkedRange<std::uint16_t>(r, "horizontal ray count", 1, 65535);
  p.rays_v = checkedRange<std::uint16_t>(r, "vertical ray count", 1, 65535);
  const std::uint64_t reserved_at = r.offset();
  if (r.get<std::uint16_t>("reserved") != 0) r.fail(reserved_at, "reserved field is not zero");
  p.refine_distance = checkedRange<float>(r, "refinement distance", 0.0f, 1e4f);
  p.refine_angle = checkedRange<float>(r, "refinement angle", 0.0f, 180.0f);
  rec.quantum = checkedRange<float>(r, "range quantum", 1e-4f, 1.0f);
  const std::uint32_t base = p.baseRays();
  if (base > kMaxRays) r.fail(chunk.payload_offset + 64, "sampling pattern has " + std::to_string(base) +
                                                             " rays, more than the limit of " + std::to_string(kMaxRays));
  const std::uint64_t extra_at = r.offset();
  const auto extra = r.get<std::uint32_t>("refinement ray count");
  if (extra > kMaxRays - base) r.fail(extra_at, "refinement ray count " + std::to_string(extra) + " exceeds the limit");
  r.need(extra, 8, "refinement rays");
  rec.extra.resize(extra);
  for (std::uint32_t e = 0; e < extra; ++e) {
    const std::uint64_t at = r.offset();
    const auto a = r.get<std::uint32_t>("refinement parent");
    const auto b = r.get<std::uint32_t>("refinement parent");
    if (a >= base + e || b >= base + e || a == b)
      r.fail(at, "refinement ray " + std::to_string(base + e) + " names parents " + std::to_string(a) + ", " +
                     std::to_string(b) + " that are not two distinct earlier rays");
    rec.extra[e] = {a, b};
  }
  const std::uint32_t n = base + extra;
  const std::uint64_t ranges_at = r.offset();
  const std::uint64_t want = std::uint64_t(n) * 2 + (n + 7) / 8;
  if (r.remaining() != want)
    r.fail(ranges_at, "ray data is " + std::to_string(r.remaining()) + " bytes, expected " + std::to_string(want) +
                          " for " + std::to_string(n) + " rays");
  rec.range.resize(n);
  for (auto& v : rec.range) v = r.get<std::uint16_t>("range");
  rec.obstacle.resize(n);
  const ByteSpan bits = r.take((n + 7) / 8, "obstacle bits");
  for (std::uint32_t i = 0; i < n; ++i) rec.obstacle[i] = (bits[i / 8] >> (i % 8)) & 1u;
  if (n % 8 != 0 && (bits.back() >> (n % 8)) != 0) r.fail(r.offset() - 1, "unused obstacle bits are not zero");
  // A stored range may not exceed its ray's maximum length (plus one quantum of rounding).
  const std::vector<Vec3> offsets = sampleOffsets(rec, file, chunk.payload_offset);
  for (std::uint32_t i = 0; i < n; ++i)
    if (double(rec.range[i]) * rec.quantum > maxRayLength(rec, offsets[i].normalized()) + rec.quantum)
      r.fail(ranges_at + 2 * i, "range of ray " + std::to_string(i) + " exceeds its sample distance");
  return rec;
}

Bytes encodeLibraryHeader(const LibraryHeader& h) {
  Bytes out;
  out.reserve(56);  // (reserving first also spares GCC 12 a false -Wstringop-overflow)
  ByteWriter w(out);
  w.put(h.owner);
  w.put<std::uint8_t>(h.bounded ? 1 : 0);
  for (int i = 0; i < 3; ++i) w.put<std::uint8_t>(0);
  for (int a = 0; a < 3; ++a) w.put(h.bounded ? h.region.min[a] : 0.0);
  for (int a = 0; a < 3; ++a) w.put(h.bounded ? h.region.max[a] : 0.0);
  return out;
}

LibraryHeader decodeLibraryHeader(const Chunk& chunk, const std::string& file) {
  ByteReader r(chunk.payload, file, chunk.payload_offset);
  LibraryHeader h;
  h.owner = r.get<std::uint32_t>("owner robot id");
  const std::uint64_t flag_at = r.offset();
  const auto bounded = r.get<std::uint8_t>("region flag");
  if (bounded > 1) r.fail(flag_at, "region flag must be 0 or 1");
  h.bounded = bounded == 1;
  for (int i = 0; i < 3; ++i)
    if (r.get<std::uint8_t>("reserved") != 0) r.fail(r.offset() - 1, "reserved byte is not zero");
  Box3 box;
  for (int a = 0; a < 3; ++a) box.min[a] = checkedRange<double>(r, "region minimum", -1e7, 1e7);
  const std::uint64_t max_at = r.offset();
  for (int a = 0; a < 3; ++a) box.max[a] = checkedRange<double>(r, "region maximum", -1e7, 1e7);
  if (h.bounded) {
    if (box.empty()) r.fail(max_at, "region maximum is below its minimum");
    h.region = box;
  } else if (box.min != Vec3::Zero() || box.max != Vec3::Zero()) {
    r.fail(chunk.payload_offset + 8, "an unbounded library must store a zero region");
  }
  expectEnd(r, "library header");
  return h;
}

Bytes encodeVersionVector(const VersionVector& v) {
  Bytes out;
  out.reserve(4 + 8 * v.size());
  ByteWriter w(out);
  w.put<std::uint32_t>(static_cast<std::uint32_t>(v.size()));
  for (const auto& e : v) {
    w.put(e.robot);
    w.put(e.next_sequence);
  }
  return out;
}

VersionVector decodeVersionVector(const Chunk& chunk, const std::string& file) {
  ByteReader r(chunk.payload, file, chunk.payload_offset);
  const std::uint64_t count_at = r.offset();
  const auto n = r.get<std::uint32_t>("version vector size");
  if (n > kMaxVersionEntries) r.fail(count_at, "version vector declares " + std::to_string(n) + " robots, more than the limit");
  r.need(n, 8, "version vector entries");
  VersionVector v(n);
  for (std::uint32_t i = 0; i < n; ++i) {
    const std::uint64_t at = r.offset();
    v[i].robot = r.get<std::uint32_t>("robot id");
    v[i].next_sequence = r.get<std::uint32_t>("next sequence number");
    if (i > 0 && v[i].robot <= v[i - 1].robot) r.fail(at, "version vector robots are not strictly increasing");
  }
  expectEnd(r, "version vector");
  return v;
}

Bytes encodeFrontiers(const std::vector<FrontierRecord>& f) {
  Bytes out;
  out.reserve(4 + f.size() * kFrontierRecordBytes);
  ByteWriter w(out);
  w.put<std::uint32_t>(static_cast<std::uint32_t>(f.size()));
  for (const auto& r : f) {
    // A normal, area or centre decodeFrontiers refuses is a bug here, never a file: a library no
    // reader could open again.
    if (!isUnit(r.normal) || !(r.area >= 0.f && r.area <= 1e8f) || !(r.centre.allFinite() && r.centre.cwiseAbs().maxCoeff() <= 2e7))
      throw Error(ExitCode::software, "frontier of polytope (" + std::to_string(r.robot) + ", " + std::to_string(r.sequence) +
                                          ") facet " + std::to_string(r.facet) + " has no unit normal, area or centre: not written");
    w.put(r.robot);
    w.put(r.sequence);
    w.put(r.facet);
    for (int a = 0; a < 3; ++a) w.put<double>(r.centre[a]);
    for (int a = 0; a < 3; ++a) w.put<float>(r.normal[a]);
    w.put<float>(r.area);
  }
  return out;
}

std::vector<FrontierRecord> decodeFrontiers(const Chunk& chunk, const std::string& file) {
  ByteReader r(chunk.payload, file, chunk.payload_offset);
  const std::uint64_t count_at = r.offset();
  const auto n = r.get<std::uint32_t>("frontier count");
  if (n > kMaxFrontiers) r.fail(count_at, "FRNT declares " + std::to_string(n) + " frontiers, more than the limit");
  r.need(n, kFrontierRecordBytes, "frontier records");
  std::vector<FrontierRecord> v(n);
  for (std::uint32_t i = 0; i < n; ++i) {
    const std::uint64_t at = r.offset();
    FrontierRecord& f = v[i];
    f.robot = r.get<std::uint32_t>("frontier robot id");
    f.sequence = r.get<std::uint32_t>("frontier sequence number");
    f.facet = r.get<std::uint32_t>("frontier facet index");
    if (f.facet >= 2 * kMaxRays + 2) r.fail(at + 8, "frontier facet index beyond any polytope's facets");
    for (int a = 0; a < 3; ++a) f.centre[a] = checkedRange<double>(r, "frontier centre", -2e7, 2e7);
    const std::uint64_t normal_at = r.offset();
    for (int a = 0; a < 3; ++a) f.normal[a] = checkedRange<float>(r, "frontier normal", -1.001f, 1.001f);
    if (!isUnit(f.normal)) r.fail(normal_at, "frontier normal is not a unit vector");
    f.area = checkedRange<float>(r, "frontier area", 0.f, 1e8f);
    if (i > 0 && !(v[i - 1] < f)) r.fail(at, "frontier records are not in canonical order (robot, sequence, facet) or repeat");
  }
  expectEnd(r, "frontier records");
  return v;
}

namespace {

void putVec(ByteWriter& w, const Vec3& v) {
  for (int a = 0; a < 3; ++a) w.put<double>(v[a]);
}
void putDir(ByteWriter& w, const std::array<float, 3>& d) {
  for (int a = 0; a < 3; ++a) w.put<float>(d[a]);
}
Vec3 getPosition(ByteReader& r, const char* what) {
  Vec3 v;
  for (int a = 0; a < 3; ++a) v[a] = checkedRange<double>(r, what, -2e7, 2e7);
  return v;
}
std::array<float, 3> getUnit(ByteReader& r, const char* what) {
  const std::uint64_t at = r.offset();
  std::array<float, 3> d;
  for (int a = 0; a < 3; ++a) d[a] = checkedRange<float>(r, what, -1.001f, 1.001f);
  if (!isUnit(d)) r.fail(at, std::string(what) + " is not a unit vector");
  return d;
}
std::uint32_t getCount(ByteReader& r, const char* what, std::size_t record_bytes) {
  const std::uint64_t at = r.offset();
  const auto n = r.get<std::uint32_t>(what);
  if (n > kMaxFrontiers) r.fail(at, std::string(what) + " = " + std::to_string(n) + " is more than the limit");
  r.need(n, record_bytes, what);
  return n;
}

}  // namespace

std::size_t clusterIndex(const std::vector<ClusterRecord>& clusters, std::uint32_t id) {
  const auto it = std::lower_bound(clusters.begin(), clusters.end(), id,
                                   [](const ClusterRecord& c, std::uint32_t v) { return c.id < v; });
  return it != clusters.end() && it->id == id ? std::size_t(it - clusters.begin()) : clusters.size();
}

Bytes encodeClusters(const SfiRecords& s) {
  Bytes out;
  out.reserve(36 + s.clusters.size() * kClusterRecordBytes);
  ByteWriter w(out);
  const ClusterParameters& p = s.cluster_parameters;
  w.put(p.k);
  for (float f : {p.sigma, p.w_tangential, p.w_normal, p.w_normal_diff, p.max_extent, p.max_normal_spread}) w.put(f);
  w.put(s.next_cluster_id);
  w.put<std::uint32_t>(static_cast<std::uint32_t>(s.clusters.size()));
  for (const auto& c : s.clusters) {
    w.put(c.id);
    w.put(c.frontiers);
    putVec(w, c.centre);
    putDir(w, c.normal);
    w.put(c.area);
    w.put(c.extent);
    w.put(c.normal_spread);
  }
  return out;
}

Bytes encodeClusterOf(const SfiRecords& s) {
  Bytes out;
  out.reserve(4 + 4 * s.cluster_of.size());
  ByteWriter w(out);
  w.put<std::uint32_t>(static_cast<std::uint32_t>(s.cluster_of.size()));
  for (auto id : s.cluster_of) w.put(id);
  return out;
}

Bytes encodeViewpoints(const SfiRecords& s) {
  Bytes out;
  out.reserve(36 + s.viewpoints.size() * kViewpointRecordBytes);
  ByteWriter w(out);
  const ViewpointParameters& p = s.viewpoint_parameters;
  for (float f : {p.r_min, p.r_max, p.r_opt, p.w_theta, p.w_r, p.clearance, p.svp_radius}) w.put(f);
  w.put(p.map_checked);
  w.put<std::uint32_t>(static_cast<std::uint32_t>(s.viewpoints.size()));
  for (const auto& v : s.viewpoints) {
    w.put(v.cluster);
    w.put(v.super_viewpoint);
    putVec(w, v.position);
    putDir(w, v.direction);
    w.put(v.angle_error);
    w.put(v.distance);
  }
  return out;
}

Bytes encodeSuperViewpoints(const SfiRecords& s) {
  Bytes out;
  out.reserve(4 + s.super_viewpoints.size() * kSuperViewpointRecordBytes);
  ByteWriter w(out);
  w.put<std::uint32_t>(static_cast<std::uint32_t>(s.super_viewpoints.size()));
  for (const auto& v : s.super_viewpoints) {
    w.put(v.id);
    w.put(v.clusters);
    putVec(w, v.position);
    putDir(w, v.direction);
    w.put(v.area);
  }
  return out;
}

namespace {

void decodeClusters(const Chunk& chunk, const std::string& file, SfiRecords& s) {
  ByteReader r(chunk.payload, file, chunk.payload_offset);
  ClusterParameters& p = s.cluster_parameters;
  p.k = checkedRange<std::uint32_t>(r, "cluster k", 1, 100);
  p.sigma = checkedRange<float>(r, "cluster sigma", 1e-6f, 1e6f);
  p.w_tangential = checkedRange<float>(r, "cluster w_tangential", 0.f, 1e6f);
  p.w_normal = checkedRange<float>(r, "cluster w_normal", 0.f, 1e6f);
  p.w_normal_diff = checkedRange<float>(r, "cluster w_normal_diff", 0.f, 1e6f);
  p.max_extent = checkedRange<float>(r, "cluster max_extent", 1e-6f, 1e6f);
  p.max_normal_spread = checkedRange<float>(r, "cluster max_normal_spread", 1e-6f, 180.f);
  s.next_cluster_id = r.get<std::uint32_t>("next cluster id");
  const auto n = getCount(r, "cluster count", kClusterRecordBytes);
  s.clusters.resize(n);
  for (std::uint32_t i = 0; i < n; ++i) {
    const std::uint64_t at = r.offset();
    ClusterRecord& c = s.clusters[i];
    c.id = r.get<std::uint32_t>("cluster id");
    if (c.id >= s.next_cluster_id) r.fail(at, "cluster id " + std::to_string(c.id) + " is not below the next cluster id");
    if (i > 0 && c.id <= s.clusters[i - 1].id) r.fail(at, "cluster ids are not strictly increasing");
    c.frontiers = checkedRange<std::uint32_t>(r, "cluster frontier count", 1, kMaxFrontiers);
    c.centre = getPosition(r, "cluster centre");
    c.normal = getUnit(r, "cluster normal");
    c.area = checkedRange<float>(r, "cluster area", 0.f, 1e12f);
    c.extent = checkedRange<float>(r, "cluster extent", 0.f, 1e8f);
    c.normal_spread = checkedRange<float>(r, "cluster normal spread", 0.f, 180.f);
  }
  expectEnd(r, "cluster");
}

void decodeClusterOf(const Chunk& chunk, const std::string& file, SfiRecords& s) {
  ByteReader r(chunk.payload, file, chunk.payload_offset);
  const auto n = getCount(r, "cluster-of count", 4);
  s.cluster_of.resize(n);
  for (auto& id : s.cluster_of) id = r.get<std::uint32_t>("cluster of a frontier");
  expectEnd(r, "cluster-of");
}

void decodeViewpoints(const Chunk& chunk, const std::string& file, SfiRecords& s) {
  ByteReader r(chunk.payload, file, chunk.payload_offset);
  ViewpointParameters& p = s.viewpoint_parameters;
  p.r_min = checkedRange<float>(r, "viewpoint r_min", 0.f, 1e3f);
  p.r_max = checkedRange<float>(r, "viewpoint r_max", p.r_min, 1e3f);
  p.r_opt = checkedRange<float>(r, "viewpoint r_opt", 0.f, 1e3f);
  p.w_theta = checkedRange<float>(r, "viewpoint w_theta", 0.f, 1e6f);
  p.w_r = checkedRange<float>(r, "viewpoint w_r", 0.f, 1e6f);
  p.clearance = checkedRange<float>(r, "viewpoint clearance", 0.f, 1e3f);
  p.svp_radius = checkedRange<float>(r, "super viewpoint radius", 0.f, 1e6f);
  p.map_checked = checkedRange<std::uint32_t>(r, "viewpoint map flag", 0, 1);
  const auto n = getCount(r, "viewpoint count", kViewpointRecordBytes);
  s.viewpoints.resize(n);
  for (std::uint32_t i = 0; i < n; ++i) {
    const std::uint64_t at = r.offset();
    ViewpointRecord& v = s.viewpoints[i];
    v.cluster = r.get<std::uint32_t>("viewpoint cluster");
    if (i > 0 && v.cluster <= s.viewpoints[i - 1].cluster) r.fail(at, "viewpoint clusters are not strictly increasing");
    v.super_viewpoint = r.get<std::uint32_t>("viewpoint super viewpoint");
    v.position = getPosition(r, "viewpoint position");
    v.direction = getUnit(r, "viewpoint direction");
    v.angle_error = checkedRange<float>(r, "viewpoint angle error", 0.f, 3.1416f);
    v.distance = checkedRange<float>(r, "viewpoint distance", 0.f, 1e3f);
  }
  expectEnd(r, "viewpoint");
}

void decodeSuperViewpoints(const Chunk& chunk, const std::string& file, SfiRecords& s) {
  ByteReader r(chunk.payload, file, chunk.payload_offset);
  const auto n = getCount(r, "super viewpoint count", kSuperViewpointRecordBytes);
  s.super_viewpoints.resize(n);
  for (std::uint32_t i = 0; i < n; ++i) {
    const std::uint64_t at = r.offset();
    SuperViewpointRecord& v = s.super_viewpoints[i];
    v.id = r.get<std::uint32_t>("super viewpoint id");
    if (v.id == kNoId) r.fail(at, "super viewpoint id is the reserved value 0xFFFFFFFF");
    if (i > 0 && v.id <= s.super_viewpoints[i - 1].id) r.fail(at, "super viewpoint ids are not strictly increasing");
    v.clusters = checkedRange<std::uint32_t>(r, "super viewpoint cluster count", 1, kMaxFrontiers);
    v.position = getPosition(r, "super viewpoint position");
    v.direction = getUnit(r, "super viewpoint direction");
    v.area = checkedRange<float>(r, "super viewpoint area", 0.f, 1e12f);
  }
  expectEnd(r, "super viewpoint");
}

// SPEC.md, "SFI consistency": counts and references across FRNT, CLST, FCID, VIEW and SVPT.
void checkSfi(const LibraryFile& lib, const std::string& file, std::uint64_t cluster_at, std::uint64_t view_at) {
  const SfiRecords& s = lib.sfi;
  if (!s.has_clusters) return;
  if (s.cluster_of.size() != lib.frontiers.size())
    throw DataError(file, cluster_at, "FCID has " + std::to_string(s.cluster_of.size()) + " entries for " +
                                          std::to_string(lib.frontiers.size()) + " frontiers");
  std::vector<std::uint32_t> members(s.clusters.size(), 0);
  for (auto id : s.cluster_of) {
    if (id == kNoId) continue;
    const std::size_t i = clusterIndex(s.clusters, id);
    if (i == s.clusters.size())
      throw DataError(file, cluster_at, "a frontier is assigned to cluster " + std::to_string(id) + ", which CLST does not hold");
    ++members[i];
  }
  for (std::size_t i = 0; i < s.clusters.size(); ++i)
    if (members[i] != s.clusters[i].frontiers)
      throw DataError(file, cluster_at, "cluster " + std::to_string(s.clusters[i].id) + " declares " +
                                            std::to_string(s.clusters[i].frontiers) + " frontiers, FCID assigns it " +
                                            std::to_string(members[i]));
  if (!s.has_viewpoints) return;
  std::vector<std::uint32_t> held(s.super_viewpoints.size(), 0);
  for (const auto& v : s.viewpoints) {
    if (clusterIndex(s.clusters, v.cluster) == s.clusters.size())
      throw DataError(file, view_at, "a viewpoint names cluster " + std::to_string(v.cluster) + ", which CLST does not hold");
    const auto it = std::lower_bound(s.super_viewpoints.begin(), s.super_viewpoints.end(), v.super_viewpoint,
                                     [](const SuperViewpointRecord& x, std::uint32_t id) { return x.id < id; });
    if (it == s.super_viewpoints.end() || it->id != v.super_viewpoint)
      throw DataError(file, view_at, "the viewpoint of cluster " + std::to_string(v.cluster) + " names super viewpoint " +
                                         std::to_string(v.super_viewpoint) + ", which SVPT does not hold");
    ++held[std::size_t(it - s.super_viewpoints.begin())];
  }
  for (std::size_t i = 0; i < held.size(); ++i)
    if (held[i] != s.super_viewpoints[i].clusters)
      throw DataError(file, view_at, "super viewpoint " + std::to_string(s.super_viewpoints[i].id) + " declares " +
                                         std::to_string(s.super_viewpoints[i].clusters) + " clusters, VIEW gives it " +
                                         std::to_string(held[i]));
}

// What is wrong with a grid, or nothing (checkVoxelFaces, decodeVoxelFaces).
std::optional<std::string> voxelFacesFault(const VoxelFaces& v, bool crossings) {
  if (!(v.origin.allFinite() && v.origin.cwiseAbs().maxCoeff() <= 1e9)) return "the origin is not finite or lies beyond 1e9 m";
  if (!(v.resolution > 0 && v.resolution <= 100)) return "the voxel size is not in (0, 100] m";
  // ZPVC and VGRD: voxels of at least 1e-4 m keep the crossings' indices exact integers in f64.
  if (crossings && !(v.resolution >= 1e-4)) return "the voxel size is below 1e-4 m";
  if (!(v.margin >= 0 && v.margin <= 10)) return "the margin is not in [0, 10] m";
  return std::nullopt;
}

// A VGRD chunk, at most one a file.
VoxelFaces decodeVoxelGrid(const Chunk& ch, const std::string& file, bool seen) {
  if (seen) throw DataError(file, ch.offset, "second VGRD chunk");
  ByteReader r(ch.payload, file, ch.payload_offset);
  const VoxelFaces v = decodeVoxelFaces(r, true);
  if (r.remaining() != 0) r.fail(r.offset(), "unexpected bytes after the voxel grid");
  return v;
}
}  // namespace

Bytes encodeVoxelFaces(const VoxelFaces& v) {
  Bytes out(kVoxelFacesBytes);
  const double fields[5] = {v.origin.x(), v.origin.y(), v.origin.z(), v.resolution, v.margin};
  std::memcpy(out.data(), fields, kVoxelFacesBytes);
  return out;
}

VoxelFaces decodeVoxelFaces(ByteReader& in, bool crossings) {
  const auto at = in.offset();
  VoxelFaces v;
  for (int a = 0; a < 3; ++a) v.origin[a] = in.get<double>("voxel grid origin");
  v.resolution = in.get<double>("voxel size");
  v.margin = in.get<double>("voxel margin");
  if (const auto fault = voxelFacesFault(v, crossings)) in.fail(at, "the voxel grid: " + *fault);
  return v;
}

bool validVoxelFaces(const VoxelFaces& v, bool crossings) { return !voxelFacesFault(v, crossings); }

void checkVoxelFaces(const VoxelFaces& v, const std::string& what, bool crossings) {
  if (const auto fault = voxelFacesFault(v, crossings)) throw Error(ExitCode::software, what + ": " + *fault);
}

PolytopeFile readPolytopeFile(const Container& c, const std::string& file) {
  if (c.kind != Kind::polytope)
    throw DataError(file, c.offset + 12, std::string("expected a polytope file, found a ") + kindName(c.kind));
  PolytopeFile out;
  bool seen = false;
  for (const Chunk& ch : c.chunks) {
    if (ch.type == kPolytopeChunk) {
      if (seen) throw DataError(file, ch.offset, "a polytope file holds exactly one POLY chunk; found a second");
      out.polytope = decodePolytope(ch, file);
      seen = true;
    } else if (ch.type == kVoxelGridChunk) {
      out.voxels = decodeVoxelGrid(ch, file, out.voxels.has_value());
    } else {
      out.skipped.push_back(typeName(ch.type));
    }
  }
  if (!seen) throw DataError(file, c.offset + c.size, "polytope file has no POLY chunk");
  return out;
}

LibraryFile readLibraryFile(const Container& c, const std::string& file) {
  if (c.kind != Kind::library)
    throw DataError(file, c.offset + 12, std::string("expected a library file, found a ") + kindName(c.kind));
  LibraryFile out;
  bool header = false, versions = false;
  std::uint64_t frontier_at = 0, cluster_at = 0, view_at = 0;
  bool seen_clst = false, seen_fcid = false, seen_view = false, seen_svpt = false;
  std::vector<std::uint64_t> poly_at;
  for (const Chunk& ch : c.chunks) {
    if (ch.type == kLibraryHeaderChunk) {
      if (header) throw DataError(file, ch.offset, "second LHDR chunk");
      out.header = decodeLibraryHeader(ch, file);
      header = true;
    } else if (ch.type == kVersionVectorChunk) {
      if (versions) throw DataError(file, ch.offset, "second VVEC chunk");
      out.versions = decodeVersionVector(ch, file);
      versions = true;
    } else if (ch.type == kVoxelGridChunk) {
      out.voxels = decodeVoxelGrid(ch, file, out.voxels.has_value());
    } else if (ch.type == kPolytopeChunk) {
      if (!header) throw DataError(file, ch.offset, "POLY chunk before the LHDR chunk");
      out.polytopes.push_back(decodePolytope(ch, file));
      poly_at.push_back(ch.offset);
    } else if (ch.type == kFrontierChunk) {
      if (!header) throw DataError(file, ch.offset, "FRNT chunk before the LHDR chunk");
      if (out.has_frontiers) throw DataError(file, ch.offset, "second FRNT chunk");
      out.frontiers = decodeFrontiers(ch, file);
      out.has_frontiers = true;
      frontier_at = ch.offset;
    } else if (ch.type == kClusterChunk || ch.type == kClusterOfChunk) {
      const bool clst = ch.type == kClusterChunk;
      if (!out.has_frontiers) throw DataError(file, ch.offset, std::string(clst ? "CLST" : "FCID") + " chunk before the FRNT chunk");
      if (clst ? seen_clst : seen_fcid) throw DataError(file, ch.offset, std::string("second ") + (clst ? "CLST" : "FCID") + " chunk");
      if (clst) {
        decodeClusters(ch, file, out.sfi);
        seen_clst = true;
        cluster_at = ch.offset;
      } else {
        decodeClusterOf(ch, file, out.sfi);
        seen_fcid = true;
      }
    } else if (ch.type == kViewpointChunk || ch.type == kSuperViewpointChunk) {
      const bool view = ch.type == kViewpointChunk;
      if (!seen_clst || !seen_fcid)
        throw DataError(file, ch.offset, std::string(view ? "VIEW" : "SVPT") + " chunk before the CLST and FCID chunks");
      if (view ? seen_view : seen_svpt) throw DataError(file, ch.offset, std::string("second ") + (view ? "VIEW" : "SVPT") + " chunk");
      if (view) {
        decodeViewpoints(ch, file, out.sfi);
        seen_view = true;
        view_at = ch.offset;
      } else {
        decodeSuperViewpoints(ch, file, out.sfi);
        seen_svpt = true;
      }
    } else {
      out.skipped.push_back(typeName(ch.type));
    }
  }
  if (!header) throw DataError(file, c.offset + c.size, "library file has no LHDR chunk");
  if (seen_clst != seen_fcid) throw DataError(file, c.offset + c.size, "a library holds CLST and FCID together or neither");
  if (seen_view != seen_svpt) throw DataError(file, c.offset + c.size, "a library holds VIEW and SVPT together or neither");
  out.sfi.has_clusters = seen_clst;
  out.sfi.has_viewpoints = seen_view;
  // Integrity across chunks.
  std::vector<std::pair<std::uint64_t, std::size_t>> keys;  // (robot << 32 | sequence, polytope)
  keys.reserve(out.polytopes.size());
  for (std::size_t i = 0; i < out.polytopes.size(); ++i)
    keys.emplace_back(polytopeKey(out.polytopes[i].robot, out.polytopes[i].sequence), i);
  std::sort(keys.begin(), keys.end());
  for (std::size_t i = 1; i < keys.size(); ++i)
    if (keys[i].first == keys[i - 1].first) {
      const auto& p = out.polytopes[keys[i].second];
      throw DataError(file, poly_at[std::max(keys[i].second, keys[i - 1].second)],
                      "second polytope with robot " + std::to_string(p.robot) + " and sequence " + std::to_string(p.sequence));
    }
  for (std::size_t i = 0; i < out.polytopes.size(); ++i) {
    const auto& p = out.polytopes[i];
    const auto it = std::lower_bound(out.versions.begin(), out.versions.end(), p.robot,
                                     [](const VersionEntry& e, std::uint32_t r) { return e.robot < r; });
    if (it == out.versions.end() || it->robot != p.robot || p.sequence >= it->next_sequence)
      throw DataError(file, poly_at[i], "polytope (robot " + std::to_string(p.robot) + ", sequence " +
                                            std::to_string(p.sequence) + ") is beyond the library's version vector");
  }
  for (const auto& f : out.frontiers) {
    const std::uint64_t key = polytopeKey(f.robot, f.sequence);
    const auto it = std::lower_bound(keys.begin(), keys.end(), std::make_pair(key, std::size_t(0)));
    if (it == keys.end() || it->first != key)
      throw DataError(file, frontier_at, "a frontier names polytope (robot " + std::to_string(f.robot) + ", sequence " +
                                             std::to_string(f.sequence) + "), which the library does not hold");
  }
  checkSfi(out, file, cluster_at, view_at);
  return out;
}

LibraryFile loadLibraryFile(const std::string& path) {
  Bytes bytes;
  const Container c = loadSingleContainer(path, bytes, "library");
  return readLibraryFile(c, path == "-" ? "<stdin>" : path);
}

std::string regionText(const std::optional<Box3>& r) {
  if (!r) return "unbounded";
  // Appended piece by piece: GCC 12 warns (-Wrestrict, a false positive) on "," + std::string.
  std::string s;
  for (int a = 0; a < 6; ++a) {
    if (a) s += ',';
    s += std::to_string(a < 3 ? r->min[a] : r->max[a - 3]);
  }
  return s;
}

Bytes writePolytopeFile(const PolytopeRecord& p, const std::optional<VoxelFaces>& voxels) {
  ContainerWriter w(Kind::polytope);
  if (voxels) {
    checkVoxelFaces(*voxels, "writePolytopeFile", true);
    w.add(kVoxelGridChunk, encodeVoxelFaces(*voxels));
  }
  w.add(kPolytopeChunk, encodePolytope(p));
  return w.finish();
}

Bytes writeLibraryFile(const LibraryFile& lib) {
  ContainerWriter w(Kind::library);
  w.add(kLibraryHeaderChunk, encodeLibraryHeader(lib.header));
  w.add(kVersionVectorChunk, encodeVersionVector(lib.versions));
  if (lib.voxels) {
    checkVoxelFaces(*lib.voxels, "writeLibraryFile", true);
    w.add(kVoxelGridChunk, encodeVoxelFaces(*lib.voxels));
  }
  for (const auto& p : lib.polytopes) w.add(kPolytopeChunk, encodePolytope(p));
  if (lib.has_frontiers) w.add(kFrontierChunk, encodeFrontiers(lib.frontiers));
  if (lib.has_frontiers && lib.sfi.has_clusters) {
    w.add(kClusterChunk, encodeClusters(lib.sfi));
    w.add(kClusterOfChunk, encodeClusterOf(lib.sfi));
    if (lib.sfi.has_viewpoints) {
      w.add(kViewpointChunk, encodeViewpoints(lib.sfi));
      w.add(kSuperViewpointChunk, encodeSuperViewpoints(lib.sfi));
    }
  }
  return w.finish();
}

}  // namespace mmm::formats
