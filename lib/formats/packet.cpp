#include "formats/packet.hpp"

#include <zlib.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <optional>

#include "core/error.hpp"

namespace mmm::formats {
namespace {

constexpr std::size_t kPolytopeHead = 88;  // POLY bytes before the refinement-ray table
// Deflate expands nothing by more than this factor in reverse: a declared inflated size above
// 1032 x the compressed bytes (zlib's limit) plus a little is a lie, refused before allocating.
constexpr std::uint64_t kMaxInflateRatio = 1032;

std::uint16_t u16At(ByteSpan b, std::size_t at) {
  std::uint16_t v;
  std::memcpy(&v, b.data() + at, 2);
  return v;
}
std::uint32_t u32At(ByteSpan b, std::size_t at) {
  std::uint32_t v;
  std::memcpy(&v, b.data() + at, 4);
  return v;
}

// ---- ZPVC (1.6): ranges as voxel-boundary crossings

// The ranges a ray could hold had the map stopped it where it crosses a voxel boundary (SPEC.md,
// "ZPVC"): the distinct values floor((t - margin) / quantum) within [0, cap] over every t > 0 at which
// the ray meets a grid plane (origin_a + c x voxel, c an integer, for each axis with |u_a| >= 1e-9),
// and cap itself for a free ray (its full length). Every range castPolytope gives a stopped ray is
// one of them, so the index of a range among them, counted from the one nearest its prediction, is
// a smaller number than its distance in quanta: at 1 cm quanta in 10 cm voxels, about a sixth.
// atLeast / atMost find the value at or past a given one and walk() goes through them in order,
// without listing them: per axis, the first crossing at or past a value comes from inverting t, then
// a step or two either way (t and the floor of the units are monotone in c in floating point, so the
// steps settle on the exact answer).
class Crossings {
 public:
  Crossings(const PolytopeRecord& rec, const VoxelFaces& grid, const Vec3& u, std::int64_t cap, bool with_cap)
      : cap_(cap), with_cap_(with_cap), q_(rec.quantum), m_(grid.margin), s_(grid.resolution) {
    for (int a = 0; a < 3; ++a) {
      axis_[a] = std::abs(u[a]) >= 1e-9;
      sign_[a] = u[a] > 0 ? 1.0 : -1.0;
      u_[a] = u[a];
      g_[a] = grid.origin[a];
      o_[a] = rec.origin[a];
    }
  }
  // The least value >= v, or none.
  std::optional<std::int64_t> atLeast(std::int64_t v) const {
    v = std::max<std::int64_t>(v, 0);
    if (v > cap_) return std::nullopt;
    double best = with_cap_ ? double(cap_) : std::numeric_limits<double>::infinity();
    for (int a = 0; a < 3; ++a)
      if (axis_[a]) best = std::min(best, units(a, firstAtLeast(a, v)));
    if (!(best <= double(cap_))) return std::nullopt;
    return std::int64_t(best);
  }
  // The greatest value <= v, or none.
  std::optional<std::int64_t> atMost(std::int64_t v) const {
    v = std::min(v, cap_);
    if (v < 0) return std::nullopt;
    if (with_cap_ && v == cap_) return cap_;
    double best = -1;
    for (int a = 0; a < 3; ++a) {
      if (!axis_[a]) continue;
      best = std::max(best, units(a, firstAtLeast(a, v + 1) - 1));  // the last crossing below v + 1 (-inf at t <= 0)
    }
    if (!(best >= 0)) return std::nullopt;
    return std::int64_t(best);
  }
  // Whether a prediction p is known to be a value without a search: a free ray's cap (its full
  // length), or a range on a face (RangePredictor::onFace computes exactly a crossing's units) within
  // the cap.
  bool known(std::int64_t p, bool on_face) const { return (with_cap_ && p == cap_) || (on_face && p >= 0 && p <= cap_); }
  // The value nearest `p` (the lower on a tie), or none; `p_known`: p is a value (known()).
  std::optional<std::int64_t> nearest(std::int64_t p, bool p_known) const {
    if (p_known) return p;
    const auto lo = atMost(p), hi = atLeast(p);
    if (lo && (!hi || p - *lo <= *hi - p)) return lo;
    return hi;
  }
  // The values above `from` (up > 0, ascending) or below it (up < 0, descending), from a value,
  // each given to visit(value) until it returns false or they run out: a merge of the three axes'
  // crossings, one step per axis a value (a second look from firstAtLeast where crossings lie
  // closer than a quantum).
  template <class Visit>
  void walk(std::int64_t from, int up, Visit&& visit) const {
    constexpr double inf = std::numeric_limits<double>::infinity();
    double k[3] = {0, 0, 0}, val[3];
    for (int a = 0; a < 3; ++a) {
      val[a] = up > 0 ? inf : -inf;
      if (!axis_[a]) continue;
      k[a] = up > 0 ? firstAtLeast(a, from + 1) : firstAtLeast(a, from) - 1;
      val[a] = units(a, k[a]);
    }
    bool cap = up > 0 && with_cap_ && cap_ > from;
    for (;;) {
      double next = up > 0 ? std::min({val[0], val[1], val[2]}) : std::max({val[0], val[1], val[2]});
      if (cap) next = std::min(next, double(cap_));
      if (up > 0 ? !(next <= double(cap_)) : !(next >= 0)) return;
      if (!visit(std::int64_t(next))) return;
      for (int a = 0; a < 3; ++a) {
        if (!axis_[a] || (up > 0 ? val[a] > next : val[a] < next)) continue;
        k[a] += up > 0 ? 1 : -1;
        val[a] = units(a, k[a]);
        if (up > 0 ? val[a] > next : val[a] < next) continue;
        k[a] = up > 0 ? firstAtLeast(a, std::int64_t(next) + 1) : firstAtLeast(a, std::int64_t(next)) - 1;
        val[a] = units(a, k[a]);
      }
      if (cap && double(cap_) <= next) cap = false;
    }
  }

 private:
  // Crossing k of axis a (c = k along the ray's direction, so t grows with k): where, and its units.
  double t(int a, double k) const { return (g_[a] + sign_[a] * k * s_ - o_[a]) / u_[a]; }
  double units(int a, double k) const {
    const double x = t(a, k);
    return x > 0 ? std::floor((x - m_) / q_) : -std::numeric_limits<double>::infinity();
  }
  // The first crossing of axis a whose units reach v >= 0 (units >= 0 implies t > 0 but when the
  // margin is 0; then t > 0 is asked too).
  double firstAtLeast(int a, std::int64_t v) const {
    auto reaches = [&](double k) { return t(a, k) > 0 && units(a, k) >= double(v); };
    // The crossing at t = v q + m, rounded down, then settled: the estimate is off by far less than
    // a crossing (coordinates within 1e9 m, voxels of at least 1e-4 m: c below 2^45).
    double k = std::floor(sign_[a] * (o_[a] + (double(v) * q_ + m_) * u_[a] - g_[a]) / s_);
    for (int n = 0; reaches(k); ++n) {
      if (n > 64) throw Error(ExitCode::software, "Crossings: the walk along the ray does not settle");
      k -= 1;
    }
    for (int n = 0; !reaches(k); ++n) {
      if (n > 64) throw Error(ExitCode::software, "Crossings: the walk along the ray does not settle");
      k += 1;
    }
    return k;
  }
  std::int64_t cap_;
  bool with_cap_;
  double q_, m_, s_;
  bool axis_[3];
  double sign_[3], u_[3], g_[3], o_[3];
};

// A crossing-coded range is at most this many crossings from the one nearest its prediction (else
// it is sent as a residual): a bound on a decoder's walk per ray.
constexpr std::int64_t kMaxCrossingStep = 64;

void putVarint(Bytes& out, std::uint32_t v) {
  while (v >= 0x80) {
    out.push_back(std::uint8_t(v | 0x80));
    v >>= 7;
  }
  out.push_back(std::uint8_t(v));
}

// LEB128, at most 5 bytes for 32 bits.
std::uint32_t varint(ByteReader& in) {
  const auto at = in.offset();
  std::uint32_t v = 0;
  for (int shift = 0;; shift += 7) {
    const auto byte = in.get<std::uint8_t>("variable-length integer");
    if (shift == 28 && byte > 0x0f) in.fail(at, "variable-length integer is too long");
    v |= std::uint32_t(byte & 0x7f) << shift;
    if (!(byte & 0x80)) return v;
  }
}

std::uint32_t zigzag(std::int64_t d) { return std::uint32_t(d >= 0 ? 2 * d : -2 * d - 1); }
std::int64_t unzigzag(std::uint32_t v) { return (v & 1) ? -std::int64_t(v >> 1) - 1 : std::int64_t(v >> 1); }

// The prediction of each ray's range from what the decoder already has: the pattern, the obstacle
// bits, and the ranges decoded before it. A free ray (bit 0) mostly ran its full length: predicted
// floor(L / quantum). An obstacle ray, from the obstacle rays next to it: within a ring, LOCO-I's
// median edge detector over the neighbours at the previous azimuth, just below and diagonal (it
// follows surfaces along either axis), or the one of them there is; a refinement ray whose two
// parents hit, the point where the line through their end points crosses it (a plane's answer);
// with one obstacle parent, its range; with nothing to go by, half the full length.
// ZPLY (`surfaces`) first tries, for a base obstacle ray, where it meets the plane through its three
// neighbours' end points, or the line through the end points of the two before it along the azimuth
// or along the height (the surface they hit, followed exactly rather than linearly in range), when
// that lies within 0.8 to 1.25 times their ranges; ZPOL has only the rules above.
// ZPVX (`faces`, the sender's voxel grid) predicts a ray that stopped at a voxel from the voxel faces
// its neighbours entered, before the rules above (faceOf, byFaces).
// The rays' offsets are added in ray order (a refinement ray once its parents are in rec.extra).
class RangePredictor {
 public:
  RangePredictor(const PolytopeRecord& rec, bool surfaces, const VoxelFaces* faces = nullptr)
      : rec_(rec), base_(rec.pattern.baseRays()), rv_(rec.pattern.rays_v), rh_(rec.pattern.rays_h), surfaces_(surfaces), faces_(faces) {}
  RangePredictor(const PolytopeRecord& rec, bool surfaces, const std::vector<Vec3>& offsets, const VoxelFaces* faces = nullptr)
      : RangePredictor(rec, surfaces, faces) {
    full_.reserve(offsets.size());
    norm_.reserve(offsets.size());
    dir_.reserve(offsets.size());
    for (const auto& s : offsets) addRay(s);
  }
  void addRay(const Vec3& s) {
    norm_.push_back(s.norm());
    dir_.push_back(s / norm_.back());
    full_.push_back(std::floor(maxRayLength(rec_, dir_.back()) / double(rec_.quantum)));
  }
  std::int64_t free(std::uint32_t i) const { return std::int64_t(std::min(full_[i], 65535.0)); }
  // Ray i is a free ray (bit 0); `r` holds every earlier ray's range. With faces, a base ray next to
  // rays that stopped short of their full length (at unknown space) is predicted to stop at the
  // face two of them agree on, a refinement ray with such a parent at its parents' face; else its
  // full length.
  // `on_face`, when given, is set to whether the prediction is a face's.
  std::int64_t freeRay(const std::vector<std::uint16_t>& r, std::uint32_t i, bool* on_face = nullptr) const {
    const std::int64_t full = free(i);
    if (on_face) *on_face = false;
    if (!faces_) return full;
    std::uint32_t near[kNeighbours];
    auto stoppedShort = [&](std::uint32_t x) { return !rec_.obstacle[x] && r[x] + 1 < free(x); };
    int n = 0;
    if (i >= base_) {
      for (auto p : rec_.extra[i - base_])
        if (stoppedShort(p)) near[n++] = p;
    } else {
      n = neighbours(i, near, stoppedShort);
    }
    if (n == 0) return full;
    // One short parent is enough; a base ray needs two neighbours to agree.
    const auto face = byFaces(r, i, near, n, full, i >= base_ ? 1 : 2, full);
    const bool use = face && *face < full;
    if (on_face) *on_face = use;
    return use ? *face : full;
  }
  // Ray i is an obstacle ray; `r` holds every earlier obstacle ray's range.
  std::int64_t obstacle(const std::vector<std::uint16_t>& r, std::uint32_t i, bool* on_face = nullptr) const {
    const std::int64_t rule = obstacleRule(r, i);
    if (on_face) *on_face = false;
    if (!faces_) return rule;
    std::uint32_t near[kNeighbours];
    int n = 0;
    if (i >= base_) {
      for (auto p : rec_.extra[i - base_])
        if (rec_.obstacle[p]) near[n++] = p;
    } else {
      n = neighbours(i, near, [&](std::uint32_t x) { return rec_.obstacle[x] != 0; });
    }
    const auto face = byFaces(r, i, near, n, rule, 1, kFaceReach);
    if (on_face) *on_face = face.has_value();
    return face.value_or(rule);
  }
  std::int64_t predict(const std::vector<std::uint16_t>& r, std::uint32_t i, bool* on_face = nullptr) const {
    return rec_.obstacle[i] ? obstacle(r, i, on_face) : freeRay(r, i, on_face);
  }
  const Vec3& dir(std::uint32_t i) const { return dir_[i]; }  // the unit direction, offset / |offset|
  // ZPVC: the voxel-boundary crossings of ray i, on the grid the predictor was given.
  Crossings crossings(std::uint32_t i) const { return Crossings(rec_, *faces_, dir_[i], free(i), rec_.obstacle[i] == 0); }

 private:
  static constexpr int kNeighbours = 6;
  // A face predicts a range at most this many quanta from the rules' own prediction (farther, the
  // face is another surface's).
  static constexpr std::int64_t kFaceReach = 30;
  // The earlier base rays around base ray i (azimuth j, height k) for which keep(x) holds: (j-1, k),
  // (j-1, k-1), (j-1, k+1), (j, k-1), (j-2, k), (j, k-2), within its ring; how many, in `out`.
  template <class Keep>
  int neighbours(std::uint32_t i, std::uint32_t (&out)[kNeighbours], Keep&& keep) const {
    const std::uint32_t k = i % rv_, j = (i / rv_) % rh_;
    int n = 0;
    auto take = [&](std::uint32_t x) {
      if (keep(x)) out[n++] = x;
    };
    if (j > 0) {
      take(i - rv_);
      if (k > 0) take(i - rv_ - 1);
      if (k + 1 < rv_) take(i - rv_ + 1);
    }
    if (k > 0) take(i - 1);
    if (j > 1) take(i - 2 * rv_);
    if (k > 1) take(i - 2);
    return n;
  }
  // The voxel face ray x entered, from its range: the stop lies within one quantum past range x
  // quantum + margin along it; at the middle of that, the axis whose coordinate lies nearest a
  // voxel boundary (measured along the ray), and that boundary's coordinate. None for a ray
  // nearly parallel to all three axes' faces it could meet.
  struct Face {
    int axis = -1;
    double at = 0;
  };
  Face faceOf(const std::vector<std::uint16_t>& r, std::uint32_t x) const {
    const double t = (double(r[x]) + 0.5) * double(rec_.quantum) + faces_->margin;
    Face best;
    double nearest = std::numeric_limits<double>::infinity();
    for (int a = 0; a < 3; ++a) {
      const double da = dir_[x][a];
      if (!(std::abs(da) >= 0.05)) continue;
      const double u = (rec_.origin[a] + da * t - faces_->origin[a]) / faces_->resolution;
      const double c = std::round(u);
      const double along = std::abs(u - c) * faces_->resolution / std::abs(da);
      if (along < nearest) nearest = along, best = {a, faces_->origin[a] + c * faces_->resolution};
    }
    return best;
  }
  // The range of ray i had it stopped on face f: floor((t - margin) / quantum), t where it meets the
  // face's plane; none when it runs nearly parallel to it or meets it within the margin.
  std::optional<std::int64_t> onFace(const Face& f, std::uint32_t i) const {
    const double da = dir_[i][f.axis];
    if (!(std::abs(da) >= 0.05)) return std::nullopt;
    const double t = (f.at - rec_.origin[f.axis]) / da;
    if (!(t > faces_->margin && t < 1e6)) return std::nullopt;
    return std::int64_t(std::floor((t - faces_->margin) / double(rec_.quantum)));
  }
  // Of the faces the rays `near` entered, the one that gives most of them their own range back
  // (ties: the nearer to `rule`), and ray i's range on it, when that is at most kFaceReach quanta from
  // `rule` and at least `support` of them agree.
  std::optional<std::int64_t> byFaces(const std::vector<std::uint16_t>& r, std::uint32_t i, const std::uint32_t* near, int n,
                                      std::int64_t rule, int support, std::int64_t reach) const {
    int best_support = 0;
    std::int64_t best = 0, best_gap = 0;
    Face seen[kNeighbours];
    for (int m = 0; m < n; ++m) {
      const Face f = faceOf(r, near[m]);
      // A face an earlier candidate entered too gives the same answer: weighed once.
      if (f.axis < 0 || std::any_of(seen, seen + m, [&](const Face& g) { return g.axis == f.axis && g.at == f.at; })) {
        seen[m] = {};
        continue;
      }
      seen[m] = f;
      const auto here = onFace(f, i);
      if (!here || std::abs(*here - rule) > reach) continue;
      int agree = 0;
      for (int y = 0; y < n; ++y) {
        const auto there = onFace(f, near[y]);
        agree += there && *there == r[near[y]];
      }
      const std::int64_t gap = std::abs(*here - rule);
      if (agree > best_support || (agree == best_support && agree > 0 && gap < best_gap)) best_support = agree, best = *here, best_gap = gap;
    }
    if (best_support < support) return std::nullopt;
    return best;
  }
  // The rules without faces.
  std::int64_t obstacleRule(const std::vector<std::uint16_t>& r, std::uint32_t i) const {
    const auto& hit = rec_.obstacle;
    if (i >= base_) {
      const auto& e = rec_.extra[i - base_];
      const bool a = hit[e[0]], b = hit[e[1]];
      if (a && b) {
        const double xa = r[e[0]] / norm_[e[0]], xb = r[e[1]] / norm_[e[1]];
        return xa + xb > 0 ? std::int64_t(std::floor(norm_[i] * 2 * xa * xb / (xa + xb) + 0.5)) : 0;
      }
      if (a || b) return r[a ? e[0] : e[1]];
      return free(i) / 2;
    }
    const std::uint32_t k = i % rv_, j = (i / rv_) % rh_;
    const bool has_left = j > 0 && hit[i - rv_], has_below = k > 0 && hit[i - 1];
    if (surfaces_) {
      const std::optional<std::int64_t> s = onSurface(r, i, j, k, has_left, has_below);
      if (s) return *s;
    }
    if (has_left && has_below && hit[i - rv_ - 1]) {
      const std::int64_t left = r[i - rv_], below = r[i - 1], diag = r[i - rv_ - 1];
      if (diag >= std::max(left, below)) return std::min(left, below);
      if (diag <= std::min(left, below)) return std::max(left, below);
      return left + below - diag;
    }
    if (has_left) return r[i - rv_];
    if (has_below) return r[i - 1];
    return free(i) / 2;
  }
  // The surface prediction of base obstacle ray i (azimuth j, height k), or nothing.
  std::optional<std::int64_t> onSurface(const std::vector<std::uint16_t>& r, std::uint32_t i, std::uint32_t j, std::uint32_t k,
                                        bool has_left, bool has_below) const {
    const auto& hit = rec_.obstacle;
    const double q = rec_.quantum;
    const Vec3& d = dir_[i];
    auto end = [&](std::uint32_t x) { return Vec3(dir_[x] * (r[x] * q)); };
    auto within = [&](double t, double lo, double hi) -> std::optional<std::int64_t> {
      if (!(t > 0.8 * lo * q && t < 1.25 * hi * q)) return std::nullopt;
      return std::int64_t(std::floor(t / q + 0.5));
    };
    if (has_left && has_below && hit[i - rv_ - 1]) {
      const Vec3 a = end(i - rv_), b = end(i - 1), c = end(i - rv_ - 1);
      const Vec3 n = (b - a).cross(c - a);
      const double den = d.dot(n);
      if (!(std::abs(den) > 1e-9 * n.norm())) return std::nullopt;
      return within(a.dot(n) / den, std::min({r[i - rv_], r[i - 1], r[i - rv_ - 1]}), std::max({r[i - rv_], r[i - 1], r[i - rv_ - 1]}));
    }
    // Where the line through a and b (in the plane of the rays, near enough) meets the ray.
    auto alongLine = [&](std::uint32_t x, std::uint32_t y) -> std::optional<std::int64_t> {
      const Vec3 a = end(x), b = end(y), e = b - a;
      const Vec3 n = e.cross(d.cross(e));
      const double den = d.dot(n);
      if (!(std::abs(den) >= 1e-12)) return std::nullopt;
      return within(a.dot(n) / den, r[y], r[y]);
    };
    if (j > 1 && has_left && hit[i - 2 * rv_]) return alongLine(i - 2 * rv_, i - rv_);
    if (k > 1 && has_below && hit[i - 2]) return alongLine(i - 2, i - 1);
    return std::nullopt;
  }

  const PolytopeRecord& rec_;
  std::uint32_t base_, rv_, rh_;
  bool surfaces_;
  const VoxelFaces* faces_;
  std::vector<double> full_, norm_;
  std::vector<Vec3> dir_;
};

// The crossing symbol of range r predicted p: 2 zigzag(k) when r is the crossing k steps from the
// one nearest p (|k| <= kMaxCrossingStep), else 2 zigzag(r - p) + 1. `p_known`: Crossings::known.
std::uint32_t crossingSymbol(const Crossings& c, std::int64_t r, std::int64_t p, bool p_known) {
  if (r == p && p_known) return 0;  // most rays: a free ray's full length, or a face predicted right
  const std::uint32_t escape = 2 * zigzag(r - p) + 1;
  // The walk from the value nearest p finds r, or passes it (r is no value) or the bound: then the
  // escape.
  const auto nearest = c.nearest(p, p_known);
  if (!nearest) return escape;
  const std::int64_t from = *nearest;
  if (r == from) return 0;
  const bool up = r > from;
  std::int64_t k = 0;
  bool found = false;
  c.walk(from, up ? 1 : -1, [&](std::int64_t x) {
    ++k;
    found = x == r;
    return !found && (up ? x < r : x > r) && k < kMaxCrossingStep;
  });
  if (!found) return escape;
  return 2 * zigzag(up ? k : -k);
}

// The range a crossing symbol gives (crossingSymbol backwards), or none when it names a crossing
// the ray does not have or steps past kMaxCrossingStep.
std::optional<std::int64_t> rangeOfCrossingSymbol(const Crossings& c, std::uint32_t v, std::int64_t p, bool p_known) {
  if (v & 1) return p + unzigzag(v >> 1);
  const std::int64_t k = unzigzag(v >> 1);
  if (std::abs(k) > kMaxCrossingStep) return std::nullopt;
  const std::optional<std::int64_t> from = c.nearest(p, p_known);
  if (!from || k == 0) return from;
  std::optional<std::int64_t> x;
  std::int64_t n = 0;
  c.walk(*from, k > 0 ? 1 : -1, [&](std::int64_t value) {
    if (++n < std::abs(k)) return true;
    x = value;
    return false;
  });
  return x;
}

// Refinement rays come from bisection walks (castPolytope bisects a pair, then the new ray with
// one end, and so on): a ray's parents are mostly the two rays just made or the previous ray's
// parents. Each ray gets one symbol 5 x code(a) + code(b), code 0: the ray just before it, 1: the
// one before that, 2: the previous ray's first parent, 3: its second parent, 4: given explicitly
// (a: zigzag of a minus the last explicit a; b: zigzag of b - a; LEB128), in a second stream.
struct ParentCodes {
  Bytes symbols, explicit_ids;
};
// `first`: code the refinement rays from that one on (ZPLY: those the replay did not find), the
// first of them as if it were the first refinement ray.
ParentCodes encodeParents(const PolytopeRecord& p, std::size_t first = 0) {
  ParentCodes out;
  out.symbols.reserve(p.extra.size() - first);
  std::int64_t pa = -1, pb = -1, last_explicit = 0;
  const std::int64_t base = p.pattern.baseRays();
  for (std::size_t e = first; e < p.extra.size(); ++e) {
    const std::int64_t n = base + std::int64_t(e), a = p.extra[e][0], b = p.extra[e][1];
    auto code = [&](std::int64_t x) { return x == n - 1 ? 0 : x == n - 2 ? 1 : x == pa ? 2 : x == pb ? 3 : 4; };
    const int ca = code(a), cb = code(b);
    out.symbols.push_back(std::uint8_t(5 * ca + cb));
    if (ca == 4) {
      putVarint(out.explicit_ids, zigzag(a - last_explicit));
      last_explicit = a;
    }
    if (cb == 4) putVarint(out.explicit_ids, zigzag(b - a));
    pa = a;
    pb = b;
  }
  return out;
}

// Raw deflate (level 9) from one stream kept per thread, reset rather than made again (a fresh
// stream's allocation and tables cost more than a small buffer's deflate, and ZPVC deflates every
// residual group twice to choose its coding); the result is a view of the thread's buffer, valid
// until the next call.
ByteSpan deflateView(const Bytes& in) {
  struct Stream {
    z_stream z{};
    Stream() {
      if (deflateInit2(&z, 9, Z_DEFLATED, -15, 9, Z_DEFAULT_STRATEGY) != Z_OK) throw Error(ExitCode::software, "zlib: deflateInit2 failed");
    }
    ~Stream() { deflateEnd(&z); }
  };
  thread_local Stream s;
  thread_local Bytes out;
  deflateReset(&s.z);
  out.resize(deflateBound(&s.z, uLong(in.size())));
  s.z.next_in = const_cast<Bytef*>(in.data());
  s.z.avail_in = uInt(in.size());
  s.z.next_out = out.data();
  s.z.avail_out = uInt(out.size());
  if (deflate(&s.z, Z_FINISH) != Z_STREAM_END) throw Error(ExitCode::software, "zlib: deflate did not finish");
  return ByteSpan(out.data(), s.z.total_out);
}
std::size_t deflatedSize(const Bytes& in) { return deflateView(in).size(); }
Bytes deflateRaw(const Bytes& in) {
  const ByteSpan z = deflateView(in);
  return Bytes(z.begin(), z.end());
}

// Inflates exactly `size` bytes, growing the output as bytes arrive (never by the declared size alone).
Bytes inflateRaw(ByteSpan in, std::uint64_t size, const std::string& file, std::uint64_t offset) {
  z_stream z{};
  if (inflateInit2(&z, -15) != Z_OK) throw Error(ExitCode::software, "zlib: inflateInit2 failed");
  Bytes out;
  z.next_in = const_cast<Bytef*>(in.data());
  z.avail_in = uInt(in.size());
  int rc = Z_OK;
  while (rc == Z_OK) {
    const std::size_t have = out.size();
    const std::size_t grow = std::min<std::uint64_t>(std::max<std::size_t>(have, 1 << 16), size + 1 - have);
    out.resize(have + grow);
    z.next_out = out.data() + have;
    z.avail_out = uInt(grow);
    rc = inflate(&z, Z_NO_FLUSH);
    out.resize(z.total_out);
    if (rc == Z_OK && z.avail_out != 0 && z.avail_in == 0) rc = Z_BUF_ERROR;  // input ended inside the stream
    if (out.size() > size) rc = Z_DATA_ERROR;
  }
  const auto used = z.total_in;
  inflateEnd(&z);
  if (rc != Z_STREAM_END) throw DataError(file, offset, "packed polytopes: the deflate stream is corrupt or cut short");
  if (out.size() != size)
    throw DataError(file, offset, "packed polytopes: inflated to " + std::to_string(out.size()) + " bytes, " +
                                      std::to_string(size) + " declared");
  if (used != in.size()) throw DataError(file, offset + used, "packed polytopes: bytes after the end of the deflate stream");
  return out;
}

// ---- ZPLY (1.4): refinement rays found again by replaying the refinement rule

constexpr int kMaxRefineDepth = 12;  // mmm-star's --refine-depth bound, and the walk's

// castPolytope's refinement replayed (SPEC.md, "Packets"): its neighbour pairs in its order (per ray
// (ring, j, k), the next azimuth's pair, then the next height's), each walked depth first, a split
// pair's halves (a, new) then (new, b), to `depth` bisections. `split(a, b, d)` is asked for each pair
// the walk reaches (d: its depth, 0 for the base rays' pairs) and says whether it splits; if so, its
// mid-point (as sampleOffsets makes it) is appended to `offsets` and `made(a, b)` is called, the new
// ray's index being offsets.size() - 1. The walk ends when the rays reach kMaxRays, as castPolytope's.
template <class Split, class Made>
void replayRefinement(const SamplingPattern& p, int depth, std::vector<Vec3>& offsets, Split&& split, Made&& made) {
  struct Pending {
    std::uint32_t a, b;
    int depth;
  };
  std::vector<Pending> stack;
  const bool circle = p.fov_h >= 360.0f;
  const std::uint32_t rh = p.rays_h, rv = p.rays_v;
  for (std::uint32_t r = 0; r < p.rings; ++r)
    for (std::uint32_t j = 0; j < rh; ++j)
      for (std::uint32_t k = 0; k < rv; ++k) {
        const std::uint32_t i = (r * rh + j) * rv + k;
        for (int side = 0; side < 2; ++side) {
          if (side == 0 ? !(j + 1 < rh || circle) : !(k + 1 < rv)) continue;
          stack.push_back(side == 0 ? Pending{i, (r * rh + (j + 1) % rh) * rv + k, 0} : Pending{i, i + 1, 0});
          while (!stack.empty()) {
            const Pending q = stack.back();
            stack.pop_back();
            if (q.depth >= depth) continue;
            if (offsets.size() >= kMaxRays) return;
            if (!split(q.a, q.b, q.depth)) continue;
            const auto n = std::uint32_t(offsets.size());
            offsets.push_back(0.5 * (offsets[q.a] + offsets[q.b]));
            made(q.a, q.b);
            stack.push_back({n, q.b, q.depth + 1});
            stack.push_back({q.a, n, q.depth + 1});
          }
        }
      }
}

// The rule's guess for a pair, from what the decoder has (the pattern's thresholds, the two rays'
// unit directions, as RangePredictor::dir gives them, and ranges): it splits unless the end points
// are within refine_distance and the directions within refine_angle. Encoder and decoder both call
// this, with the same numbers, so their guesses agree.
bool ruleSplits(const PolytopeRecord& rec, const RangePredictor& dirs, std::uint32_t a, std::uint32_t b, double cos_limit) {
  const Vec3 &da = dirs.dir(a), &db = dirs.dir(b);
  const double q = rec.quantum;
  const Vec3 ea = da * (rec.range[a] * q), eb = db * (rec.range[b] * q);
  return !((ea - eb).norm() <= double(rec.pattern.refine_distance) && da.dot(db) >= cos_limit);
}
double refineCosLimit(const SamplingPattern& p) { return std::cos(double(p.refine_angle) * 3.14159265358979323846 / 180.0); }

// The refinement rays of `p` that the replay finds (the first `made` of p.extra) and the flags
// saying where the rule's guess was wrong, one bit a pair asked (low bit first); the walk's depth is
// the deepest split found plus one.
struct Replay {
  int depth = 0;
  std::uint32_t made = 0;
  Bytes flags;
};
// `offsets_of_p`: sampleOffsets(p); `dirs`: a predictor that has every ray of p.
Replay replayOf(const PolytopeRecord& p, const std::vector<Vec3>& offsets_of_p, const RangePredictor& dirs) {
  const auto base_end = offsets_of_p.begin() + std::ptrdiff_t(p.pattern.baseRays());
  Replay out;
  const std::size_t extra = p.extra.size();
  const double cos_limit = refineCosLimit(p.pattern);
  auto walk = [&](int depth, bool emit) {
    std::vector<Vec3> offsets(offsets_of_p.begin(), base_end);  // the base rays', grown by the walk
    std::uint32_t e = 0, bits = 0;
    int deepest = -1;
    replayRefinement(
        p.pattern, depth, offsets,
        [&](std::uint32_t a, std::uint32_t b, int d) {
          const bool actual = e < extra && p.extra[e][0] == a && p.extra[e][1] == b;
          if (emit) {
            if (bits % 8 == 0) out.flags.push_back(0);
            if (actual != ruleSplits(p, dirs, a, b, cos_limit)) out.flags.back() |= std::uint8_t(1u << (bits % 8));
            ++bits;
          }
          if (actual) deepest = std::max(deepest, d);
          return actual;
        },
        [&](std::uint32_t, std::uint32_t) { ++e; });
    return std::pair<std::uint32_t, int>{e, deepest};
  };
  const auto [made, deepest] = walk(kMaxRefineDepth, false);
  out.depth = deepest + 1;
  out.made = made;
  walk(out.depth, true);
  return out;
}

void checkIntegrity(const PacketFile& p, const std::string& file, std::uint64_t at) {
  for (std::size_t i = 0; i < p.polytopes.size(); ++i) {
    const auto& q = p.polytopes[i];
    if (i > 0 && std::tie(p.polytopes[i - 1].robot, p.polytopes[i - 1].sequence) >= std::tie(q.robot, q.sequence))
      throw DataError(file, at, "packed polytope " + std::to_string(i) + " is out of (robot, sequence) order or repeated");
    if (q.sequence >= nextSequence(p.head, q.robot) || q.sequence < nextSequence(p.base, q.robot))
      throw DataError(file, at, "packed polytope (robot " + std::to_string(q.robot) + ", sequence " + std::to_string(q.sequence) +
                                    ") is outside what the packet's version vectors say it carries");
  }
}

}  // namespace

std::uint32_t nextSequence(const VersionVector& v, std::uint32_t robot) {
  const auto it = std::lower_bound(v.begin(), v.end(), robot, [](const VersionEntry& e, std::uint32_t r) { return e.robot < r; });
  return it != v.end() && it->robot == robot ? it->next_sequence : 0;
}

VersionVector maxVersions(const VersionVector& a, const VersionVector& b) {
  VersionVector out;
  out.reserve(a.size() + b.size());
  std::size_t i = 0, j = 0;
  while (i < a.size() || j < b.size()) {
    if (j == b.size() || (i < a.size() && a[i].robot < b[j].robot)) out.push_back(a[i++]);
    else if (i == a.size() || b[j].robot < a[i].robot) out.push_back(b[j++]);
    else out.push_back({a[i].robot, std::max(a[i++].next_sequence, b[j++].next_sequence)});
  }
  return out;
}

bool dominates(const VersionVector& a, const VersionVector& b) {
  return std::all_of(b.begin(), b.end(), [&](const VersionEntry& e) { return nextSequence(a, e.robot) >= e.next_sequence; });
}

namespace {

// Reads the parents of refinement rays coded as encodeParents codes them: a symbol a ray, the
// explicit ones from `ids`. The first ray decoded is the first of its run (codes 2 and 3 invalid).
class ParentDecoder {
 public:
  std::array<std::uint32_t, 2> next(std::uint8_t symbol, std::int64_t ray, std::uint64_t symbol_at, ByteReader& ids) {
    if (symbol >= 25) ids.fail(symbol_at, "refinement ray symbol " + std::to_string(symbol) + " is not below 25");
    const auto at = ids.offset();
    auto parent = [&](int code, std::int64_t explicit_base, bool first) {
      switch (code) {
        case 0: return ray - 1;
        case 1: return ray - 2;
        case 2: return pa_;
        case 3: return pb_;
        default: {
          const std::int64_t x = explicit_base + unzigzag(varint(ids));
          if (first) last_explicit_ = x;
          return x;
        }
      }
    };
    const std::int64_t a = parent(symbol / 5, last_explicit_, true);
    const std::int64_t b = parent(symbol % 5, a, false);
    if (a < 0 || b < 0 || a >= ray || b >= ray) ids.fail(at, "refinement ray's parent is not an earlier ray");
    pa_ = a;
    pb_ = b;
    return {std::uint32_t(a), std::uint32_t(b)};
  }

 private:
  std::int64_t pa_ = -1, pb_ = -1, last_explicit_ = 0;
};

// Which residual section a ray's residual goes to: ZPLY's free (0) and obstacle (1) rays'; ZPVX's
// free rays' at full length (0), free rays' on a face (1), obstacle rays' by rule (2), on a face (3).
int residualSection(bool obstacle, bool on_face, bool zpvx) {
  if (!zpvx) return obstacle ? 1 : 0;
  return (obstacle ? 2 : 0) + (on_face ? 1 : 0);
}

// Obstacle bit i of a POLY-style bit field.
bool bitAt(ByteSpan bits, std::uint64_t i) { return (bits[i / 8] >> (i % 8)) & 1; }

// A range residual read from `s`: prediction + unzigzag(varint), checked to be a 16-bit range.
std::uint16_t nextRange(ByteReader& s, std::int64_t prediction) {
  const auto at = s.offset();
  const std::int64_t x = prediction + unzigzag(varint(s));
  if (x < 0 || x > 0xffff) s.fail(at, "range residual gives a range outside 0..65535");
  return std::uint16_t(x);
}

// The polytope's fixed fields (its first 88 POLY bytes), checked as a POLY chunk with no refinement
// rays and every base range 0; the caller fills in the rest.
PolytopeRecord decodeHead(ByteSpan head, std::uint64_t base, std::uint64_t at, const std::string& name) {
  // Zeros but the fixed fields before E (the last 4 of the 88 bytes): E = 0, ranges and bits 0.
  Bytes poly(kPolytopeHead + 2 * base + (base + 7) / 8, 0);
  std::copy(head.begin(), head.begin() + 84, poly.begin());
  Chunk c;
  c.type = kPolytopeChunk;
  c.offset = c.payload_offset = at;
  c.payload = poly;
  return decodePolytope(c, name);
}

// A whole record checked again, ranges and refinement rays included, as a POLY chunk would be.
PolytopeRecord checked(const PolytopeRecord& rec, std::uint64_t at, const std::string& name) {
  Chunk c;
  c.type = kPolytopeChunk;
  c.offset = c.payload_offset = at;
  const Bytes poly = encodePolytope(rec);  // (the chunk's payload is a view)
  c.payload = poly;
  return decodePolytope(c, name);
}

// A packed polytope's first 88 bytes (its POLY payload's fixed fields), with the ray counts they
// declare checked against the limits.
struct PackedHead {
  std::size_t start = 0;  // where the polytope begins in the inflated stream
  ByteSpan bytes;
  std::uint64_t base = 0, extra = 0;
  std::uint32_t rays = 0;  // base + extra
};
PackedHead readHead(ByteReader& in, std::uint32_t n) {
  const std::size_t start = in.pos();
  PackedHead h;
  h.start = start;
  h.bytes = in.take(kPolytopeHead, "polytope header");
  const std::uint32_t rings = u16At(h.bytes, 64), rays_h = u16At(h.bytes, 66), rays_v = u16At(h.bytes, 68);
  h.base = std::uint64_t(rings) * rays_h * rays_v;
  h.extra = u32At(h.bytes, 84);
  if (rings == 0 || rings > kMaxRings || h.base > kMaxRays || h.extra > kMaxRays - h.base)
    in.fail(start + 64, "packed polytope " + std::to_string(n) + " has an impossible sampling pattern");
  h.rays = std::uint32_t(h.base + h.extra);
  return h;
}

// One polytope of a ZPOL stream (1.3).
PolytopeRecord unpackZpol(ByteReader& in, std::uint32_t n, const std::string& name) {
  const PackedHead h = readHead(in, n);
  const std::size_t start = h.start;
  const ByteSpan head = h.bytes;
  const std::uint64_t base = h.base, extra = h.extra;
  const std::uint32_t rays = h.rays;
  in.need(extra + (rays + 7) / 8 + rays, 1, "refinement rays, obstacle bits and range residuals");
  // The fixed fields, refinement rays and obstacle bits first, checked with every range 0 (always
  // in bounds): the predictor needs the pattern.
  Bytes poly(head.begin(), head.end());
  poly.reserve(kPolytopeHead + 8 * extra + 2 * std::size_t(rays) + (rays + 7) / 8);
  ByteWriter w(poly);
  const ByteSpan symbols = in.take(extra, "refinement ray symbols");
  ParentDecoder parents;
  for (std::uint32_t e = 0; e < extra; ++e) {
    const auto ab = parents.next(symbols[e], std::int64_t(base) + e, start + kPolytopeHead + e, in);
    w.put(ab[0]);
    w.put(ab[1]);
  }
  poly.resize(poly.size() + 2 * std::size_t(rays), 0);
  const ByteSpan bits = in.take((rays + 7) / 8, "obstacle bits");
  poly.insert(poly.end(), bits.begin(), bits.end());
  Chunk c;
  c.type = kPolytopeChunk;
  c.offset = c.payload_offset = start;
  c.payload = poly;
  PolytopeRecord rec = decodePolytope(c, name);
  const RangePredictor predict(rec, false, sampleOffsets(rec, name));
  for (std::uint32_t i = 0; i < rays; ++i)
    if (!rec.obstacle[i]) rec.range[i] = nextRange(in, predict.free(i));
  for (std::uint32_t i = 0; i < rays; ++i)
    if (rec.obstacle[i]) rec.range[i] = nextRange(in, predict.obstacle(rec.range, i));
  return checked(rec, start, name);
}

// One polytope of a ZPLY stream (1.4), of ZPVX's (1.5: `faces`, its grid) or of ZPVC's (1.6:
// `crossings` too).
PolytopeRecord unpackZply(ByteReader& in, std::uint32_t n, const std::string& name, const VoxelFaces* faces, bool crossings) {
  // (Plain copies, not a structured binding: Clang 14 does not let the lambdas below capture one.)
  const PackedHead h = readHead(in, n);
  const std::size_t start = h.start;
  const ByteSpan head = h.bytes;
  const std::uint64_t base = h.base, extra = h.extra;
  const std::uint32_t rays = h.rays;
  const auto depth_at = in.offset();
  const int depth = in.get<std::uint8_t>("refinement depth");
  if (depth > kMaxRefineDepth) in.fail(depth_at, "refinement depth " + std::to_string(depth) + " is above 12");
  // ZPVC: which of the four residual groups hold crossing symbols (bit k: group k).
  std::uint8_t modes = 0;
  if (crossings) {
    const auto modes_at = in.offset();
    modes = in.get<std::uint8_t>("residual groups' coding");
    if (modes > 0x0f) in.fail(modes_at, "residual groups' coding has bits set above the fourth");
  }
  const auto sizes_at = in.offset();
  // Flags, parents, then the residual sections: ZPLY's free and obstacle rays'; ZPVX's free rays'
  // predicted at full length, free rays' predicted on a face, obstacle rays' by ZPLY's rules, obstacle
  // rays' predicted on a face.
  const int kinds = faces ? 4 : 2;
  std::uint64_t sizes[6] = {0, 0, 0, 0, 0, 0};
  for (int k = 0; k < 2 + kinds; ++k) sizes[k] = varint(in);
  std::uint64_t residual_bytes = 0;
  for (int k = 0; k < kinds; ++k) residual_bytes += sizes[2 + k];
  // Every ray has a residual of at least one byte; the sections must fit in what is left.
  if (residual_bytes < rays || sizes[0] + sizes[1] + (rays + 7) / 8 + residual_bytes > in.remaining())
    in.fail(sizes_at, "packed polytope " + std::to_string(n) + ": section sizes do not fit its " + std::to_string(rays) +
                          " rays and the bytes left");
  const auto flags_at = in.offset();
  const ByteSpan flags = in.take(sizes[0], "refinement flags");
  ByteReader parents(in.take(sizes[1], "refinement parents"), in.file(), in.offset() - sizes[1]);
  const ByteSpan bits = in.take((rays + 7) / 8, "obstacle bits");
  static const char* const kSectionNames[2][4] = {
      {"free rays' residuals", "obstacle rays' residuals", "", ""},
      {"free rays' residuals", "free rays' residuals on faces", "obstacle rays' residuals", "obstacle rays' residuals on faces"}};
  std::vector<ByteReader> residuals;
  residuals.reserve(std::size_t(kinds));
  for (int k = 0; k < kinds; ++k)
    residuals.emplace_back(in.take(sizes[2 + k], kSectionNames[faces ? 1 : 0][k]), in.file(), in.offset() - sizes[2 + k]);
  if (rays % 8 && (bits.back() >> (rays % 8)))
    in.fail(in.offset() - residual_bytes - 1, "obstacle bits past the last ray are not zero");

  PolytopeRecord rec = decodeHead(head, base, start, name);
  rec.obstacle.resize(rays);
  for (std::uint32_t i = 0; i < rays; ++i) rec.obstacle[i] = bitAt(bits, i);
  rec.range.assign(rays, 0);
  rec.extra.reserve(extra);
  std::vector<Vec3> offsets = sampleOffsets(rec, name);
  offsets.reserve(rays);
  RangePredictor predict(rec, true, offsets, faces);
  auto decodeRange = [&](std::uint32_t i) {
    bool on_face = false;
    const std::int64_t guess = predict.predict(rec.range, i, &on_face);
    const int group = residualSection(rec.obstacle[i] != 0, on_face, faces != nullptr);
    ByteReader& section = residuals[std::size_t(group)];
    if (!((modes >> group) & 1)) {
      rec.range[i] = nextRange(section, guess);
      return;
    }
    const auto at = section.offset();
    const std::uint32_t symbol = varint(section);
    const Crossings c = predict.crossings(i);
    const auto x = rangeOfCrossingSymbol(c, symbol, guess, c.known(guess, on_face));
    if (!x)
      section.fail(at, "crossing symbol " + std::to_string(symbol) + " names a voxel-boundary crossing the ray does not have (or one more than " +
                           std::to_string(kMaxCrossingStep) + " away)");
    if (*x < 0 || *x > 0xffff) section.fail(at, "range residual gives a range outside 0..65535");
    rec.range[i] = std::uint16_t(*x);
  };
  auto addRay = [&](std::uint32_t a, std::uint32_t b) {
    rec.extra.push_back({a, b});
    predict.addRay(offsets.back());
    decodeRange(std::uint32_t(offsets.size() - 1));
  };
  for (std::uint32_t i = 0; i < base; ++i) decodeRange(i);
  // The refinement walk: the rule's guess for each pair, corrected by its flag.
  const double cos_limit = refineCosLimit(rec.pattern);
  std::uint64_t asked = 0;
  replayRefinement(
      rec.pattern, depth, offsets,
      [&](std::uint32_t a, std::uint32_t b, int) {
        if (asked >= 8 * flags.size()) in.fail(flags_at, "refinement flags end before the walk does");
        return ruleSplits(rec, predict, a, b, cos_limit) != bitAt(flags, asked++);
      },
      [&](std::uint32_t a, std::uint32_t b) {
        if (rec.extra.size() >= extra) in.fail(flags_at, "the refinement walk makes more rays than the header's " + std::to_string(extra));
        addRay(a, b);
      });
  if ((asked + 7) / 8 != flags.size() || (asked % 8 && (flags.back() >> (asked % 8))))
    in.fail(flags_at, "refinement flags: " + std::to_string(flags.size()) + " bytes for " + std::to_string(asked) +
                          " pairs, or bits set past the last");
  // The refinement rays the walk did not make (safety rays, or a producer's own), as ZPOL codes them.
  const std::size_t made = rec.extra.size();
  const auto symbols_at = parents.offset();
  const ByteSpan symbols = parents.take(extra - made, "refinement ray symbols");
  ParentDecoder decoder;
  for (std::size_t e = made; e < extra; ++e) {
    const auto ab = decoder.next(symbols[e - made], std::int64_t(base + e), symbols_at + (e - made), parents);
    offsets.push_back(0.5 * (offsets[ab[0]] + offsets[ab[1]]));
    addRay(ab[0], ab[1]);
  }
  if (parents.remaining() != 0) parents.fail(parents.offset(), std::to_string(parents.remaining()) + " bytes left over in a section");
  for (const ByteReader& section : residuals)
    if (section.remaining() != 0) section.fail(section.offset(), std::to_string(section.remaining()) + " bytes left over in a section");
  return checked(rec, start, name);
}

}  // namespace

// Per polytope, the inflated ZPLY stream holds (SPEC.md, "Packets"): the 88 fixed bytes of its POLY
// payload; the refinement walk's depth (u8); the sizes of four sections (LEB128): the walk's flags,
// the parents of the refinement rays the walk does not make, the free rays' residuals and the
// obstacle rays' residuals; then the flags, the parents, the obstacle bits and the two residual
// sections. Residuals are range minus prediction, zigzag, LEB128, in ray order; grouping the free
// rays' (nearly all zero) apart from the obstacle rays' helps deflate. ZPVX's stream (`voxels`)
// splits each residual section in two, by whether a face predicted the ray (residualSection): the
// faces' residuals are mostly 0, the rules' are not, and deflate codes each group better alone (3-5%
// smaller packets on the generated worlds). ZPVC's (`crossings`) may send a group's ranges as
// crossing symbols instead (crossingSymbol), one bit a group in a byte after the depth: each group
// is coded both ways and deflated alone, and the smaller kept (the crossings lose where a rule's
// residuals repeat, as a flat floor's do along a ring, and at 5 cm quanta in 10 cm voxels).
Bytes packPolytopes(const std::vector<PolytopeRecord>& polytopes, const std::optional<VoxelFaces>& voxels, std::optional<ChunkType> layout) {
  const ChunkType chunk = layout.value_or(voxels ? kPackedCrossingPolytopesChunk : kPackedPolytopesChunk);
  if (chunk != kPackedPolytopesChunk && chunk != kPackedVoxelPolytopesChunk && chunk != kPackedCrossingPolytopesChunk)
    throw Error(ExitCode::software, "packPolytopes: " + typeName(chunk) + " is not a layout that is written");
  if ((chunk == kPackedPolytopesChunk) == voxels.has_value())
    throw Error(ExitCode::software, "packPolytopes: ZPVX and ZPVC need a voxel grid, ZPLY has none");
  const bool crossings = chunk == kPackedCrossingPolytopesChunk;
  if (voxels) checkVoxelFaces(*voxels, "the packet's voxel grid", crossings);
  Bytes raw;
  for (const auto& p : polytopes) {
    const Bytes poly = encodePolytope(p);
    const std::size_t head = kPolytopeHead + 8 * p.extra.size(), n = p.range.size();
    const std::vector<Vec3> offsets = sampleOffsets(p);
    const RangePredictor predict(p, true, offsets, voxels ? &*voxels : nullptr);
    const Replay replay = replayOf(p, offsets, predict);
    const ParentCodes rest = encodeParents(p, replay.made);
    const int kinds = voxels ? 4 : 2;
    Bytes residuals[4], symbols[4];  // by residualSection: range - prediction; ZPVC's crossing symbols
    for (std::uint32_t i = 0; i < n; ++i) {
      bool on_face = false;
      const std::int64_t guess = predict.predict(p.range, i, &on_face);
      const int group = residualSection(p.obstacle[i] != 0, on_face, voxels.has_value());
      putVarint(residuals[group], zigzag(std::int64_t(p.range[i]) - guess));
      if (crossings) {
        const Crossings c = predict.crossings(i);
        putVarint(symbols[group], crossingSymbol(c, p.range[i], guess, c.known(guess, on_face)));
      }
    }
    std::uint8_t modes = 0;
    if (crossings)
      for (int k = 0; k < 4; ++k)
        if (residuals[k] != symbols[k] && deflatedSize(symbols[k]) < deflatedSize(residuals[k])) {
          modes |= std::uint8_t(1u << k);
          residuals[k].swap(symbols[k]);
        }
    raw.insert(raw.end(), poly.begin(), poly.begin() + std::ptrdiff_t(kPolytopeHead));
    raw.push_back(std::uint8_t(replay.depth));
    if (crossings) raw.push_back(modes);
    putVarint(raw, std::uint32_t(replay.flags.size()));
    putVarint(raw, std::uint32_t(rest.symbols.size() + rest.explicit_ids.size()));
    for (int k = 0; k < kinds; ++k) putVarint(raw, std::uint32_t(residuals[k].size()));
    for (const Bytes* b : {&replay.flags, &rest.symbols, &rest.explicit_ids}) raw.insert(raw.end(), b->begin(), b->end());
    raw.insert(raw.end(), poly.begin() + std::ptrdiff_t(head + 2 * n), poly.end());
    for (const Bytes& b : residuals) raw.insert(raw.end(), b.begin(), b.end());
  }
  const Bytes packed = deflateRaw(raw);
  // Sized first and filled by memcpy: GCC 12 sees a false -Wstringop-overflow in insert() here.
  const std::size_t grid = voxels ? kVoxelFacesBytes : 0;
  Bytes out(grid + 8 + packed.size());
  if (voxels) {
    const Bytes fields = encodeVoxelFaces(*voxels);
    std::memcpy(out.data(), fields.data(), kVoxelFacesBytes);
  }
  const std::uint32_t counts[2] = {std::uint32_t(polytopes.size()), std::uint32_t(raw.size())};
  std::memcpy(out.data() + grid, counts, 8);
  std::memcpy(out.data() + grid + 8, packed.data(), packed.size());
  return out;
}

std::vector<PolytopeRecord> unpackPolytopes(ByteSpan payload, const std::string& file, std::uint64_t offset, ChunkType layout,
                                            std::optional<VoxelFaces>* voxels) {
  const bool crossings = layout == kPackedCrossingPolytopesChunk;
  if (layout != kPackedPolytopesChunk && layout != kPackedPolytopes13Chunk && layout != kPackedVoxelPolytopesChunk && !crossings)
    throw Error(ExitCode::software, "unpackPolytopes: " + typeName(layout) + " is no packed-polytope layout");
  ByteReader r(payload, file, offset);
  std::optional<VoxelFaces> faces;
  if (layout == kPackedVoxelPolytopesChunk || crossings) faces = decodeVoxelFaces(r, crossings);
  if (voxels) *voxels = faces;
  const auto count_at = r.offset();
  const auto count = r.get<std::uint32_t>("packed polytope count");
  if (count > kMaxPacketPolytopes) r.fail(count_at, "packet declares " + std::to_string(count) + " polytopes, more than the limit");
  const auto size_at = r.offset();
  const auto size = r.get<std::uint32_t>("inflated size");
  const std::size_t compressed = r.remaining();
  if (size > kMaxChunkPayload || size > kMaxInflateRatio * compressed + 64)
    r.fail(size_at, "packed polytopes declare " + std::to_string(size) + " inflated bytes from " + std::to_string(compressed) +
                        " compressed ones: impossible for deflate");
  if (std::uint64_t(count) * kPolytopeHead > size)
    r.fail(count_at, std::to_string(count) + " polytopes cannot fit in " + std::to_string(size) + " bytes");
  const Bytes raw = inflateRaw(r.take(compressed, "deflate stream"), size, file, r.offset());

  const std::string where = file + " (inflated " + typeName(layout) + ")";
  ByteReader in(raw, where);
  std::vector<PolytopeRecord> out;
  out.reserve(count);
  for (std::uint32_t n = 0; n < count; ++n) {
    const std::string name = where + " polytope " + std::to_string(n);
    out.push_back(layout == kPackedPolytopes13Chunk ? unpackZpol(in, n, name) : unpackZply(in, n, name, faces ? &*faces : nullptr, crossings));
  }
  if (in.remaining() != 0) in.fail(in.offset(), std::to_string(in.remaining()) + " bytes after the last packed polytope");
  return out;
}

std::vector<std::int64_t> crossingValues(const PolytopeRecord& p, const VoxelFaces& grid, std::uint32_t ray, bool descending) {
  checkVoxelFaces(grid, "crossingValues", true);
  const RangePredictor predict(p, true, sampleOffsets(p), &grid);
  const Crossings c = predict.crossings(ray);
  std::vector<std::int64_t> out;
  const auto first = descending ? c.atMost(std::numeric_limits<std::int64_t>::max()) : c.atLeast(0);
  if (!first) return out;
  out.push_back(*first);
  c.walk(*first, descending ? -1 : 1, [&](std::int64_t v) {
    out.push_back(v);
    return true;
  });
  return out;
}

std::uint32_t raysFoundByRefinementRule(const PolytopeRecord& p) {
  const std::vector<Vec3> offsets = sampleOffsets(p);
  return replayOf(p, offsets, RangePredictor(p, true, offsets)).made;
}

Bytes writePacketFile(const PacketFile& p) {
  ContainerWriter w(Kind::packet);
  w.add(kLibraryHeaderChunk, encodeLibraryHeader(p.sender));
  Bytes header;
  header.reserve(8);
  ByteWriter hw(header);
  hw.put<std::uint32_t>(p.recipient);
  hw.put<std::uint32_t>(0);
  w.add(kPacketHeaderChunk, header);
  w.add(kVersionVectorChunk, encodeVersionVector(p.head));
  w.add(kBaseVersionChunk, encodeVersionVector(p.base));
  w.add(p.layout.value_or(p.voxels ? kPackedCrossingPolytopesChunk : kPackedPolytopesChunk), packPolytopes(p.polytopes, p.voxels, p.layout));
  return w.finish();
}

PacketFile readPacketFile(const Container& c, const std::string& file) {
  if (c.kind != Kind::packet)
    throw DataError(file, c.offset + 12, std::string("expected a packet, found a ") + kindName(c.kind));
  PacketFile out;
  bool lhdr = false, phdr = false, head = false, base = false, zpol = false;
  std::uint64_t zpol_at = 0;
  auto once = [&](bool& seen, const Chunk& ch) {
    if (seen) throw DataError(file, ch.offset, "second " + typeName(ch.type) + " chunk in a packet");
    seen = true;
  };
  for (const Chunk& ch : c.chunks) {
    if (ch.type == kLibraryHeaderChunk) {
      once(lhdr, ch);
      out.sender = decodeLibraryHeader(ch, file);
    } else if (ch.type == kPacketHeaderChunk) {
      once(phdr, ch);
      ByteReader r(ch.payload, file, ch.payload_offset);
      out.recipient = r.get<std::uint32_t>("recipient robot id");
      const auto at = r.offset();
      if (r.get<std::uint32_t>("reserved") != 0) r.fail(at, "reserved field is not zero");
      if (r.remaining() != 0) r.fail(r.offset(), "unexpected bytes after the packet header");
    } else if (ch.type == kVersionVectorChunk) {
      once(head, ch);
      out.head = decodeVersionVector(ch, file);
    } else if (ch.type == kBaseVersionChunk) {
      once(base, ch);
      out.base = decodeVersionVector(ch, file);
    } else if (ch.type == kPackedCrossingPolytopesChunk || ch.type == kPackedVoxelPolytopesChunk || ch.type == kPackedPolytopesChunk ||
               ch.type == kPackedPolytopes13Chunk) {
      if (zpol) throw DataError(file, ch.offset, "second packed-polytope chunk (ZPVC, ZPVX, ZPLY or ZPOL) in a packet");
      zpol = true;
      if (!lhdr || !phdr || !head || !base) throw DataError(file, ch.offset, typeName(ch.type) + " chunk before LHDR, PHDR, VVEC and VBAS");
      out.polytopes = unpackPolytopes(ch.payload, file, ch.payload_offset, ch.type, &out.voxels);
      out.layout = ch.type;
      zpol_at = ch.offset;
    } else {
      out.skipped.push_back(typeName(ch.type));
    }
  }
  if (!zpol) throw DataError(file, c.offset + c.size, "packet has no ZPVC, ZPVX, ZPLY or ZPOL chunk, or no LHDR, PHDR, VVEC, VBAS");
  checkIntegrity(out, file, zpol_at);
  return out;
}

}  // namespace mmm::formats
