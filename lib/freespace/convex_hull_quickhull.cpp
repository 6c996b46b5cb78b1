// Our convex hull, the one buildPolytope uses: quickhull over flat arrays, with CGAL's filtered exact
// orientation predicate deciding every "is this point outside that facet" (so the combinatorics are
// consistent however thin the facets) and doubles only choosing which point goes next.
//
// Why not CGAL's convex_hull_3, which it replaces: the flipped points of a polytope lie in a thin
// shell, so nearly every point is a hull vertex and the hull's bookkeeping is the whole cost; flat
// arrays and a cached-minor filter are 4-5x faster on them (BENCHMARKS.md, "Hull backends"). CGAL's
// hull stays as the reference the tests compare against.
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "freespace/convex_hull.hpp"

namespace mmm::freespace {
namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();

struct Face {
  std::uint32_t v[3];   // counter-clockwise seen from outside
  std::uint32_t nb[3];  // nb[i]: the face across the edge v[i] -> v[i+1]
  std::uint32_t outside = kNone;  // head of the list of points outside this face (linked by next_)
  std::uint32_t farthest = kNone;
  double far_distance = 0;
  Vec3 normal;     // (b - a) x (c - a), not normalised
  Vec3 permanent;  // its terms' absolute values, summed per component: the error bound's scale
  bool alive = true;
};

class Quickhull {
 public:
  explicit Quickhull(const std::vector<Vec3>& points) : x_(points) {
    p_.reserve(points.size());
    for (const auto& q : points) p_.emplace_back(q.x(), q.y(), q.z());
    next_.assign(points.size(), kNone);
    start_at_.assign(points.size(), kNone);
    faces_.reserve(8 * points.size() + 8);
  }

  std::vector<std::array<std::uint32_t, 3>> run() {
    std::uint32_t s[4];
    if (!initialSimplex(s)) return {};
    // The four faces of the simplex, each oriented away from the vertex it leaves out.
    const std::uint32_t tri[4][3] = {{s[0], s[1], s[2]}, {s[0], s[3], s[1]}, {s[1], s[3], s[2]}, {s[0], s[2], s[3]}};
    for (const auto& t : tri) addFace(t[0], t[1], t[2]);
    linkByEdges(0, 4);
    std::vector<std::uint32_t> all;
    all.reserve(x_.size());
    for (std::uint32_t i = 0; i < x_.size(); ++i)
      if (i != s[0] && i != s[1] && i != s[2] && i != s[3]) all.push_back(i);
    assign(all, 0, 4);
    for (std::uint32_t f = 0; f < 4; ++f) pending_.push_back(f);
    while (!pending_.empty()) {
      const std::uint32_t f = pending_.back();
      pending_.pop_back();
      if (!faces_[f].alive || faces_[f].outside == kNone) continue;
      addPoint(f);
    }
    std::vector<std::array<std::uint32_t, 3>> out;
    for (const auto& f : faces_)
      if (f.alive) out.push_back({f.v[0], f.v[1], f.v[2]});
    return out;
  }

 private:
  // True when q lies strictly outside face f (on the side its counter-clockwise order faces); the
  // floating-point height above the face (not normalised) in `height`. Shewchuk's orient3d stage A
  // with the face's minors cached: the determinant (q - a) . ((b - a) x (c - a)) in doubles is
  // trusted when it exceeds its error bound, (7 + 56 eps) eps times the permanent (we take 1e-14,
  // over ten times that); otherwise CGAL's exact predicate decides.
  bool outside(const Face& f, std::uint32_t q, double* height = nullptr) const {
    const Vec3 w = x_[q] - x_[f.v[0]];
    const double det = w.dot(f.normal), bound = 1e-14 * w.cwiseAbs().dot(f.permanent);
    if (height) *height = det;
    if (det > bound) return true;
    if (det < -bound) return false;
    return CGAL::orientation(p_[f.v[0]], p_[f.v[1]], p_[f.v[2]], p_[q]) == CGAL::POSITIVE;
  }

  // A non-degenerate tetrahedron, from extreme points where they work, any others where not;
  // false when all points lie in one plane. s[3] ends up on the negative side of (s0, s1, s2).
  bool initialSimplex(std::uint32_t s[4]) {
    const std::uint32_t n = std::uint32_t(x_.size());
    if (n < 4) return false;
    std::uint32_t a = 0;
    for (std::uint32_t i = 1; i < n; ++i)
      if (x_[i].x() < x_[a].x()) a = i;
    std::uint32_t b = kNone;
    double best = 0;
    for (std::uint32_t i = 0; i < n; ++i)
      if (p_[i] != p_[a] && (b == kNone || (x_[i] - x_[a]).squaredNorm() > best)) b = i, best = (x_[i] - x_[a]).squaredNorm();
    if (b == kNone) return false;
    std::uint32_t c = kNone;
    best = -1;
    for (std::uint32_t i = 0; i < n; ++i) {
      if (CGAL::collinear(p_[a], p_[b], p_[i])) continue;
      const double d = (x_[i] - x_[a]).cross(x_[b] - x_[a]).squaredNorm();
      if (d > best) c = i, best = d;
    }
    if (c == kNone) return false;
    std::uint32_t d = kNone;
    best = -1;
    const Vec3 nrm = (x_[b] - x_[a]).cross(x_[c] - x_[a]);
    for (std::uint32_t i = 0; i < n; ++i) {
      if (CGAL::orientation(p_[a], p_[b], p_[c], p_[i]) == CGAL::COPLANAR) continue;
      const double h = std::abs(nrm.dot(x_[i] - x_[a]));
      if (h > best) d = i, best = h;
    }
    if (d == kNone) return false;
    if (CGAL::orientation(p_[a], p_[b], p_[c], p_[d]) == CGAL::POSITIVE) std::swap(b, c);
    s[0] = a, s[1] = b, s[2] = c, s[3] = d;
    return true;
  }

  std::uint32_t addFace(std::uint32_t a, std::uint32_t b, std::uint32_t c) {
    Face f;
    f.v[0] = a, f.v[1] = b, f.v[2] = c;
    f.nb[0] = f.nb[1] = f.nb[2] = kNone;
    const Vec3 u = x_[b] - x_[a], v = x_[c] - x_[a];
    f.normal = u.cross(v);
    f.permanent = Vec3(std::abs(u.y() * v.z()) + std::abs(u.z() * v.y()), std::abs(u.z() * v.x()) + std::abs(u.x() * v.z()),
                       std::abs(u.x() * v.y()) + std::abs(u.y() * v.x()));
    faces_.push_back(f);
    return std::uint32_t(faces_.size() - 1);
  }

  // Neighbours among faces [first, last) by matching opposite edges (for the simplex only).
  void linkByEdges(std::uint32_t first, std::uint32_t last) {
    for (std::uint32_t f = first; f < last; ++f)
      for (int i = 0; i < 3; ++i)
        for (std::uint32_t g = first; g < last; ++g)
          for (int j = 0; j < 3; ++j)
            if (faces_[f].v[i] == faces_[g].v[(j + 1) % 3] && faces_[f].v[(i + 1) % 3] == faces_[g].v[j]) faces_[f].nb[i] = g;
  }

  // Each point to the first face of [first, last) it lies outside of; points outside none are
  // inside the hull (or on it) and are dropped.
  void assign(const std::vector<std::uint32_t>& pts, std::uint32_t first, std::uint32_t last) {
    for (std::uint32_t q : pts)
      for (std::uint32_t f = first; f < last; ++f) {
        Face& F = faces_[f];
        double h;
        if (!outside(F, q, &h)) continue;
        next_[q] = F.outside;
        F.outside = q;
        if (F.farthest == kNone || h > F.far_distance) F.farthest = q, F.far_distance = h;
        break;
      }
  }

  // Adds the farthest outside point of face f: removes the faces it sees, cones the horizon to it.
  void addPoint(std::uint32_t f0) {
    const std::uint32_t eye = faces_[f0].farthest;
    ++mark_;
    if (visit_.size() < faces_.size()) visit_.resize(faces_.size() * 2, 0);
    visible_.clear();
    horizon_.clear();
    // Depth-first over the faces the eye sees; the boundary edges, with the unseen face beyond.
    stack_.assign(1, f0);
    visit_[f0] = mark_;
    while (!stack_.empty()) {
      const std::uint32_t f = stack_.back();
      stack_.pop_back();
      visible_.push_back(f);
      for (int i = 0; i < 3; ++i) {
        const std::uint32_t g = faces_[f].nb[i];
        if (visit_[g] == mark_) continue;
        if (outside(faces_[g], eye)) {
          visit_[g] = mark_;
          stack_.push_back(g);
        } else {
          horizon_.push_back({f, std::uint32_t(i), g});
        }
      }
    }
    // An unseen face next to two visible ones gives two horizon edges, one per shared edge. The
    // horizon is one simple cycle (what a convex hull seen from outside has), which the linking
    // below relies on: each of its vertices starts exactly one horizon edge.
    const std::uint32_t first = std::uint32_t(faces_.size());
    for (const auto& h : horizon_) {
      const std::uint32_t a = faces_[h[0]].v[h[1]], b = faces_[h[0]].v[(h[1] + 1) % 3];
      const std::uint32_t nf = addFace(a, b, eye);
      Face& unseen = faces_[h[2]];
      for (int j = 0; j < 3; ++j)
        if (unseen.v[j] == b && unseen.v[(j + 1) % 3] == a) unseen.nb[j] = nf;
      faces_[nf].nb[0] = h[2];
      if (start_at_[a] != kNone) throw std::logic_error("convex hull: the horizon passes a vertex twice");
      start_at_[a] = nf;
    }
    const std::uint32_t last = std::uint32_t(faces_.size());
    // Around the eye: face (a, b, eye) meets (b, c, eye) across b -> eye and (z, a, eye) across eye -> a.
    for (std::uint32_t nf = first; nf < last; ++nf) {
      Face& F = faces_[nf];
      const std::uint32_t after = start_at_[F.v[1]];
      if (after == kNone) throw std::logic_error("convex hull: the horizon is not closed");
      F.nb[1] = after;
      faces_[after].nb[2] = nf;
    }
    for (std::uint32_t nf = first; nf < last; ++nf) start_at_[faces_[nf].v[0]] = kNone;
    // The points outside the removed faces go to the new ones (or are now inside).
    orphans_.clear();
    for (std::uint32_t f : visible_) {
      Face& F = faces_[f];
      F.alive = false;
      for (std::uint32_t q = F.outside; q != kNone; q = next_[q])
        if (q != eye) orphans_.push_back(q);
      F.outside = kNone;
    }
    assign(orphans_, first, last);
    for (std::uint32_t nf = first; nf < last; ++nf)
      if (faces_[nf].outside != kNone) pending_.push_back(nf);
  }

  const std::vector<Vec3>& x_;
  std::vector<K::Point_3> p_;
  std::vector<std::uint32_t> next_;
  std::vector<Face> faces_;
  std::vector<std::uint32_t> pending_, visible_, stack_, orphans_, visit_, start_at_;
  std::vector<std::array<std::uint32_t, 3>> horizon_;  // visible face, its edge, the unseen face
  std::uint32_t mark_ = 0;
};

}  // namespace

std::vector<std::array<std::uint32_t, 3>> convexHullFacets(const std::vector<Vec3>& points) {
  return Quickhull(points).run();
}

}  // namespace mmm::freespace
