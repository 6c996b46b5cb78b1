#include "frontier/mesh_table.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace mmm::frontier {

namespace {

// Margin, in cube-face coordinates (u, v in [-1, 1]), by which every facet's footprint is grown:
// far above the rounding of the projection and of insideTetrahedron's cone tests.
constexpr double kEps = 1e-9;

struct Face {
  int m;      // major axis
  double s;   // its sign, +1 or -1
  int a1, a2; // the axes of u and v
};

// The face of direction d: its largest |component| (the first on ties), then the sign.
inline int faceOf(const Vec3& d) {
  const double x = std::abs(d.x()), y = std::abs(d.y()), z = std::abs(d.z());
  const int m = (x >= y && x >= z) ? 0 : (y >= z ? 1 : 2);
  return 2 * m + (d[m] >= 0 ? 0 : 1);
}
inline Face faceInfo(int f) { return Face{f / 2, (f % 2) ? -1.0 : 1.0, (f / 2 + 1) % 3, (f / 2 + 2) % 3}; }

using Uv = std::array<double, 2>;
// A convex polygon, either orientation, in place (a std::vector's push_backs were a tenth of the
// build). A square or triangle goes through at most five clips (three cone planes, then a strip's
// two lines); a clip keeps each corner at most once and adds at most one crossing per edge, so even
// a numerically non-convex polygon at most doubles: 4 x 2^5 = 128 corners can never be exceeded
// (a convex one has at most 9).
struct Polygon {
  std::array<Uv, 128> v;
  std::size_t n = 0;
  Polygon() = default;
  Polygon(std::initializer_list<Uv> l) : n(l.size()) { std::copy(l.begin(), l.end(), v.begin()); }
  void clear() { n = 0; }
  bool empty() const { return n == 0; }
  std::size_t size() const { return n; }
  void push_back(const Uv& q) {
    if (n < v.size()) v[n++] = q;
  }
  const Uv& operator[](std::size_t i) const { return v[i]; }
  const Uv& back() const { return v[n - 1]; }
  const Uv* begin() const { return v.data(); }
  const Uv* end() const { return v.data() + n; }
};

// Sutherland-Hodgman against the half-plane al + be u + ga v >= 0.
void clip(const Polygon& in, double al, double be, double ga, Polygon& out) {
  out.clear();
  const std::size_t n = in.size();
  for (std::size_t i = 0; i < n; ++i) {
    const Uv& p = in[i];
    const Uv& q = in[(i + 1) % n];
    const double fp = al + be * p[0] + ga * p[1], fq = al + be * q[0] + ga * q[1];
    if (fp >= 0) out.push_back(p);
    if ((fp >= 0) != (fq >= 0)) {
      const double t = fp / (fp - fq);
      out.push_back({p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])});
    }
  }
}

// A facet is well shaped when, seen from the origin, no edge spans less than 1e-5 rad (the squared
// sine: |a x b|^2 >= 1e-10 |a|^2 |b|^2) and no corner of its spherical triangle is sharper than
// 1e-4 rad (at b: sin = |b| det / (|a x b| |b x c|), det = a . (b x c)). Then each cone plane's
// computed sign is right for every direction more than about 2e-10 rad from the plane (the
// rounding of a x b, relative to |a||b|, over its sine), and that error reaches at most 2e-6 rad
// along a plane past a corner: a direction kDecisive = 4e-6 rad inside one cone is, in floating
// point too, outside every other facet's cone. The cones of a star-convex mesh's facets with volume
// tile the directions without overlapping (the radial projection of a closed surface around the
// origin), so at such a direction that facet's plane alone decides.
bool wellShaped(const Vec3& a, const Vec3& b, const Vec3& c, double det) {
  const double a2 = a.squaredNorm(), b2 = b.squaredNorm(), c2 = c.squaredNorm();
  const double ab = a.cross(b).squaredNorm(), bc = b.cross(c).squaredNorm(), ca = c.cross(a).squaredNorm();
  constexpr double kEdge = 1e-10, kCorner = 1e-8;  // squared sines
  const double det2 = det * det;
  return ab >= kEdge * a2 * b2 && bc >= kEdge * b2 * c2 && ca >= kEdge * c2 * a2 && a2 * det2 >= kCorner * ca * ab &&
         b2 * det2 >= kCorner * ab * bc && c2 * det2 >= kCorner * bc * ca;
}
constexpr double kDecisive2 = 1.6e-11;  // (4e-6 rad)^2

}  // namespace

bool insideByBruteForce(const freespace::StarConvexPolytope& p, const Vec3& x) {
  const Vec3 d = x - p.origin;
  for (const auto& f : p.facets) {
    const Vec3 a = p.vertices[f[0]] - p.origin, b = p.vertices[f[1]] - p.origin, c = p.vertices[f[2]] - p.origin;
    if (hasVolume(a, b, c) && insideTetrahedron(a, b, c, d)) return true;
  }
  return false;
}

std::uint32_t MeshTable::cellOf(const Vec3& d) const {
  const CellPosition q = position(d);
  return std::uint32_t((q.face * res_ + q.row) * res_ + q.col);
}

MeshTable::CellPosition MeshTable::position(const Vec3& d) const {
  const int f = faceOf(d);
  const Face F = faceInfo(f);
  const double inv = 1.0 / std::abs(d[F.m]);
  const double u = d[F.a1] * inv, v = d[F.a2] * inv;  // |u|, |v| <= 1 exactly
  const double tu = inCells(u), tv = inCells(v);
  const int col = std::min(res_ - 1, int(tu)), row = std::min(res_ - 1, int(tv));
  return CellPosition{f, row, col, subCellOf(subCells(tu), col), subCellOf(subCells(tv), row)};
}

namespace {
// A build's working memory, kept from one build to the next on the same thread: a few hundred KB a
// polytope, which freed and allocated again each time cost a fifth of a build in page faults.
struct BuildScratch {
  // Per facet: the distance from the origin to its plane (everything in its cone nearer than that is
  // inside) and to its farthest vertex (nothing in its cone is farther).
  struct FacetBounds {
    Vec3 unit_normal;
    double plane_distance, farthest;
    bool well_shaped;
  };
  // An entry in facet order, with its cell (MeshTable::Entry's fields: box u0, u1, v0, v1).
  struct Pending {
    std::uint32_t cell, facet;
    std::array<std::uint8_t, 4> box;
  };
  std::vector<std::uint32_t> valid;  // facets with volume
  std::vector<FacetBounds> bounds;
  std::vector<Pending> pairs;
  std::vector<std::uint32_t> fill;
};
BuildScratch& buildScratch() {
  static thread_local BuildScratch scratch;
  return scratch;
}

// A cell's directions lie in a spherical cap: its centre k and angular radius rho (to its farthest
// corner). They depend on the resolution alone, so they are kept for the last few resolutions used
// on this thread (a library's polytopes have a handful between them): each build used to normalise
// every centre and corner again. 40 bytes a cell: 87 KB at resolution 19 (4,200 facets); at most
// 16 MB a slot, at resolution 256.
struct CellCap {
  Vec3 k;
  double cos_rho, sin_rho;
};
const std::vector<CellCap>& cellCaps(int res) {
  struct Kept {
    int res = 0;
    std::vector<CellCap> caps;
  };
  static thread_local std::array<Kept, 4> kept;
  static thread_local std::size_t next = 0;
  for (const Kept& k : kept)
    if (k.res == res) return k.caps;
  Kept& out = kept[next];
  next = (next + 1) % kept.size();
  out.res = res;
  out.caps.resize(std::size_t(6) * res * res);
  const double h = 2.0 / res;
  std::vector<Vec3> corner(std::size_t(res + 1) * (res + 1));  // one face's, shared by neighbouring cells
  for (int f = 0; f < 6; ++f) {
    const Face F = faceInfo(f);
    auto dir = [&](double u, double v) {
      Vec3 q;
      q[F.m] = F.s;
      q[F.a1] = u;
      q[F.a2] = v;
      return q.normalized();
    };
    for (int r = 0; r <= res; ++r)
      for (int col = 0; col <= res; ++col) corner[std::size_t(r * (res + 1) + col)] = dir(-1 + col * h, -1 + r * h);
    for (int r = 0; r < res; ++r)
      for (int col = 0; col < res; ++col) {
        CellCap& cap = out.caps[std::size_t((f * res + r) * res + col)];
        cap.k = dir(-1 + col * h + h / 2, -1 + r * h + h / 2);
        double cos_rho = 1;
        const std::size_t c00 = std::size_t(r * (res + 1) + col), c10 = c00 + std::size_t(res + 1);
        for (const std::size_t q : {c00, c00 + 1, c10, c10 + 1}) cos_rho = std::min(cos_rho, cap.k.dot(corner[q]));
        cap.cos_rho = cos_rho;
        cap.sin_rho = std::sqrt(std::max(0.0, 1 - cos_rho * cos_rho));
      }
  }
  return out.caps;
}
}  // namespace

MeshTable::MeshTable(const freespace::StarConvexPolytope& p, int resolution) : origin_(p.origin), p_(&p) {
  measureFacets(p);
  res_ = resolution > 0 ? resolution : std::clamp(int(std::ceil(std::sqrt(double(buildScratch().valid.size()) / 12.0))), 1, 256);
  listEntries(p);
  setRadii();
}

MeshTable::MeshTable(const freespace::StarConvexPolytope& p, const MeshTable& same_cones) : origin_(p.origin), p_(&p) {
  const freespace::StarConvexPolytope& q = *same_cones.p_;
  bool same = p.origin == q.origin && p.facets == q.facets && p.vertices.size() == q.vertices.size();
  // Each vertex on its old direction, to 1e-12 rad (far inside the footprints' margin kEps). A
  // vertex at the origin has none; the facets through it have no volume, which the check below sees.
  for (std::size_t i = 0; same && i < p.vertices.size(); ++i) {
    const Vec3 a = p.vertices[i] - p.origin, b = q.vertices[i] - q.origin;
    const double a2 = a.squaredNorm(), b2 = b.squaredNorm();
    if (a2 > 0 && b2 > 0) same = a.dot(b) > 0 && a.cross(b).squaredNorm() <= 1e-24 * a2 * b2;
  }
  if (same) measureFacets(p);
  // The entries list the facets with volume; where one differs in sign (a vertex moved off the
  // origin, or rounding at a flat facet), p's cones are not q's. When every facet of both has
  // volume (covers_all_), the two lists are the same without asking.
  if (same && !(covers_all_ && same_cones.covers_all_)) {
    const auto& valid = buildScratch().valid;
    std::size_t k = 0;
    for (std::uint32_t i = 0; same && i < q.facets.size(); ++i) {
      const auto& f = q.facets[i];
      const Vec3 a = q.vertices[f[0]] - q.origin, b = q.vertices[f[1]] - q.origin, c = q.vertices[f[2]] - q.origin;
      const bool listed = k < valid.size() && valid[k] == i;
      same = hasVolume(a, b, c) == listed;
      k += listed;
    }
  }
  if (!same) {
    *this = MeshTable(p, same_cones.res_);
    return;
  }
  res_ = same_cones.res_;
  cells_ = same_cones.cells_;
  entries_ = same_cones.entries_;
  setRadii();
}

void MeshTable::measureFacets(const freespace::StarConvexPolytope& p) {
  const Vec3& o = p.origin;
  auto& scratch = buildScratch();
  auto& valid = scratch.valid;
  valid.clear();
  auto& bounds = scratch.bounds;
  bounds.resize(p.facets.size());  // written for the facets with volume, the only ones listed
  covers_all_ = true;
  for (std::uint32_t i = 0; i < p.facets.size(); ++i) {
    const auto& f = p.facets[i];
    const Vec3 a = p.vertices[f[0]] - o, b = p.vertices[f[1]] - o, c = p.vertices[f[2]] - o;
    const double det = a.dot(b.cross(c));
    if (!(det > 0)) {  // hasVolume
      covers_all_ = false;  // a facet at the origin, or a degenerate one: some directions meet no cone
      continue;
    }
    valid.push_back(i);
    if (!origin_inside_ && insideTetrahedron(a, b, c, Vec3::Zero())) origin_inside_ = true;
    auto& fb = bounds[i];
    fb.unit_normal = (b - a).cross(c - a).normalized();
    fb.plane_distance = a.dot(fb.unit_normal);
    fb.farthest = std::sqrt(std::max({a.squaredNorm(), b.squaredNorm(), c.squaredNorm()}));
    fb.well_shaped = wellShaped(a, b, c, det);
  }
  reach2_ = (p.max_radius + 1e-6) * (p.max_radius + 1e-6);
}

void MeshTable::listEntries(const freespace::StarConvexPolytope& p) {
  const Vec3& o = p.origin;
  auto& scratch = buildScratch();
  const double h = 2.0 / res_;
  // int() truncates toward zero where floor would go down, but only in (-1, 0), which clamps to 0
  // either way; std::floor is a library call without SSE4.1 (6% of the build).
  auto cellIndex = [&](double t) { return std::clamp(int(inCells(t)), 0, res_ - 1); };

  // Entries in facet order, each with its cell. A facet whose cone lies within one face's pyramid
  // gives each entry its footprint's bounding box (grown by kEps) relative to the cell, from `box`:
  // u0, u1, v0, v1 in sub-cells along the face (subCells); a facet across faces, or box null, the whole cell.
  auto& pairs = scratch.pairs;
  pairs.clear();
  std::uint32_t facet = 0;  // the facet being rasterised
  auto push = [&](int f, int r, int c, const std::array<int, 4>* box) {
    BuildScratch::Pending e{std::uint32_t((f * res_ + r) * res_ + c), facet, {0, 255, 0, 255}};
    if (box) {
      const auto& b = *box;
      e.box = {subCellOf(b[0], c), subCellOf(b[1], c), subCellOf(b[2], r), subCellOf(b[3], r)};
    }
    pairs.push_back(e);
  };
  Polygon poly, cut, tmp, strip;
  // Every cell of face f that the convex polygon (grown by kEps) touches.
  auto rasterise = [&](int f, const Polygon& pg, const std::array<int, 4>* box) {
    double vmin = 2, vmax = -2;
    for (const Uv& q : pg) vmin = std::min(vmin, q[1]), vmax = std::max(vmax, q[1]);
    const int r0 = cellIndex(vmin - kEps), r1 = cellIndex(vmax + kEps);
    for (int r = r0; r <= r1; ++r) {
      const double lo = -1 + r * h - kEps, hi = -1 + (r + 1) * h + kEps;
      clip(pg, -lo, 0, 1, tmp);   // v >= lo
      clip(tmp, hi, 0, -1, strip);  // v <= hi
      if (strip.empty()) continue;
      double umin = 2, umax = -2;
      for (const Uv& q : strip) umin = std::min(umin, q[0]), umax = std::max(umax, q[0]);
      const int c0 = cellIndex(umin - kEps), c1 = cellIndex(umax + kEps);
      for (int c = c0; c <= c1; ++c) push(f, r, c, box);
    }
  };

  for (const std::uint32_t i : scratch.valid) {
    const auto& fc = p.facets[i];
    const std::array<Vec3, 3> v{p.vertices[fc[0]] - o, p.vertices[fc[1]] - o, p.vertices[fc[2]] - o};
    facet = i;
    const int f0 = faceOf(v[0]);
    bool one_face = faceOf(v[1]) == f0 && faceOf(v[2]) == f0;
    if (one_face) {
      // The cone lies in the (convex) pyramid of one face: its footprint is the projected triangle.
      const Face F = faceInfo(f0);
      poly.clear();
      for (const Vec3& q : v) {
        const double inv = 1.0 / std::abs(q[F.m]);
        poly.push_back({q[F.a1] * inv, q[F.a2] * inv});
        // Near a face border the query might pick the neighbouring face: treat as a crossing.
        if (std::abs(poly.back()[0]) > 1 - 1e-6 || std::abs(poly.back()[1]) > 1 - 1e-6) one_face = false;
      }
      if (one_face) {
        // Small footprints (most facets): every cell of the bounding box, a superset, no clipping.
        double u0 = 2, u1 = -2, v0 = 2, v1 = -2;
        for (const Uv& q : poly) u0 = std::min(u0, q[0]), u1 = std::max(u1, q[0]), v0 = std::min(v0, q[1]), v1 = std::max(v1, q[1]);
        auto sub = [&](double t) { return subCells(inCells(t)); };  // as position() computes it
        const std::array<int, 4> box{sub(u0 - kEps), sub(u1 + kEps), sub(v0 - kEps), sub(v1 + kEps)};
        const int c0 = cellIndex(u0 - kEps), c1 = cellIndex(u1 + kEps), r0 = cellIndex(v0 - kEps), r1 = cellIndex(v1 + kEps);
        if ((c1 - c0 + 1) * (r1 - r0 + 1) <= 4) {
          for (int r = r0; r <= r1; ++r)
            for (int c = c0; c <= c1; ++c) push(f0, r, c, &box);
        } else {
          rasterise(f0, poly, &box);
        }
      }
    }
    if (!one_face) {
      // The cone crosses faces: on each face, the square cut by the cone's three planes.
      std::array<Vec3, 3> n{v[0].cross(v[1]), v[1].cross(v[2]), v[2].cross(v[0])};
      for (Vec3& q : n) q.normalize();
      const std::array<double, 3> norm{v[0].norm(), v[1].norm(), v[2].norm()};
      for (int f = 0; f < 6; ++f) {
        const Face F = faceInfo(f);
        // A face's pyramid needs s * x_m > 0; the cone has such a direction only if a vertex has.
        if (!(F.s * v[0][F.m] > 0 || F.s * v[1][F.m] > 0 || F.s * v[2][F.m] > 0)) continue;
        // The pyramid is also s x_m >= |x_a1| and >= |x_a2|: when all three vertices break one of
        // these four half-spaces by more than 1e-8 of their length (far above the cone tests'
        // rounding), so does every direction of the cone, and the face is passed over unclipped.
        auto breaks = [&](int axis, double sign) {
          for (std::size_t k = 0; k < 3; ++k)
            if (F.s * v[k][F.m] - sign * v[k][axis] >= -1e-8 * norm[k]) return false;
          return true;
        };
        if (breaks(F.a1, 1) || breaks(F.a1, -1) || breaks(F.a2, 1) || breaks(F.a2, -1)) continue;
        poly.clear();  // (assigning a Polygon would copy all 128 corners)
        for (const Uv& q : {Uv{-1, -1}, Uv{1, -1}, Uv{1, 1}, Uv{-1, 1}}) poly.push_back(q);
        Polygon *in = &poly, *out = &cut;
        for (const Vec3& q : n) {
          clip(*in, q[F.m] * F.s + kEps, q[F.a1], q[F.a2], *out);
          std::swap(in, out);
          if (in->empty()) break;
        }
        if (!in->empty()) rasterise(f, *in, nullptr);
      }
    }
  }

  // Counting sort into CSR (facets stay in ascending order within a cell).
  const std::size_t cells = std::size_t(6) * res_ * res_;
  auto& fill = scratch.fill;
  fill.assign(cells + 1, 0);
  for (const auto& e : pairs) ++fill[e.cell + 1];
  for (std::size_t c = 0; c < cells; ++c) fill[c + 1] += fill[c];
  cells_.assign(cells, Cell{});
  for (std::size_t c = 0; c < cells; ++c) cells_[c].begin = fill[c], cells_[c].count = fill[c + 1] - fill[c];
  entries_.resize(pairs.size());
  for (const auto& e : pairs) entries_[fill[e.cell]++] = Entry{e.facet, e.box[0], e.box[1], e.box[2], e.box[3]};
}

void MeshTable::setRadii() {
  auto& scratch = buildScratch();
  const auto& bounds = scratch.bounds;

  // Per cell, squared radii that decide most queries without a tetrahedron. A cell's directions lie
  // in a spherical cap (centre k, angular radius rho); for a facet with unit normal n at plane
  // distance h, every direction u of the cap has u.n between cos(theta + rho) and cos(theta - rho),
  // theta the angle from k to n. So along u the facet's plane is at least h / max(u.n) away
  // (nothing nearer in its cone is outside: everything nearer is inside, when the cones cover every
  // direction) and at most h / min(u.n) (nothing farther is inside). max(u.n) is taken as at least
  // 0.01 (a smaller, safer radius) so that "nearer" is nearer by a margin; 1 micrometre of slack,
  // then rounded outward to float.
  const auto& caps = cellCaps(res_);
  for (std::size_t c = 0; c < cells_.size(); ++c) {
    Cell& cell = cells_[c];
    if (cell.count == 0) continue;  // no facet: nothing inside
    const Vec3& k = caps[c].k;
    const double cos_rho = caps[c].cos_rho, sin_rho = caps[c].sin_rho;
    double near = std::numeric_limits<double>::infinity(), far = 0;
    bool decisive = true;
    for (std::uint32_t e = cell.begin; e < cell.begin + cell.count; ++e) {
      const auto& fb = bounds[entries_[e].facet];
      decisive = decisive && fb.well_shaped;
      const double ct = std::clamp(k.dot(fb.unit_normal), -1.0, 1.0), st = std::sqrt(std::max(0.0, 1 - ct * ct));
      // cos(theta - rho) and cos(theta + rho), clamped where theta - rho < 0 or theta + rho > pi.
      const double max_dot = ct >= cos_rho ? 1.0 : ct * cos_rho + st * sin_rho;
      const double min_dot = ct <= -cos_rho ? -1.0 : ct * cos_rho - st * sin_rho;
      // (A plane the cell's directions never meet, max_dot <= 0, bounds nothing; one that passes
      // within a micrometre of the origin bounds everything.)
      if (fb.plane_distance < 1e-6) near = 0;
      else if (max_dot > 0) near = std::min(near, fb.plane_distance / std::max(max_dot, 0.01));
      far = std::max(far, min_dot > 0.01 ? std::min(fb.farthest, fb.plane_distance / min_dot) : fb.farthest);
    }
    near = std::max(0.0, near - 1e-6);
    far += 1e-6;
    if (!std::isfinite(near)) near = far;  // no facet bounds it: the far radius still does
    float n2 = float(near * near), f2 = float(far * far);
    if (double(n2) > near * near) n2 = std::nextafter(n2, 0.f);
    if (double(f2) < far * far) f2 = std::nextafter(f2, std::numeric_limits<float>::infinity());
    cell.near2 = covers_all_ ? std::min(n2, f2) : 0.f;
    cell.far2 = f2;
    cell.decisive = decisive;
  }
  cells_data_ = cells_.data();
  entries_data_ = entries_.data();
}

bool MeshTable::contains(const Vec3& x) const {
  const Vec3 d = x - origin_;
  const double r2 = d.squaredNorm();
  if (r2 > reach2_) return false;
  if (r2 == 0) return origin_inside_;
  const CellPosition q = position(d);
  const Cell& cell = cells_data_[(q.face * res_ + q.row) * res_ + q.col];
  if (r2 > double(cell.far2)) return false;
  if (r2 < double(cell.near2)) return true;
  const freespace::StarConvexPolytope& p = *p_;
  const Vec3& o = origin_;
  const Entry* const end = entries_data_ + cell.begin + cell.count;
  for (const Entry* en = entries_data_ + cell.begin; en != end; ++en) {
    // Outside the footprint's box: outside its cone, without reading the facet.
    if (q.su < en->u0 || q.su > en->u1 || q.sv < en->v0 || q.sv > en->v1) continue;
    const auto& f = p.facets[en->facet];
    const Vec3 a = p.vertices[f[0]] - o, b = p.vertices[f[1]] - o, cc = p.vertices[f[2]] - o;
    // insideTetrahedron, term for term (the same rounding), keeping the cone planes.
    const Vec3 nab = a.cross(b), nbc = b.cross(cc), nca = cc.cross(a);
    const double e0 = d.dot(nab), e1 = d.dot(nbc), e2 = d.dot(nca);
    if (e0 < 0 || e1 < 0 || e2 < 0) continue;
    if (belowFacetPlane(a, b, cc, d)) return true;
    // d's cone, and d well inside it: no other facet can hold d (wellShaped). Half the tests of an
    // outside point, where all of a crowded cell's facets were tested.
    if (cell.decisive && e0 * e0 > kDecisive2 * r2 * nab.squaredNorm() && e1 * e1 > kDecisive2 * r2 * nbc.squaredNorm() &&
        e2 * e2 > kDecisive2 * r2 * nca.squaredNorm())
      return false;
  }
  return false;
}

}  // namespace mmm::frontier
