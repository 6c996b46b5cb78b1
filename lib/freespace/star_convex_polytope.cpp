#include "freespace/star_convex_polytope.hpp"

#include <algorithm>
#include <cmath>

#include "core/error.hpp"
#include "freespace/convex_hull.hpp"

namespace mmm::freespace {

double flipRadius(const formats::PolytopeRecord& rec) {
  double longest = double(rec.quantum);
  for (const auto r : rec.range) longest = std::max(longest, double(r) * rec.quantum);
  // r = 100 x the longest ray: a small radius lets short steep rays hide long horizontal ones
  // (BENCHMARKS.md, "Flip radius").
  return 100.0 * longest;
}

Vec3 flipRay(const formats::PolytopeRecord& rec, const Vec3& offset, std::size_t i, double radius) {
  // Sphere flip about the origin with a radius larger than every ray: P' = d (2r - |P|). Computed
  // from the direction, so a ray of range 0 still has its place. A deterministic jitter of at most
  // 0.1 mm (a hundredth of the range quantum) per ray breaks the exact cocircularities of a regular
  // grid of equal ranges, which make exact hull predicates fall back to slow arithmetic: 3-4x faster
  // (BENCHMARKS.md), and the same mesh for every reader, since it depends on the ray index alone.
  const double jitter = 1e-4 * double((std::uint64_t(i) * 2654435761u) % 1000) / 1000.0;
  return offset.normalized() * (2 * radius - double(rec.range[i]) * rec.quantum - jitter);
}

std::vector<Vec3> flippedPoints(const formats::PolytopeRecord& rec, const std::vector<Vec3>& offsets) {
  const std::size_t n = offsets.size();
  const double r = flipRadius(rec);
  std::vector<Vec3> flipped(n + 1);
  for (std::size_t i = 0; i < n; ++i) flipped[i] = flipRay(rec, offsets[i], i, r);
  flipped[n] = Vec3::Zero();
  return flipped;
}

std::vector<Vec3> flippedPoints(const formats::PolytopeRecord& rec, const std::string& file) {
  return flippedPoints(rec, formats::sampleOffsets(rec, file));
}

StarConvexPolytope polytopeFromHull(const formats::PolytopeRecord& rec, const std::vector<Vec3>& offsets,
                                    std::vector<std::array<std::uint32_t, 3>> facets, const std::string& file) {
  return polytopeFromCanonicalFacets(rec, offsets, canonicalFacets(std::move(facets), offsets.size() + 1), file);
}

StarConvexPolytope polytopeFromCanonicalFacets(const formats::PolytopeRecord& rec, const std::vector<Vec3>& offsets,
                                               std::vector<std::array<std::uint32_t, 3>> facets, const std::string& file) {
  StarConvexPolytope P;
  P.record = rec;
  P.origin = rec.origin;
  const std::size_t n = offsets.size();
  P.vertices.resize(n + 1);
  P.obstacle.assign(n + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const double d = double(rec.range[i]) * rec.quantum;
    P.vertices[i] = rec.origin + offsets[i].normalized() * d;
    P.obstacle[i] = rec.obstacle[i];
    P.max_radius = std::max(P.max_radius, d);
  }
  P.vertices[n] = rec.origin;
  if (facets.size() < 4) throw DataError(file, "degenerate polytope: its rays span no volume (all in one plane?)");
  P.facets = std::move(facets);
  // Coplanar rays give a flat, two-sided "hull": no volume to speak of.
  const double scale = std::max(P.max_radius, double(rec.quantum));
  if (!(P.volume() > 1e-9 * scale * scale * scale)) throw DataError(file, "degenerate polytope: its rays span no volume (all in one plane?)");
  return P;
}

std::vector<std::array<std::uint32_t, 3>> canonicalFacets(std::vector<std::array<std::uint32_t, 3>> facets, std::size_t vertices) {
  for (auto& f : facets) std::rotate(f.begin(), std::min_element(f.begin(), f.end()), f.end());
  // Sorted by first index with a counting pass, then each first index's few facets by the other
  // two: the order std::sort gives, in a third of its time (castPolytope sorts once a round).
  std::vector<std::uint32_t> start(vertices + 1, 0);
  for (const auto& f : facets) ++start[f[0] + 1];
  for (std::size_t i = 1; i < start.size(); ++i) start[i] += start[i - 1];
  std::vector<std::array<std::uint32_t, 3>> sorted(facets.size());
  for (const auto& f : facets) sorted[start[f[0]]++] = f;
  // Most vertices start two or three facets: insertion sort for those, not a std::sort call each
  // (std::sort for the rare long run, such as a fan's apex in a crafted record).
  for (std::size_t i = 0, begin = 0; i < vertices; begin = start[i++]) {
    if (start[i] - begin > 16) {
      std::sort(sorted.begin() + std::ptrdiff_t(begin), sorted.begin() + std::ptrdiff_t(start[i]));
      continue;
    }
    for (std::size_t j = begin + 1; j < start[i]; ++j)
      for (std::size_t k = j; k > begin && sorted[k] < sorted[k - 1]; --k) std::swap(sorted[k], sorted[k - 1]);
  }
  return sorted;
}

StarConvexPolytope seenPolytope(const StarConvexPolytope& p, double margin) {
  StarConvexPolytope s = p;
  const auto& rec = p.record;
  const auto offsets = formats::sampleOffsets(rec);
  for (std::size_t i = 0; i < offsets.size(); ++i) {
    if (!rec.obstacle[i]) continue;
    // Along the ray's own direction (a ray cut to zero length has no other).
    const double d = double(rec.range[i]) * rec.quantum + margin;
    s.vertices[i] = rec.origin + offsets[i].normalized() * d;
    s.max_radius = std::max(s.max_radius, d);
  }
  return s;
}

StarConvexPolytope buildPolytope(const formats::PolytopeRecord& rec, const std::string& file) {
  const auto offsets = formats::sampleOffsets(rec, file);
  return polytopeFromHull(rec, offsets, convexHullFacets(flippedPoints(rec, offsets)), file);
}

std::vector<std::uint32_t> StarConvexPolytope::usedVertices() const {
  std::vector<std::uint8_t> used(vertices.size(), 0);
  for (const auto& f : facets)
    for (auto v : f) used[v] = 1;
  std::vector<std::uint32_t> out;
  for (std::uint32_t i = 0; i < used.size(); ++i)
    if (used[i]) out.push_back(i);
  return out;
}

double StarConvexPolytope::volume() const {
  double v = 0;
  for (const auto& f : facets) {
    const Vec3 a = vertices[f[0]] - origin, b = vertices[f[1]] - origin, c = vertices[f[2]] - origin;
    v += a.dot(b.cross(c));
  }
  return v / 6.0;
}

bool StarConvexPolytope::contains(const Vec3& p, double eps) const {
  const Vec3 x = p - origin;
  for (const auto& f : facets) {
    if (touchesOrigin(f)) continue;
    const Vec3 a = vertices[f[0]] - origin, b = vertices[f[1]] - origin, c = vertices[f[2]] - origin;
    const double det = a.dot(b.cross(c));
    if (!(det > 0)) continue;
    // Barycentric coordinates of x in the cone (a, b, c): x = al a + be b + ga c.
    const double al = x.dot(b.cross(c)) / det, be = a.dot(x.cross(c)) / det, ga = a.dot(b.cross(x)) / det;
    if (al >= -eps && be >= -eps && ga >= -eps && al + be + ga <= 1 + eps) return true;
  }
  return false;
}

std::vector<Vec3> StarConvexPolytope::sampleInside(std::mt19937_64& rng, std::size_t n) const {
  std::vector<double> cumulative;
  std::vector<std::size_t> which;
  double total = 0;
  for (std::size_t i = 0; i < facets.size(); ++i) {
    const auto& f = facets[i];
    const double v = (vertices[f[0]] - origin).dot((vertices[f[1]] - origin).cross(vertices[f[2]] - origin));
    if (v <= 0) continue;
    total += v;
    cumulative.push_back(total);
    which.push_back(i);
  }
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<Vec3> out;
  out.reserve(n);
  for (std::size_t k = 0; k < n; ++k) {
    const auto it = std::lower_bound(cumulative.begin(), cumulative.end(), u(rng) * total);
    const auto& f = facets[which[std::min<std::size_t>(it - cumulative.begin(), which.size() - 1)]];
    // Uniform in a tetrahedron: fold a point of the unit cube into the simplex (Rocchini-Cignoni).
    double s = u(rng), t = u(rng), w = u(rng);
    if (s + t > 1) { s = 1 - s; t = 1 - t; }
    if (t + w > 1) { const double tmp = w; w = 1 - s - t; t = 1 - tmp; }
    else if (s + t + w > 1) { const double tmp = w; w = s + t + w - 1; s = 1 - t - tmp; }
    out.push_back(origin + s * (vertices[f[0]] - origin) + t * (vertices[f[1]] - origin) + w * (vertices[f[2]] - origin));
  }
  return out;
}

}  // namespace mmm::freespace
