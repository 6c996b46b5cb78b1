#include "formats/records.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.hpp"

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

double maxRayLength(const PolytopeRecord& rec, const Vec3& d) {
  const double horizontal = std::hypot(d.x(), d.y());
  double len = horizontal > 0 ? double(rec.pattern.range) / horizontal : std::numeric_limits<double>::infinity();
  if (d.z() > 0) len = std::min(len, (double(rec.pattern.z_max) - rec.origin.z()) / d.z());
  if (d.z() < 0) len = std::min(len, (double(rec.pattern.z_min) - rec.origin.z()) / d.z());
  return std::max(len, 0.0);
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
    const double len = std::sqrt(double(f.normal[0]) * f.normal[0] + double(f.normal[1]) * f.normal[1] +
                                 double(f.normal[2]) * f.normal[2]);
    if (std::abs(len - 1.0) > 1e-3) r.fail(normal_at, "frontier normal is not a unit vector");
    f.area = checkedRange<float>(r, "frontier area", 0.f, 1e8f);
    if (i > 0 && !(v[i - 1] < f)) r.fail(at, "frontier records are not in canonical order (robot, sequence, facet) or repeat");
  }
  expectEnd(r, "frontier records");
  return v;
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
  std::uint64_t frontier_at = 0;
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
    } else {
      out.skipped.push_back(typeName(ch.type));
    }
  }
  if (!header) throw DataError(file, c.offset + c.size, "library file has no LHDR chunk");
  // Integrity across chunks.
  std::vector<std::pair<std::uint64_t, std::size_t>> keys;  // (robot << 32 | sequence, polytope)
  keys.reserve(out.polytopes.size());
  for (std::size_t i = 0; i < out.polytopes.size(); ++i)
    keys.emplace_back(std::uint64_t(out.polytopes[i].robot) << 32 | out.polytopes[i].sequence, i);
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
    const std::uint64_t key = std::uint64_t(f.robot) << 32 | f.sequence;
    const auto it = std::lower_bound(keys.begin(), keys.end(), std::make_pair(key, std::size_t(0)));
    if (it == keys.end() || it->first != key)
      throw DataError(file, frontier_at, "a frontier names polytope (robot " + std::to_string(f.robot) + ", sequence " +
                                             std::to_string(f.sequence) + "), which the library does not hold");
  }
  return out;
}

Bytes writePolytopeFile(const PolytopeRecord& p) {
  ContainerWriter w(Kind::polytope);
  w.add(kPolytopeChunk, encodePolytope(p));
  return w.finish();
}

Bytes writeLibraryFile(const LibraryFile& lib) {
  ContainerWriter w(Kind::library);
  w.add(kLibraryHeaderChunk, encodeLibraryHeader(lib.header));
  w.add(kVersionVectorChunk, encodeVersionVector(lib.versions));
  for (const auto& p : lib.polytopes) w.add(kPolytopeChunk, encodePolytope(p));
  if (lib.has_frontiers) w.add(kFrontierChunk, encodeFrontiers(lib.frontiers));
  return w.finish();
}

}  // namespace mmm::formats
