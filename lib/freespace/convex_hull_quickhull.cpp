// Our convex hull, the one buildPolytope uses: quickhull over flat arrays, with CGAL's filtered exact
// orientation predicate deciding every "is this point outside that facet" (so the combinatorics are
// consistent however thin the facets) and doubles only choosing which point goes next.
//
// Why not CGAL's convex_hull_3, which it replaces: the flipped points of a polytope lie in a thin
// shell, so nearly every point is a hull vertex and the hull's bookkeeping is the whole cost; flat
// arrays and a cached-minor filter are 4-5x faster on them (BENCHMARKS.md, "Hull backends"). CGAL's
// hull stays as the reference the tests compare against.
//
// The same hull can then grow (GrowingHull, for castPolytope's safety rounds): each further point is
// inserted where it lies, found by walking over the faces' cones seen from a point inside the first
// simplex, then carved in with quickhull's own horizon code.
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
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
    face_of_.assign(points.size(), kNone);
    faces_.reserve(8 * points.size() + 8);
  }

  // Quickhull over every point; false when they span no volume.
  bool run() {
    if (!initialSimplex(simplex_)) return false;
    const std::uint32_t* s = simplex_;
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
    coplanar_ = false;  // quickhull adds extreme points first: a flat horizon on the way is harmless
    return true;
  }

  // The live faces, as point indices.
  std::vector<std::array<std::uint32_t, 3>> facets() const {
    std::vector<std::array<std::uint32_t, 3>> out;
    for (const auto& f : faces_)
      if (f.alive) out.push_back({f.v[0], f.v[1], f.v[2]});
    return out;
  }

  // Growth after run(): inserts one more point (index x_.size() before the call) where it lies. The
  // hull is then the hull of every point inserted so far; false when growth is off: the first
  // simplex's rounded centroid is not strictly inside it, the hull has two neighbouring faces in one
  // plane, or a point met a face's plane exactly (an incremental hull would keep such a point as the
  // vertex of a flat region). The walk to the point's face starts at the latest face of point `near`
  // when that is still on the hull (the point's old place, or a ray next to it: a short walk), else
  // where the last walk ended.
  bool insert(const Vec3& q, std::uint32_t near) {
    if (!growable()) return false;
    const std::uint32_t i = std::uint32_t(x_.size());
    x_.push_back(q);
    p_.emplace_back(q.x(), q.y(), q.z());
    next_.push_back(kNone);
    start_at_.push_back(kNone);
    face_of_.push_back(kNone);
    if (near < face_of_.size() && face_of_[near] != kNone && faces_[face_of_[near]].alive) at_ = face_of_[near];
    const std::uint32_t f = locate(i, at_);
    if (!outside(faces_[f], i)) {
      at_ = f;  // inside the hull (or on it): not a vertex, now or later
      return true;
    }
    try {
      at_ = carve(i, f).first;
    } catch (const std::logic_error&) {
      coplanar_ = true;  // cannot happen with exact predicates on a strictly convex hull; stop growing
    }
    return !coplanar_;
  }

  // True when two neighbouring live faces lie in one plane (the hull's triangulation of that flat
  // region is one of several), looking only at the pairs not looked at before: faces are never
  // changed, only added and removed, so a pair of old live faces was looked at already.
  bool newCoplanarNeighbours() {
    const std::uint32_t from = checked_;
    checked_ = std::uint32_t(faces_.size());
    for (std::uint32_t f = from; f < faces_.size(); ++f) {
      const Face& F = faces_[f];
      if (!F.alive) continue;
      for (int i = 0; i < 3; ++i) {
        const std::uint32_t g = F.nb[i];
        if (g >= from && g < f) continue;  // a new pair, looked at from g
        const Face& G = faces_[g];
        std::uint32_t apex = kNone;
        for (int j = 0; j < 3; ++j)
          if (G.nb[j] == f) apex = G.v[(j + 2) % 3];
        bool coplanar = false;
        outside(F, apex, nullptr, &coplanar);
        if (coplanar) return true;
      }
    }
    return false;
  }

 private:
  enum class Growth { unknown, on, off };
  bool growable() {
    if (growth_ == Growth::unknown) {
      growth_ = Growth::off;
      if (faces_.empty() || newCoplanarNeighbours()) return false;
      const std::uint32_t* s = simplex_;
      centre_ = 0.25 * (x_[s[0]] + x_[s[1]] + x_[s[2]] + x_[s[3]]);
      centre_p_ = K::Point_3(centre_.x(), centre_.y(), centre_.z());
      // The rounded centroid of a needle-thin first simplex may fall outside it.
      const std::uint32_t tri[4][3] = {{s[0], s[1], s[2]}, {s[0], s[3], s[1]}, {s[1], s[3], s[2]}, {s[0], s[2], s[3]}};
      for (const auto& t : tri)
        if (CGAL::orientation(p_[t[0]], p_[t[1]], p_[t[2]], centre_p_) != CGAL::NEGATIVE) return false;
      for (at_ = 0; !faces_[at_].alive; ++at_) {
      }
      growth_ = Growth::on;
    }
    return growth_ == Growth::on && !coplanar_;
  }

 private:
  // True when q lies strictly beyond the plane through the centre and the face edge a -> b, on the
  // side away from the face: outside that face's cone seen from the centre. The same filtered
  // determinant as `outside`, with the centre as the origin of the differences.
  bool acrossEdge(std::uint32_t a, std::uint32_t b, std::uint32_t q) const {
    const Vec3 u = x_[a] - centre_, v = x_[b] - centre_, w = x_[q] - centre_;
    const double det = w.dot(u.cross(v));
    const Vec3 perm(std::abs(u.y() * v.z()) + std::abs(u.z() * v.y()), std::abs(u.z() * v.x()) + std::abs(u.x() * v.z()),
                    std::abs(u.x() * v.y()) + std::abs(u.y() * v.x()));
    const double bound = 1e-14 * w.cwiseAbs().dot(perm);
    if (det < -bound) return true;
    if (det > bound) return false;
    return CGAL::orientation(centre_p_, p_[a], p_[b], p_[q]) == CGAL::NEGATIVE;
  }

  bool inCone(std::uint32_t f, std::uint32_t q) const {
    const Face& F = faces_[f];
    for (int i = 0; i < 3; ++i)
      if (acrossEdge(F.v[i], F.v[(i + 1) % 3], q)) return false;
    return true;
  }

  // The face whose cone seen from the centre holds q (exactly: the ray from the centre to q leaves
  // the hull through it), walking from face `f`. The first edge tried turns with each step, so that
  // a walk does not keep circling; one longer than the hull has faces falls back to a scan.
  std::uint32_t locate(std::uint32_t q, std::uint32_t f) const {
    std::uint32_t came_from = kNone;
    for (std::size_t step = 0; step < faces_.size(); ++step) {
      const Face& F = faces_[f];
      int cross = -1;
      for (int k = 0; k < 3 && cross < 0; ++k) {
        const int i = int((step + q + std::size_t(k)) % 3);
        if (F.nb[i] != came_from && acrossEdge(F.v[i], F.v[(i + 1) % 3], q)) cross = i;
      }
      if (cross < 0) return f;
      came_from = f;
      f = F.nb[cross];
    }
    for (std::uint32_t g = 0; g < faces_.size(); ++g)
      if (faces_[g].alive && inCone(g, q)) return g;
    throw std::logic_error("convex hull: no face holds a point's direction");
  }

  // True when q lies strictly outside face f (on the side its counter-clockwise order faces); the
  // floating-point height above the face (not normalised) in `height`. Shewchuk's orient3d stage A
  // with the face's minors cached: the determinant (q - a) . ((b - a) x (c - a)) in doubles is
  // trusted when it exceeds its error bound, (7 + 56 eps) eps times the permanent (we take 1e-14,
  // over ten times that); otherwise CGAL's exact predicate decides.
  // When q lies exactly in the face's plane, `coplanar` (if given) is set.
  bool outside(const Face& f, std::uint32_t q, double* height = nullptr, bool* coplanar = nullptr) const {
    const Vec3 w = x_[q] - x_[f.v[0]];
    const double det = w.dot(f.normal), bound = 1e-14 * w.cwiseAbs().dot(f.permanent);
    if (height) *height = det;
    if (det > bound) return true;
    if (det < -bound) return false;
    const auto o = CGAL::orientation(p_[f.v[0]], p_[f.v[1]], p_[f.v[2]], p_[q]);
    if (coplanar && o == CGAL::COPLANAR) *coplanar = true;
    return o == CGAL::POSITIVE;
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
    const std::uint32_t id = std::uint32_t(faces_.size() - 1);
    face_of_[a] = face_of_[b] = face_of_[c] = id;
    return id;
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

  // Adds the farthest outside point of face f0 and hands the points outside the faces it removed to
  // the new ones (or drops them, now inside).
  void addPoint(std::uint32_t f0) {
    const std::uint32_t eye = faces_[f0].farthest;
    const auto [first, last] = carve(eye, f0);
    orphans_.clear();
    for (std::uint32_t f : visible_) {
      Face& F = faces_[f];
      for (std::uint32_t q = F.outside; q != kNone; q = next_[q])
        if (q != eye) orphans_.push_back(q);
      F.outside = kNone;
    }
    assign(orphans_, first, last);
    for (std::uint32_t nf = first; nf < last; ++nf)
      if (faces_[nf].outside != kNone) pending_.push_back(nf);
  }

  // Removes the faces `eye` sees, starting from f0 (one that it sees), and cones the horizon to it.
  // Returns the new faces' range [first, last); the removed ones are left in visible_.
  std::pair<std::uint32_t, std::uint32_t> carve(std::uint32_t eye, std::uint32_t f0) {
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
        if (outside(faces_[g], eye, nullptr, &coplanar_)) {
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
    for (std::uint32_t f : visible_) faces_[f].alive = false;
    return {first, last};
  }

  std::vector<Vec3> x_;
  std::vector<K::Point_3> p_;
  std::vector<std::uint32_t> next_;
  std::vector<Face> faces_;
  std::vector<std::uint32_t> pending_, visible_, stack_, orphans_, visit_, start_at_;
  std::vector<std::uint32_t> face_of_;  // per point: the latest face made with it
  std::vector<std::array<std::uint32_t, 3>> horizon_;  // visible face, its edge, the unseen face
  std::uint32_t mark_ = 0;
  std::uint32_t simplex_[4] = {kNone, kNone, kNone, kNone};
  // Growth: a point inside the first simplex, hence inside every hull after it (each face's cone
  // seen from it is where the walk looks for a point), and the face the last walk ended at.
  Growth growth_ = Growth::unknown;
  Vec3 centre_ = Vec3::Zero();
  K::Point_3 centre_p_;
  std::uint32_t at_ = 0;
  std::uint32_t checked_ = 0;  // faces before this one were looked at by newCoplanarNeighbours
  bool coplanar_ = false;  // a point met a horizon face's plane exactly
};

// Quickhull over every point of h, or CGAL's convex_hull_3 when quickhull's horizon is not one simple
// cycle: points in a face's plane can pinch it (a fuzzed record found one: "the horizon passes a
// vertex twice"), where CGAL's hull copes. Nothing when the points span no volume. Either way the
// same points give the same facets, so every reader of a record rebuilds the same mesh.
std::optional<std::vector<std::array<std::uint32_t, 3>>> buildHull(Quickhull& h, const std::vector<Vec3>& points,
                                                                    bool& fell_back) {
  fell_back = false;
  try {
    if (!h.run()) return std::nullopt;
    return h.facets();
  } catch (const std::logic_error&) {
    fell_back = true;
    return convexHullFacetsCgal(points);
  }
}
}  // namespace

std::vector<std::array<std::uint32_t, 3>> convexHullFacets(const std::vector<Vec3>& points) {
  Quickhull h(points);
  bool fell_back = false;
  auto f = buildHull(h, points, fell_back);
  return f ? std::move(*f) : std::vector<std::array<std::uint32_t, 3>>{};
}

struct GrowingHull::State {
  Quickhull hull;
  std::vector<std::uint32_t> id;      // per point of the hull: the caller's id
  std::vector<std::uint32_t> latest;  // per id: its latest point
  bool grown = false, stuck = false;
  // The first build's facets when they came from CGAL (quickhull's state is then broken: no growth).
  std::optional<std::vector<std::array<std::uint32_t, 3>>> fallback;
};

GrowingHull::GrowingHull(const std::vector<Vec3>& points) : s_(new State{Quickhull(points), {}, {}, false, false, std::nullopt}) {
  bool fell_back = false;
  auto f = buildHull(s_->hull, points, fell_back);
  s_->stuck = !f || fell_back;
  if (fell_back) s_->fallback = std::move(f);
  s_->id.resize(points.size());
  for (std::uint32_t i = 0; i < points.size(); ++i) s_->id[i] = i;
  s_->latest = s_->id;
}

GrowingHull::~GrowingHull() = default;
GrowingHull::GrowingHull(GrowingHull&&) noexcept = default;
GrowingHull& GrowingHull::operator=(GrowingHull&&) noexcept = default;

void GrowingHull::add(const Vec3& point, std::uint32_t id, std::uint32_t near) {
  State& s = *s_;
  s.grown = true;
  const std::uint32_t near_point = near < s.latest.size() ? s.latest[near] : kNone;
  if (s.stuck || !s.hull.insert(point, near_point)) {
    s.stuck = true;
    return;
  }
  if (id >= s.latest.size()) s.latest.resize(id + 1, kNone);
  s.latest[id] = std::uint32_t(s.id.size());
  s.id.push_back(id);
}

std::optional<std::vector<std::array<std::uint32_t, 3>>> GrowingHull::facets() {
  State& s = *s_;
  if (!s.grown) return s.fallback ? *s.fallback : s.hull.facets();
  if (s.stuck || s.hull.newCoplanarNeighbours()) return std::nullopt;
  auto out = s.hull.facets();
  for (auto& f : out)
    for (auto& v : f) {
      if (s.latest[s.id[v]] != v) return std::nullopt;  // an id's old place is still a vertex
      v = s.id[v];
    }
  return out;
}

}  // namespace mmm::freespace
