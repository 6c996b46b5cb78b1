#include "sfi/viewpoints.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <numeric>
#include <tuple>

#include "frontier/environment_library.hpp"
#include "map/voxel_grid.hpp"

namespace mmm::sfi {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kSegmentStep = 0.05;  // metres between the points of a segment tested in a library
constexpr std::array<double, 5> kHeights{0.0, -0.5, 0.5, -1.0, 1.0};

// The 26 directions to a cube's faces, edges and corners, normalised: the six face directions
// first (they fail first next to a wall).
std::array<Vec3, 26> sphereNeighbours() {
  std::array<Vec3, 26> out;
  std::size_t n = 0;
  for (int pass = 1; pass <= 3; ++pass)
    for (int x = -1; x <= 1; ++x)
      for (int y = -1; y <= 1; ++y)
        for (int z = -1; z <= 1; ++z)
          if (std::abs(x) + std::abs(y) + std::abs(z) == pass) out[n++] = Vec3(x, y, z).normalized();
  return out;
}

}  // namespace

bool LibraryFreeSpace::isFree(const Vec3& x, double clearance) const {
  if (!lib_.contains(x)) return false;
  if (clearance <= 0) return true;
  static const std::array<Vec3, 26> dirs = sphereNeighbours();
  return std::all_of(dirs.begin(), dirs.end(), [&](const Vec3& d) { return lib_.contains(x + clearance * d); });
}

bool LibraryFreeSpace::segmentFree(const Vec3& viewpoint, const Vec3& target, double tail) const {
  const Vec3 d = target - viewpoint;
  const double len = d.norm() - tail;
  if (len <= 0) return true;
  const Vec3 u = d / d.norm();
  const int steps = int(std::ceil(len / kSegmentStep));
  for (int i = 0; i <= steps; ++i)
    if (!lib_.contains(viewpoint + u * std::min(len, i * kSegmentStep))) return false;
  return true;
}

std::size_t LibraryFreeSpace::revision() const { return lib_.size(); }

bool LibraryFreeSpace::grewNear(const Vec3& centre, double radius, std::size_t since) const {
  // Polytopes are numbered in the order added: those from `since` on are new.
  const auto near = lib_.polytopesNear(centre, radius);
  return std::any_of(near.begin(), near.end(), [&](std::size_t i) { return i >= since; });
}

bool MapFreeSpace::isFree(const Vec3& x, double clearance) const {
  const double res = grid_.resolution();
  const map::Index3 lo = grid_.indexOf(x - Vec3::Constant(clearance)), hi = grid_.indexOf(x + Vec3::Constant(clearance));
  for (int k = lo.z(); k <= hi.z(); ++k)
    for (int j = lo.y(); j <= hi.y(); ++j)
      for (int i = lo.x(); i <= hi.x(); ++i) {
        const map::Index3 v(i, j, k);
        // Distance from x to the voxel's box: the voxel meets the ball when it is <= clearance.
        const Vec3 mn = grid_.origin() + v.cast<double>() * res, mx = mn + Vec3::Constant(res);
        const Vec3 q = x.cwiseMax(mn).cwiseMin(mx);
        if ((q - x).squaredNorm() > clearance * clearance) continue;
        if (grid_.at(v) != map::Occupancy::free) return false;
      }
  return true;
}

bool MapFreeSpace::segmentFree(const Vec3& viewpoint, const Vec3& target, double tail) const {
  const Vec3 d = target - viewpoint;
  const double len = d.norm();
  if (len <= 0) return grid_.state(viewpoint) == map::Occupancy::free;
  const map::RayHit hit = grid_.castRay(viewpoint, d / len, len);
  if (hit.stop == map::Occupancy::free) return true;
  if (hit.stop == map::Occupancy::occupied) return false;
  // Unknown: allowed only in the tail; beyond it, nothing occupied up to the target.
  if (hit.distance < len - tail) return false;
  const Vec3 from = viewpoint + d / len * hit.distance;
  const double rest = len - hit.distance;
  const int steps = int(std::ceil(rest / (0.5 * grid_.resolution())));
  for (int i = 0; i <= steps; ++i)
    if (grid_.state(from + d / len * std::min(rest, i * 0.5 * grid_.resolution())) == map::Occupancy::occupied) return false;
  return true;
}

namespace {
// A ring of candidates (height offset dz, radius r) sees the centre at atan(|dz| / r) from the
// horizontal, the same all round (1e-9: a ring exactly at the limit counts).
bool seesCentre(double dz, double r, double max_elevation) { return std::atan2(std::abs(dz), r) <= max_elevation + 1e-9; }
}  // namespace

double viewingElevationLimit(const frontier::EnvironmentLibrary& lib) {
  double fov = 180;
  for (std::size_t i = 0; i < lib.size(); ++i) fov = std::min(fov, double(lib.record(i).pattern.fov_v));
  return std::min(kAnyElevation, fov / 2 * kPi / 180);
}

std::vector<ViewpointCandidate> viewpointCandidates(const Vec3& centre, const Vec3& normal, const ViewpointOptions& o,
                                                   double z_min, double z_max, double max_elevation) {
  std::vector<ViewpointCandidate> out;
  const int radii = std::max(1, int(std::floor((o.r_max - o.r_min) / kRadialStep + 1e-9)) + 1);
  const int azimuths = int(std::lround(2 * kPi / kAzimuthStep));
  out.reserve(std::size_t(radii) * azimuths * kHeights.size());
  const Vec3 n = normal.normalized();
  for (double dz : kHeights) {
    const double z = centre.z() + dz;
    if (z < z_min || z > z_max) continue;
    for (int ri = 0; ri < radii; ++ri) {
      const double r = std::min<double>(o.r_max, o.r_min + ri * kRadialStep);
      if (!seesCentre(dz, r, max_elevation)) continue;
      for (int ai = 0; ai < azimuths; ++ai) {
        const double phi = ai * kAzimuthStep;
        const Vec3 p(centre.x() + r * std::cos(phi), centre.y() + r * std::sin(phi), z);
        const Vec3 d = p - centre;
        const double dist = d.norm();
        const double angle = std::acos(std::clamp(d.dot(n) / dist, -1.0, 1.0));
        out.push_back({p, o.w_theta * angle + o.w_r * std::abs(dist - o.r_opt), angle, dist});
      }
    }
  }
  std::stable_sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.score < b.score; });
  return out;
}

namespace {

// The candidates of one cylinder ring (a height and a radius) in increasing score: the distance is
// the same all round, and the angle error grows with the azimuth's distance from the normal's
// azimuth, so the ring is walked outward from there, left and right.
class Ring {
 public:
  Ring(const Vec3& centre, const Vec3& n, double dz, double r, const ViewpointOptions& o, int azimuths)
      : centre_(centre), n_(n), dz_(dz), r_(r), d_(std::hypot(r, dz)), n_az_(azimuths),
        dist_score_(o.w_r * std::abs(d_ - o.r_opt)), w_theta_(o.w_theta) {
    const double phi_n = std::atan2(n.y(), n.x());
    const double step = 2 * kPi / azimuths;
    start_ = int(std::lround(phi_n / step));
    start_ = ((start_ % n_az_) + n_az_) % n_az_;
    phi_n_ = phi_n;
  }
  bool done() const { return emitted_ >= n_az_; }
  // The next azimuth index in increasing angle error (ties: the smaller wrapped offset, left first).
  int peekIndex() const {
    if (emitted_ == 0) return start_;
    const double dl = offset(start_ - left_), dr = offset(start_ + right_);
    return dl <= dr ? wrap(start_ - left_) : wrap(start_ + right_);
  }
  void advance() {
    if (emitted_ > 0) {
      const double dl = offset(start_ - left_), dr = offset(start_ + right_);
      if (dl <= dr) ++left_;
      else ++right_;
    }
    ++emitted_;
  }
  ViewpointCandidate candidate(int a) const {
    const double phi = a * kAzimuthStep;
    const Vec3 p(centre_.x() + r_ * std::cos(phi), centre_.y() + r_ * std::sin(phi), centre_.z() + dz_);
    const Vec3 d = p - centre_;
    const double angle = std::acos(std::clamp(d.dot(n_) / d_, -1.0, 1.0));
    return {p, w_theta_ * angle + dist_score_, angle, d_};
  }

 private:
  int wrap(int a) const { return ((a % n_az_) + n_az_) % n_az_; }
  // Angular distance of azimuth index a (any integer) from the normal's azimuth.
  double offset(int a) const {
    double x = std::fmod(std::abs(a * kAzimuthStep - phi_n_), 2 * kPi);
    return std::min(x, 2 * kPi - x);
  }
  Vec3 centre_, n_;
  double dz_, r_, d_;
  int n_az_;
  double dist_score_, w_theta_, phi_n_ = 0;
  int start_ = 0, left_ = 1, right_ = 1, emitted_ = 0;
};

}  // namespace

double viewpointReach(const ViewpointOptions& o) {
  double dz = 0;
  for (double h : kHeights) dz = std::max(dz, std::abs(h));
  // Candidates lie on rings of radius at most r_max at heights centre + dz; segments run from them
  // to the centre; clearance balls reach `clearance` beyond (1e-6: rounding of the ring points).
  return std::hypot(std::max(o.r_max, o.r_min), dz) + std::max(0.0, double(o.clearance)) + 1e-6;
}

bool generateViewpoint(const formats::ClusterRecord& cluster, const FreeSpace& free, const ViewpointOptions& o,
                       double z_min, double z_max, double max_elevation, formats::ViewpointRecord& out, std::size_t* tried) {
  const Vec3 normal = Vec3(cluster.normal[0], cluster.normal[1], cluster.normal[2]).normalized();
  const int radii = std::max(1, int(std::floor((o.r_max - o.r_min) / kRadialStep + 1e-9)) + 1);
  const int azimuths = int(std::lround(2 * kPi / kAzimuthStep));
  std::vector<Ring> rings;
  for (double dz : kHeights) {
    const double z = cluster.centre.z() + dz;
    if (z < z_min || z > z_max) continue;
    for (int ri = 0; ri < radii; ++ri) {
      const double r = std::min<double>(o.r_max, o.r_min + ri * kRadialStep);
      if (seesCentre(dz, r, max_elevation)) rings.emplace_back(cluster.centre, normal, dz, r, o, azimuths);
    }
  }
  // A k-way merge of the rings, best score first (ties by ring, then azimuth): candidates are tried
  // in the order of the sorted candidate list without generating or sorting all of them.
  struct Head {
    double score;
    std::size_t ring;
    int azimuth;
    bool operator>(const Head& h) const { return std::tie(score, ring, azimuth) > std::tie(h.score, h.ring, h.azimuth); }
  };
  std::vector<Head> heap;
  auto push = [&](std::size_t r) {
    if (rings[r].done()) return;
    const int a = rings[r].peekIndex();
    heap.push_back({rings[r].candidate(a).score, r, a});
    std::push_heap(heap.begin(), heap.end(), std::greater<>());
  };
  for (std::size_t r = 0; r < rings.size(); ++r) push(r);
  std::size_t n = 0;
  bool found = false;
  while (!heap.empty()) {
    std::pop_heap(heap.begin(), heap.end(), std::greater<>());
    const Head h = heap.back();
    heap.pop_back();
    rings[h.ring].advance();
    push(h.ring);
    ++n;
    const ViewpointCandidate c = rings[h.ring].candidate(h.azimuth);
    if (!free.isFree(c.position, o.clearance) || !free.segmentFree(c.position, cluster.centre, kSegmentTail)) continue;
    const Vec3 dir = (cluster.centre - c.position).normalized();
    out.cluster = cluster.id;
    out.super_viewpoint = formats::kNoId;
    out.position = c.position;
    out.direction = {float(dir.x()), float(dir.y()), float(dir.z())};
    out.angle_error = float(c.angle_error);
    out.distance = float(c.distance);
    found = true;
    break;
  }
  if (tried) *tried += n;
  return found;
}

std::vector<formats::SuperViewpointRecord> groupSuperViewpoints(std::vector<formats::ViewpointRecord>& viewpoints,
                                                                const std::vector<formats::ClusterRecord>& clusters,
                                                                double radius) {
  // Seeds are taken in order of (position, cluster): the result does not depend on the viewpoints'
  // order. (Each robot regroups after every scan, so the copies below are kept compact: the sort
  // and the sphere tests run over them, not over the records.)
  struct Item {
    Vec3 p;
    std::uint32_t cluster, index;  // index: into `viewpoints` (breaks ties of invalid duplicate records)
    float area;
    bool taken;
  };
  std::vector<Item> items(viewpoints.size());
  // The clusters' areas: one merge when the viewpoints run by cluster id (updateViewpoints keeps
  // them so), a bisection each otherwise.
  const bool by_cluster = std::is_sorted(viewpoints.begin(), viewpoints.end(), [](const auto& a, const auto& b) { return a.cluster < b.cluster; });
  std::size_t c = 0;
  for (std::size_t i = 0; i < viewpoints.size(); ++i) {
    const std::uint32_t id = viewpoints[i].cluster;
    if (by_cluster) {
      while (c < clusters.size() && clusters[c].id < id) ++c;
    } else {
      c = formats::clusterIndex(clusters, id);
    }
    items[i] = Item{viewpoints[i].position, id, std::uint32_t(i), c < clusters.size() && clusters[c].id == id ? clusters[c].area : 0.f, false};
    viewpoints[i].super_viewpoint = formats::kNoId;
  }
  std::sort(items.begin(), items.end(), [](const Item& a, const Item& b) {
    return std::tie(a.p.x(), a.p.y(), a.p.z(), a.cluster, a.index) < std::tie(b.p.x(), b.p.y(), b.p.z(), b.cluster, b.index);
  });
  // Columns of cells `radius` wide in x and y, all heights: the viewpoints within radius of a seed
  // lie in the 3 x 3 columns around the seed's. Sorted by (column x, column y, rank), three of those
  // columns lie side by side, one stretch of the array for each x.
  const double cell = std::max(radius, 1e-3);
  struct Column {
    std::int64_t x, y;
    std::size_t rank;  // place in `items`
    bool operator<(const Column& e) const { return std::tie(x, y, rank) < std::tie(e.x, e.y, e.rank); }
  };
  std::vector<Column> columns(items.size());
  for (std::size_t i = 0; i < items.size(); ++i)
    columns[i] = Column{std::int64_t(std::floor(items[i].p.x() / cell)), std::int64_t(std::floor(items[i].p.y() / cell)), i};
  std::sort(columns.begin(), columns.end());
  std::vector<std::size_t> column_of(items.size());
  for (std::size_t e = 0; e < columns.size(); ++e) column_of[columns[e].rank] = e;
  std::vector<formats::SuperViewpointRecord> out;
  std::vector<std::size_t> members;
  for (std::size_t i = 0; i < items.size(); ++i) {
    if (items[i].taken) continue;
    formats::SuperViewpointRecord s;
    s.id = std::uint32_t(out.size());
    s.position = items[i].p;
    s.direction = viewpoints[items[i].index].direction;
    const Column& k = columns[column_of[i]];
    members.clear();
    for (std::int64_t dx = -1; dx <= 1; ++dx)
      for (auto e = std::lower_bound(columns.begin(), columns.end(), Column{k.x + dx, k.y - 1, 0});
           e != columns.end() && e->x == k.x + dx && e->y <= k.y + 1; ++e)
        if (!items[e->rank].taken && (items[e->rank].p - s.position).norm() <= radius) members.push_back(e->rank);
    // In rank order, so that the area adds up the same way whatever the grid.
    std::sort(members.begin(), members.end());
    for (std::size_t m : members) {
      items[m].taken = true;
      viewpoints[items[m].index].super_viewpoint = s.id;
      ++s.clusters;
      s.area += items[m].area;
    }
    out.push_back(s);
  }
  return out;
}

}  // namespace mmm::sfi
