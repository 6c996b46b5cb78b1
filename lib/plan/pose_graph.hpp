#pragma once
// The motion cost of a library (paper IV-B; DESIGN.md section 4, "Motion cost"): a graph over the
// polytopes' origins, certified free by star-convexity (the segment from a polytope's origin to any
// point inside it lies inside it): polytope i is joined to polytope j when j's origin lies inside i.
// A point (a robot, a super viewpoint) is joined to the origins of the polytopes that contain it.
// Shortest paths (Dijkstra) give lengths in metres and polylines through known free space.
#include <cstdint>
#include <cstddef>
#include <functional>
#include <memory>
#include <queue>
#include <vector>

#include "core/geometry.hpp"

namespace mmm::frontier { class EnvironmentLibrary; }
namespace mmm::formats { struct PolytopeRecord; }

namespace mmm::plan {

struct PosePath {
  double length = 0;            // metres; kUnreachable when there is no path
  std::vector<Vec3> polyline;   // from the start point to the end point, through polytope origins
};

class PoseGraph;

// A leg of its route on which the ground truth stopped a robot: standing at `at`, it could not move
// on toward `toward`, the route's next point. The library says the segment is free (a polytope may
// hold an obstacle within a voxel of its rays: the safety bound), so a graph that still joins the
// two gives the same way again, and the robot is stopped again where it stands, every step
// (DESIGN.md section 4, "Motion cost"; formats/PLANNING.md, "Blocked legs").
struct BlockedLeg {
  Vec3 at = Vec3::Zero(), toward = Vec3::Zero();
  bool operator==(const BlockedLeg&) const = default;
};

// Whether the segment [a, b] runs along `leg`: both of the leg's points lie within
// kBlockedTolerance of it (in either direction). A pose graph leaves out every edge, and every join of
// a point to a polytope's origin, that does.
bool runsAlong(const Vec3& a, const Vec3& b, const BlockedLeg& leg);
inline constexpr double kBlockedTolerance = 1e-3;  // metres

// What PoseGraph::lengths() keeps so that the polyline of any pair can be traced afterwards: per pair,
// the polytope through which the search from its first point entered its second, or the hub it
// detours by. A route uses a few of the n^2 pairs, so each is traced on demand (a search again from
// its first point, the same search, so the same tree) instead of every polyline built up front.
// Valid while the graph it came from is alive and unchanged.
class PosePaths {
 public:
  // The polyline from points[a] to points[b], through polytope origins (empty when there is no path).
  std::vector<Vec3> polyline(std::size_t a, std::size_t b) const;

 private:
  friend class PoseGraph;
  std::vector<Vec3> forward(std::size_t lo, std::size_t hi) const;  // lo < hi, reachable
  const PoseGraph* graph_ = nullptr;
  std::vector<Vec3> points_;
  std::vector<std::vector<std::pair<double, std::size_t>>> attach_;  // each point's PoseGraph::Attach
  std::vector<double> lengths_;
  std::size_t hubs_ = 0;
  double radius_ = 0;
  // [a * n + b], a < b: >= 0 the polytope the search from a reached b through; -1 none; <= -2 the
  // pair detours by hub -2 - code.
  std::vector<std::int32_t> how_;
  mutable std::vector<std::vector<std::int64_t>> trees_;  // the searches' predecessors, traced so far
};

class PoseGraph {
 public:
  // Builds the edges between polytopes (each polytope's origin tested against the polytopes whose
  // reach includes it).
  explicit PoseGraph(const frontier::EnvironmentLibrary& lib);
  ~PoseGraph();
  // The same graph, edge for edge and in the same order, reusing the edges of `previous`: a graph
  // of an earlier state of a library with many of the same polytopes (told apart by robot and
  // sequence, and checked by origin and reach). Only the pairs with a polytope new since are tested,
  // so a robot replanning after each scan pays for its new polytope, not for the whole library again.
  PoseGraph(const frontier::EnvironmentLibrary& lib, const PoseGraph* previous);
  // The graph without the edges and joins that run along any of `blocked` (runsAlong): what a robot
  // that found those legs blocked plans on. `previous` as above (its edges are reused and cut too,
  // unless it was cut by a leg not in `blocked`: then it is not used).
  PoseGraph(const frontier::EnvironmentLibrary& lib, const PoseGraph* previous, std::vector<BlockedLeg> blocked);

  // The polytopes containing `p` (indices in the library's order), nearest origin first (whether or
  // not a blocked leg cuts the point's join to them).
  std::vector<std::size_t> containing(const Vec3& p) const;
  // Shortest paths between every pair of `points`: lengths[a * n + b] and, when `paths` is given,
  // what traces the polyline of each pair (b -> a is the reverse of a -> b). A point inside no
  // polytope is unreachable from everything but itself.
  //
  // `hubs` and `radius` trade exactness for time on many points: the searches from points[0..hubs)
  // cover the whole graph, those from the other points stop `radius` metres out. A pair of non-hub
  // points farther apart than that is joined through the hub that gives the shortest detour (its
  // length and polyline are that detour's: an upper bound, and a real path). By default every
  // search is whole and every length exact.
  std::vector<double> lengths(const std::vector<Vec3>& points, PosePaths* paths = nullptr, std::size_t hubs = SIZE_MAX,
                              double radius = kNoRadius) const;
  static constexpr double kNoRadius = 1e300;
  // The shortest edge: two origins closer than this (one micrometre) are joined at this length, so
  // that every edge lengthens a path in rounding and no search's predecessors form a cycle.
  static constexpr double kShortestEdge = 1e-6;
  // The shortest paths from `source` to each of `targets`, by one search (what a robot choosing one
  // target needs: the frontier-assignment baselines of mmm-sim).
  std::vector<PosePath> pathsFrom(const Vec3& source, const std::vector<Vec3>& targets) const;

  std::size_t polytopes() const { return origins_.size(); }
  // Searches of lengths() answered from memory so far (a graph a PoseGraphCache keeps; for tests and
  // benchmarks), and of those, the ones repaired for the polytopes added since.
  std::size_t searchesReused() const;
  std::size_t searchesRepaired() const;
  std::size_t edges() const;
  // Polytope i's neighbours (library indices, ascending) and the distances to their origins.
  const std::vector<std::pair<std::uint32_t, double>>& neighbours(std::size_t i) const { return adjacent_[i]; }

 private:
  // A point's polytopes: (distance from the point to the origin, polytope index) of every polytope
  // containing it, nearest first.
  using Attach = std::vector<std::pair<double, std::size_t>>;
  // Dijkstra from a point (joined to the polytopes `attach`) over the origins, stopping `reach` metres
  // out; prev[i] = -1: origin i is joined to the point directly, -2: not reached.
  void search(const Attach& attach, double reach, std::vector<double>& dist, std::vector<std::int64_t>& prev) const;
  // Dijkstra's loop, shared by search() and repair(): pops `queue` and steps from every node popped
  // within `reach`.
  using Queue = std::priority_queue<std::pair<double, std::uint32_t>, std::vector<std::pair<double, std::uint32_t>>, std::greater<>>;
  void settle(Queue& queue, double reach, std::vector<double>& dist, std::vector<std::int64_t>& prev) const;
  // The shortest way on from a search to a point (attached to `attach`): its length, and in `via` the
  // polytope it leaves the graph from (-1: none).
  double reach(const Attach& attach, const std::vector<double>& dist, std::int64_t& via) const;
  // The polyline from `from` through the search tree `prev` back from polytope `via` to `to`.
  std::vector<Vec3> trace(const Vec3& from, const Vec3& to, std::int64_t via, const std::vector<std::int64_t>& prev) const;
  friend class PosePaths;

  // The polytopes containing p with their origins' distances, sorted (containing()'s order), less
  // those whose join to p a blocked leg cuts unless `all`.
  Attach hitsAt(const Vec3& p, std::size_t from, bool all = false) const;
  // Whether a blocked leg runs along [a, b].
  bool cut(const Vec3& a, const Vec3& b) const;
  // containing(p) for lengths(): remembered per point when searches are kept, and then only the
  // polytopes added since are asked.
  Attach attached(const Vec3& p) const;
  // search(), remembered per point when searches are kept (the super viewpoints' and the meeting
  // point's: most of them far from the polytopes a scan adds). A remembered search is repaired for
  // the polytopes added since (repair()): the same distances and predecessors as a fresh search, at
  // the cost of the nodes whose distance shortens. Returns the kept arrays, or `dist` and `prev`
  // filled by a fresh search (size polytopes() each).
  struct SearchView {
    const std::vector<double>* dist;
    const std::vector<std::int64_t>* prev;
  };
  SearchView searchKept(const Vec3& p, const Attach& attach, double reach, std::vector<double>& dist,
                        std::vector<std::int64_t>& prev) const;
  struct KeptSearch;
  // False, and nothing done, when the search cannot be repaired (the point's containing polytopes
  // changed other than by new ones): `e` is then to be searched afresh.
  bool repair(KeptSearch& e, const Attach& attach) const;
  struct Kept;
  mutable std::unique_ptr<Kept> kept_;  // null unless a PoseGraphCache keeps this graph

  void addNode(const formats::PolytopeRecord& r);
  // Whether polytopes lo < hi are joined; (lo, hi) in this order keeps the arithmetic of every build the same.
  bool joined(std::size_t lo, std::size_t hi, double& d) const;
  // The same library object, grown at its end since this graph was built: takes the new polytopes
  // in place (the new ones' neighbours come last in every list, as in a fresh build). False, and
  // nothing changed, when `lib` is another object or its first polytopes are not this graph's.
  bool extend(const frontier::EnvironmentLibrary& lib);
  friend class PoseGraphCache;

  const frontier::EnvironmentLibrary& lib_;
  std::vector<BlockedLeg> blocked_;
  std::vector<Vec3> origins_;
  std::vector<double> radius_;
  std::vector<std::uint64_t> keys_;  // robot << 32 | sequence
  std::vector<std::vector<std::pair<std::uint32_t, double>>> adjacent_;
};

// The pose graph of a library kept between plans (a robot's own, which grows by a polytope a scan):
// update() extends the last one in place, or rebuilds it from the last one testing only the pairs
// with a new polytope. The graph it keeps also remembers, between plans, which polytopes hold each
// point and the bounded searches from the points (lengths() with hubs), reusing each while it is
// still what a fresh search gives: the same answers, at the cost of the memory they take (those
// of points not asked in the last plan are forgotten). `blocked`: the legs the robot found blocked so
// far; when they change the graph is built again (reusing the last one's edges) and what it
// remembered is forgotten. Not thread-safe.
class PoseGraphCache {
 public:
  const PoseGraph& update(const frontier::EnvironmentLibrary& lib, const std::vector<BlockedLeg>& blocked = {});

 private:
  std::unique_ptr<PoseGraph> graph_;
};

}  // namespace mmm::plan
