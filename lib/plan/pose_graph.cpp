#include "plan/pose_graph.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <queue>
#include <stdexcept>
#include <unordered_map>

#include "frontier/environment_library.hpp"
#include "plan/routing.hpp"

namespace mmm::plan {

// A search's whole state (dense over the graph's nodes): what a fresh search leaves. A node lies
// within the search's reach exactly when the search expanded it.
struct PoseGraph::KeptSearch {
  Attach attach;
  double reach = 0;
  std::size_t checked = 0;          // the search is the fresh one over polytopes [0, checked)
  std::vector<double> dist;
  std::vector<std::int64_t> prev;
  std::uint64_t used = 0;
};

// What a kept graph remembers per point (its coordinates' bits) between calls of lengths().
struct PoseGraph::Kept {
  using Key = std::array<std::uint64_t, 3>;
  struct Hash {
    std::size_t operator()(const Key& k) const { return std::size_t((k[0] * 0x9E3779B97F4A7C15ull ^ k[1]) * 0xC2B2AE3D27D4EB4Full ^ k[2]); }
  };
  static Key key(const Vec3& p) { return {std::bit_cast<std::uint64_t>(p.x()), std::bit_cast<std::uint64_t>(p.y()), std::bit_cast<std::uint64_t>(p.z())}; }
  struct Hits {
    std::size_t checked = 0;  // polytopes [0, checked) asked
    std::vector<std::pair<double, std::size_t>> hits;
    std::uint64_t used = 0;
  };
  std::unordered_map<Key, Hits, Hash> hits;
  std::unordered_map<Key, KeptSearch, Hash> searches;
  std::uint64_t call = 0;  // lengths() calls so far
  std::size_t reused = 0, repaired = 0;
  // Forgets what the last call did not use.
  void newCall() {
    ++call;
    std::erase_if(hits, [&](const auto& e) { return e.second.used + 1 < call; });
    std::erase_if(searches, [&](const auto& e) { return e.second.used + 1 < call; });
  }
};

namespace {

// One step of a search: node u, at distance du, offers node j the distance du + w. Returns whether
// j's distance fell (j is then to be queued). The result of a search is a function of the graph
// alone, whatever the order of its steps: a node's distance is the least of its seed (the point's
// distance, when its polytope contains the point) and of its expanded neighbours' distances plus the
// edge, its predecessor the seed when that is not beaten, else the neighbour giving the least, ties
// going to the least (distance, index). (Dijkstra's queue pops in that order, so the rule gives what
// the first strict improvement gives.) A repaired search relies on it. Every edge is at least
// kShortestEdge, so a neighbour giving the least is strictly nearer than j: predecessors form a tree.
inline bool step(std::vector<double>& dist, std::vector<std::int64_t>& prev, std::uint32_t u, double du, std::uint32_t j, double w) {
  const double v = du + w;
  if (v < dist[j]) {
    dist[j] = v;
    prev[j] = u;
    return true;
  }
  if (v == dist[j] && prev[j] >= 0) {
    const auto q = std::size_t(prev[j]);
    if (du < dist[q] || (du == dist[q] && u < q)) prev[j] = u;
  }
  return false;
}

}  // namespace

bool runsAlong(const Vec3& a, const Vec3& b, const BlockedLeg& leg) {
  const Vec3 d = b - a;
  const double dd = d.squaredNorm();
  auto near = [&](const Vec3& p) {
    const double s = dd > 0 ? std::clamp((p - a).dot(d) / dd, 0.0, 1.0) : 0.0;
    return (a + s * d - p).norm() <= kBlockedTolerance;
  };
  return near(leg.at) && near(leg.toward);
}

bool PoseGraph::cut(const Vec3& a, const Vec3& b) const {
  // (No legs, no work: the common case, on every edge and join.)
  return std::any_of(blocked_.begin(), blocked_.end(), [&](const BlockedLeg& l) { return runsAlong(a, b, l); });
}

PoseGraph::PoseGraph(const frontier::EnvironmentLibrary& lib) : PoseGraph(lib, nullptr) {}
PoseGraph::PoseGraph(const frontier::EnvironmentLibrary& lib, const PoseGraph* previous) : PoseGraph(lib, previous, {}) {}
PoseGraph::~PoseGraph() = default;

void PoseGraph::addNode(const formats::PolytopeRecord& r) {
  origins_.push_back(r.origin);
  double reach = 0;
  for (auto q : r.range) reach = std::max(reach, double(q) * r.quantum);
  radius_.push_back(reach);
  keys_.push_back(formats::polytopeKey(r.robot, r.sequence));
}

bool PoseGraph::joined(std::size_t lo, std::size_t hi, double& d) const {
  // At least kShortestEdge: an edge of length 0 (robots scanning where another scanned, as Rooker's
  // convoy does) would let step()'s ties make predecessors of each other (three polytopes at one
  // origin suffice), and tracing such a tree never ends. With every edge longer than the rounding
  // of any sum, a predecessor is always strictly nearer.
  d = std::max((origins_[lo] - origins_[hi]).norm(), kShortestEdge);
  return ((d <= radius_[lo] && lib_.polytopeContains(lo, origins_[hi])) || (d <= radius_[hi] && lib_.polytopeContains(hi, origins_[lo]))) &&
         !cut(origins_[lo], origins_[hi]);
}

PoseGraph::PoseGraph(const frontier::EnvironmentLibrary& lib, const PoseGraph* previous, std::vector<BlockedLeg> blocked)
    : lib_(lib), blocked_(std::move(blocked)) {
  // Edges are reused only from a graph cut by no leg that this one lacks: an edge cut there and not
  // here would be missing.
  if (previous && !std::all_of(previous->blocked_.begin(), previous->blocked_.end(), [&](const BlockedLeg& l) {
        return std::find(blocked_.begin(), blocked_.end(), l) != blocked_.end();
      }))
    previous = nullptr;
  const std::size_t n = lib.size();
  origins_.reserve(n);
  radius_.reserve(n);
  keys_.reserve(n);
  for (std::size_t i = 0; i < n; ++i) addNode(lib.record(i));
  adjacent_.assign(n, {});
  // old[i]: polytope i's index in `previous`, or -1 when it is new (or not the same polytope).
  std::vector<std::int64_t> old(n, -1);
  if (previous) {
    std::unordered_map<std::uint64_t, std::uint32_t> at;
    at.reserve(previous->keys_.size());
    for (std::uint32_t k = 0; k < previous->keys_.size(); ++k) at.emplace(previous->keys_[k], k);
    std::vector<std::int64_t> now(previous->keys_.size(), -1);
    for (std::size_t i = 0; i < n; ++i) {
      const auto it = at.find(keys_[i]);
      if (it == at.end() || previous->origins_[it->second] != origins_[i] || previous->radius_[it->second] != radius_[i]) continue;
      old[i] = it->second;
      now[it->second] = std::int64_t(i);
    }
    for (std::size_t i = 0; i < n; ++i) {
      if (old[i] < 0) continue;
      for (const auto& [k, d] : previous->adjacent_[std::size_t(old[i])])
        if (now[k] >= 0 && !cut(origins_[i], origins_[std::size_t(now[k])]))
          adjacent_[i].push_back({std::uint32_t(now[k]), d});
    }
  }
  // The pairs with a new polytope: each new one against every old one and the new ones after it,
  // in ascending order (without `previous`, the plain i < j loop).
  std::vector<std::uint8_t> touched(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    if (old[i] >= 0) continue;
    for (std::size_t j = 0; j < n; ++j) {
      if (j == i || (j < i && old[j] < 0)) continue;
      const std::size_t lo = std::min(i, j), hi = std::max(i, j);
      double d;
      if (!joined(lo, hi, d)) continue;
      adjacent_[lo].push_back({std::uint32_t(hi), d});
      adjacent_[hi].push_back({std::uint32_t(lo), d});
      touched[lo] = touched[hi] = 1;
    }
  }
  // A fresh build lists each polytope's neighbours in ascending order; so must this one (Dijkstra's
  // ties, and so the paths, depend on it).
  for (std::size_t i = 0; i < n; ++i)
    if (previous && (touched[i] || !std::is_sorted(adjacent_[i].begin(), adjacent_[i].end())))
      std::sort(adjacent_[i].begin(), adjacent_[i].end());
}

bool PoseGraph::extend(const frontier::EnvironmentLibrary& lib) {
  const std::size_t old = origins_.size(), n = lib.size();
  if (&lib != &lib_ || n < old) return false;
  for (std::size_t i = 0; i < old; ++i) {
    const auto& r = lib.record(i);
    if (keys_[i] != formats::polytopeKey(r.robot, r.sequence) || r.origin != origins_[i]) return false;
  }
  for (std::size_t i = old; i < n; ++i) addNode(lib.record(i));
  adjacent_.resize(n);
  // Pair (j, i) for each new i and every j before it: i is the largest index in j's list so far.
  for (std::size_t i = old; i < n; ++i)
    for (std::size_t j = 0; j < i; ++j) {
      double d;
      if (!joined(j, i, d)) continue;
      adjacent_[j].push_back({std::uint32_t(i), d});
      adjacent_[i].push_back({std::uint32_t(j), d});
    }
  return true;
}

const PoseGraph& PoseGraphCache::update(const frontier::EnvironmentLibrary& lib, const std::vector<BlockedLeg>& blocked) {
  if (!graph_ || graph_->blocked_ != blocked || !graph_->extend(lib)) {
    graph_ = std::make_unique<PoseGraph>(lib, graph_.get(), blocked);
    graph_->kept_ = std::make_unique<PoseGraph::Kept>();
  }
  return *graph_;
}

std::size_t PoseGraph::searchesReused() const { return kept_ ? kept_->reused : 0; }
std::size_t PoseGraph::searchesRepaired() const { return kept_ ? kept_->repaired : 0; }

std::size_t PoseGraph::edges() const {
  std::size_t e = 0;
  for (const auto& a : adjacent_) e += a.size();
  return e / 2;
}

PoseGraph::Attach PoseGraph::hitsAt(const Vec3& p, std::size_t from, bool all) const {
  Attach hits;
  // (The library's k-d tree gives a superset of the polytopes within reach; the test below is the
  // exact one, so the answer is the one a scan of every polytope gives.)
  for (const std::size_t i : lib_.polytopesNear(p, 1e-6)) {
    if (i < from || i >= origins_.size()) continue;  // (asked before; added to the library after this graph was built)
    const double d = (p - origins_[i]).norm();
    if (d <= radius_[i] + 1e-9 && lib_.polytopeContains(i, p) && (all || !cut(p, origins_[i]))) hits.push_back({d, i});
  }
  std::sort(hits.begin(), hits.end());
  return hits;
}

std::vector<std::size_t> PoseGraph::containing(const Vec3& p) const {
  std::vector<std::size_t> out;
  for (const auto& h : hitsAt(p, 0, true)) out.push_back(h.second);
  return out;
}

PoseGraph::Attach PoseGraph::attached(const Vec3& p) const {
  if (!kept_) return hitsAt(p, 0);
  auto& e = kept_->hits[Kept::key(p)];
  if (e.checked < origins_.size()) {
    const auto more = hitsAt(p, e.checked);
    const auto mid = e.hits.insert(e.hits.end(), more.begin(), more.end());
    std::inplace_merge(e.hits.begin(), mid, e.hits.end());
    e.checked = origins_.size();
  }
  e.used = kept_->call;
  return e.hits;
}

PoseGraph::SearchView PoseGraph::searchKept(const Vec3& p, const Attach& attach, double reach,
                                            std::vector<double>& dist, std::vector<std::int64_t>& prev) const {
  if (!kept_) {
    search(attach, reach, dist, prev);
    return {&dist, &prev};
  }
  auto& e = kept_->searches[Kept::key(p)];
  e.used = kept_->call;
  if (e.checked > 0 && e.reach == reach) {
    if (e.checked == origins_.size() && e.attach == attach) {
      ++kept_->reused;
      return {&e.dist, &e.prev};
    }
    if (repair(e, attach)) {
      ++kept_->reused;
      ++kept_->repaired;
      return {&e.dist, &e.prev};
    }
  }
  search(attach, reach, e.dist, e.prev);
  e.attach = attach;
  e.reach = reach;
  e.checked = origins_.size();
  return {&e.dist, &e.prev};
}

// The polytopes added since a search (each with its edges: an extended graph gains no edge between
// two old polytopes) only shorten its distances. A search's final state is a function of the graph
// alone (step()'s rule), so the distances that shorten are found by a Dijkstra from the new polytopes
// alone, by the same rule, and the result is the fresh search's, bit for bit.
bool PoseGraph::repair(KeptSearch& e, const Attach& attach) const {
  const std::size_t n = origins_.size(), old = e.checked;
  if (old > n) return false;
  // The point's containing polytopes: the old ones, then only polytopes new since.
  std::size_t k = 0;
  for (const auto& h : attach) {
    if (h.second >= old) continue;
    if (k == e.attach.size() || e.attach[k] != h) return false;
    ++k;
  }
  if (k != e.attach.size()) return false;
  e.dist.resize(n, kUnreachable);
  e.prev.resize(n, -2);
  Queue queue;
  for (const auto& [d, i] : attach)
    if (i >= old) {
      e.dist[i] = d;
      e.prev[i] = -1;
      queue.push({d, std::uint32_t(i)});
    }
  // The old expanded nodes' steps into the new polytopes (their steps among themselves are done).
  for (std::size_t v = old; v < n; ++v)
    for (const auto& [u, w] : adjacent_[v])
      if (u < old && e.dist[u] <= e.reach && step(e.dist, e.prev, u, e.dist[u], std::uint32_t(v), w)) queue.push({e.dist[v], std::uint32_t(v)});
  settle(queue, e.reach, e.dist, e.prev);
  e.attach = attach;
  e.checked = n;
  return true;
}

void PoseGraph::search(const Attach& attach, double reach, std::vector<double>& dist,
                       std::vector<std::int64_t>& prev) const {
  dist.assign(origins_.size(), kUnreachable);
  prev.assign(origins_.size(), -2);
  Queue queue;
  for (const auto& [d, i] : attach) {
    dist[i] = d;
    prev[i] = -1;
    queue.push({d, std::uint32_t(i)});
  }
  settle(queue, reach, dist, prev);
}

void PoseGraph::settle(Queue& queue, double reach, std::vector<double>& dist, std::vector<std::int64_t>& prev) const {
  while (!queue.empty()) {
    const auto [d, i] = queue.top();
    queue.pop();
    if (d > dist[i]) continue;
    if (d > reach) break;  // the rest is farther: left to the detours through the hubs
    for (const auto& [j, w] : adjacent_[i])
      if (step(dist, prev, i, d, j, w)) queue.push({dist[j], j});
  }
}

double PoseGraph::reach(const Attach& attach, const std::vector<double>& dist, std::int64_t& via) const {
  double best = kUnreachable;
  via = -1;
  for (const auto& [d, i] : attach) {
    const double total = dist[i] + d;
    if (total < best) best = total, via = std::int64_t(i);
  }
  return best;
}

std::vector<Vec3> PoseGraph::trace(const Vec3& from, const Vec3& to, std::int64_t via, const std::vector<std::int64_t>& prev) const {
  std::vector<Vec3> line = {to};
  for (std::int64_t i = via; i >= 0; i = prev[std::size_t(i)]) {
    // A path visits each polytope once: more would be a cycle in the tree (a defect; see joined).
    if (line.size() > origins_.size() + 1) throw std::logic_error("pose graph: a cycle in a search's predecessors");
    line.push_back(origins_[std::size_t(i)]);
  }
  line.push_back(from);
  std::reverse(line.begin(), line.end());
  return line;
}

std::vector<PosePath> PoseGraph::pathsFrom(const Vec3& source, const std::vector<Vec3>& targets) const {
  std::vector<PosePath> out(targets.size());
  const auto attach = hitsAt(source, 0);
  std::vector<double> dist;
  std::vector<std::int64_t> prev;
  search(attach, kNoRadius, dist, prev);
  for (std::size_t b = 0; b < targets.size(); ++b) {
    std::int64_t via = -1;
    out[b].length = attach.empty() ? kUnreachable : reach(hitsAt(targets[b], 0), dist, via);
    if (out[b].length != kUnreachable) out[b].polyline = trace(source, targets[b], via, prev);
  }
  return out;
}

std::vector<double> PoseGraph::lengths(const std::vector<Vec3>& points, PosePaths* paths, std::size_t hubs, double radius) const {
  hubs = std::min(hubs, points.size());
  const std::size_t n = points.size();
  if (kept_) kept_->newCall();
  std::vector<Attach> attach(n);
  for (std::size_t a = 0; a < n; ++a) attach[a] = attached(points[a]);
  std::vector<double> out(n * n, kUnreachable);
  std::vector<std::int32_t> how(paths ? n * n : 0, -1);
  std::vector<double> dist;
  std::vector<std::int64_t> prev;
  // The hubs' whole searches, kept for tracing when there are few hubs (the detours go through them).
  std::vector<std::vector<std::int64_t>> trees(paths ? n : 0);
  for (std::size_t a = 0; a < n; ++a) {
    out[a * n + a] = 0;
    if (attach[a].empty()) continue;
    const SearchView s = searchKept(points[a], attach[a], a < hubs ? kNoRadius : radius, dist, prev);
    if (paths && a < hubs && hubs < n) trees[a] = *s.prev;
    for (std::size_t b = a + 1; b < n; ++b) {
      std::int64_t via;
      const double best = reach(attach[b], *s.dist, via);
      out[a * n + b] = out[b * n + a] = best;
      if (paths && best != kUnreachable) how[a * n + b] = std::int32_t(via);
    }
  }
  // Pairs the bounded searches did not join: through the best hub.
  if (hubs < n && radius < kNoRadius)
    for (std::size_t a = hubs; a < n; ++a)
      for (std::size_t b = a + 1; b < n; ++b) {
        // (A pair the bounded search reached keeps its path unless a detour is shorter: the search
        // stopped early, so its lengths are real paths but not always the shortest.)
        double best = out[a * n + b];
        std::size_t via = hubs;
        for (std::size_t h = 0; h < hubs; ++h)
          if (out[a * n + h] + out[h * n + b] < best) best = out[a * n + h] + out[h * n + b], via = h;
        if (via == hubs) continue;
        out[a * n + b] = out[b * n + a] = best;
        if (paths) how[a * n + b] = -2 - std::int32_t(via);
      }
  if (paths) {
    *paths = PosePaths();
    paths->graph_ = this;
    paths->points_ = points;
    paths->attach_ = std::move(attach);
    paths->lengths_ = out;
    paths->hubs_ = hubs;
    paths->radius_ = radius;
    paths->how_ = std::move(how);
    paths->trees_ = std::move(trees);
  }
  return out;
}

std::vector<Vec3> PosePaths::polyline(std::size_t a, std::size_t b) const {
  const std::size_t n = points_.size();
  if (a == b) return {points_[a]};
  if (lengths_[a * n + b] == kUnreachable) return {};
  auto line = forward(std::min(a, b), std::max(a, b));
  if (a > b) std::reverse(line.begin(), line.end());
  return line;
}

std::vector<Vec3> PosePaths::forward(std::size_t lo, std::size_t hi) const {
  const std::size_t n = points_.size();
  const std::int32_t how = how_[lo * n + hi];
  if (how <= -2) {
    // The detour: lo back to the hub, then the hub on to hi (the joint once).
    const auto h = std::size_t(-2 - how);
    auto line = forward(h, lo);
    std::reverse(line.begin(), line.end());
    const auto rest = forward(h, hi);
    line.insert(line.end(), rest.begin() + 1, rest.end());
    return line;
  }
  auto& prev = trees_[lo];
  if (prev.empty()) {
    std::vector<double> dist;
    std::vector<std::int64_t> own;
    prev = *graph_->searchKept(points_[lo], attach_[lo], lo < hubs_ ? PoseGraph::kNoRadius : radius_, dist, own).prev;
  }
  return graph_->trace(points_[lo], points_[hi], how, prev);
}

}  // namespace mmm::plan
