#pragma once
// The Environment Library of one robot (paper Fig. 2, III-B): the star-convex polytopes it holds,
// from itself and from others, its live frontier facets, and a version vector of what it holds from
// which robot. Adding a polytope deletes the old frontiers whose centre lies in its seen space and
// the new frontiers whose centre lies in the seen space of any polytope already held (DESIGN.md
// section 4, with seen spaces for polytopes: README, "mmm-frontier"), so the live set is: every facet
// the frontier rule keeps, of every polytope, whose centre lies in no other polytope's seen space.
// That set does not depend on the order polytopes arrive in.
//
// Point queries go through each polytope's MeshTable: the polytopes tried are those whose surface
// passes through the query's cell of a 1 m grid (a cell inside a polytope, away from its surface,
// answers at once; a cell asked often is refined into 12.5 cm sub-cells, most of which then answer
// at once too), or, for polytopes not yet in the grid, those found by a k-d tree over polytope
// origins within their own maximum radius. Polytopes read from a file are rebuilt (hull, MeshTable,
// grid) only when a query first needs them; deletion finds the polytopes whose frontiers a new
// polytope can reach by the same k-d tree.
//
// Deletion asks about the space each polytope saw (freespace::seenPolytope: its obstacle rays
// lengthened by the rule's seen_margin, the margin mmm-star stops them short by), not the polytope
// itself: a frontier is live when its centre lies in no other polytope's seen space. Free-space
// queries (contains(), viewpoints, paths) ask about the polytopes.
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "core/geometry.hpp"
#include "formats/records.hpp"
#include "freespace/star_convex_polytope.hpp"
#include "frontier/frontier_rule.hpp"
#include "frontier/mesh_table.hpp"

namespace mmm::frontier {

using FrontierFacet = formats::FrontierRecord;

// What one add() did.
struct AddResult {
  bool duplicate = false;          // (robot, sequence) already held: nothing changed
  std::size_t facets = 0;          // facets of the new polytope
  std::size_t candidates = 0;      // of those, kept by the frontier rule
  std::size_t added = 0;           // of those, outside every polytope already held: now live
  std::size_t deleted = 0;         // old live frontiers the new polytope covers
};

// A polytope and its MeshTable as a library holds them: immutable once built, so libraries holding
// the same polytope (robots that met) can share them.
struct BuiltPolytope {
  std::shared_ptr<const freespace::StarConvexPolytope> polytope;
  std::shared_ptr<const MeshTable> table;
  // Its seen space for the margin `seen_margin` (shared only between libraries with that margin).
  std::shared_ptr<const freespace::StarConvexPolytope> seen;
  std::shared_ptr<const MeshTable> seen_table;
  double seen_margin = 0;
};

class EnvironmentLibrary {
 public:
  // An empty library of robot `owner` with the exploration region `region` (none: unbounded).
  explicit EnvironmentLibrary(std::uint32_t owner = 0, std::optional<Box3> region = std::nullopt, FrontierRule rule = {});
  ~EnvironmentLibrary();
  EnvironmentLibrary(EnvironmentLibrary&&) noexcept;
  EnvironmentLibrary& operator=(EnvironmentLibrary&&) noexcept;

  // From a decoded library file. Its frontier records are taken as they are (the file's CRCs vouch
  // for them; each is checked against its facet when that polytope is first rebuilt); a file
  // without a FRNT chunk (format 1.0) has its frontiers computed from the polytopes.
  static EnvironmentLibrary fromFile(formats::LibraryFile file, const std::string& name, FrontierRule rule = {});
  // The canonical file: polytopes and frontiers sorted by (robot, sequence[, facet]), so the same
  // content gives the same bytes whatever the order it was built in.
  formats::LibraryFile toFile() const;

  // Adds one polytope (rebuilt from its record). Throws DataError (naming `source`) for a
  // degenerate record, leaving the library as it was. `built`, when given and built from an equal
  // record (another library's: every reader rebuilds a record bit for bit), is shared instead.
  AddResult add(const formats::PolytopeRecord& record, const std::string& source = "<polytope>", const BuiltPolytope& built = {});
  // Adds a polytope already built (the simulator has it at hand).
  AddResult add(freespace::StarConvexPolytope polytope, const std::string& source = "<polytope>");

  // Raises the version vector to at least `v` entry by entry (a merge: what the peers had accounted for).
  void raiseVersions(const formats::VersionVector& v);

  // Whether x lies inside any polytope of the library (by the MeshTable test), ignoring the
  // polytope (robot, sequence) `except` when given. Const but not safe to call from two threads at
  // once: a query may rebuild a polytope read from a file or refine a cell of the cache.
  bool contains(const Vec3& x, std::optional<std::pair<std::uint32_t, std::uint32_t>> except = std::nullopt) const;
  // The same by brute force: every tetrahedron of every polytope (the reference for tests).
  bool containsByBruteForce(const Vec3& x, std::optional<std::pair<std::uint32_t, std::uint32_t>> except = std::nullopt) const;
  // Whether x lies in the seen space of any polytope other than `except` (the deletion test).
  bool seenContains(const Vec3& x, std::optional<std::pair<std::uint32_t, std::uint32_t>> except = std::nullopt) const;

  std::uint32_t owner() const { return owner_; }
  const std::optional<Box3>& region() const { return rule_.region; }
  const FrontierRule& rule() const { return rule_; }
  const formats::VersionVector& versions() const { return versions_; }
  // The voxel grid of the owner's map (VGRD), kept from file to file for the packets it sends; none
  // when unknown.
  const std::optional<formats::VoxelFaces>& voxels() const { return voxels_; }
  void setVoxels(std::optional<formats::VoxelFaces> v) { voxels_ = std::move(v); }
  std::size_t size() const { return entries_.size(); }
  std::size_t frontierCount() const;
  // Live frontier facets in canonical order.
  std::vector<FrontierFacet> frontiers() const;
  bool holds(std::uint32_t robot, std::uint32_t sequence) const { return entryOf(key(robot, sequence)) != nullptr; }

  // Cells of the query cache refined into sub-cells so far (for tests and benchmarks).
  std::size_t refinedCells() const;

  // Whether x lies inside polytope i (its MeshTable: the deletion test).
  bool polytopeContains(std::size_t i, const Vec3& x) const;
  // Indices (in no particular order) of the polytopes whose origin lies within their own radius
  // plus `extra` of x: every polytope that can contain x, found by the k-d tree over origins.
  std::vector<std::size_t> polytopesNear(const Vec3& x, double extra) const;
  // Whether some polytope's origin lies within `radius` of x ((origin - x).norm() <= radius).
  bool originWithin(const Vec3& x, double radius) const;
  // Polytope i in the order added (or read); rebuilt on first use.
  const freespace::StarConvexPolytope& polytope(std::size_t i) const;
  // Its seen space (the deletion test's; rule().seen_margin).
  const freespace::StarConvexPolytope& seenPolytope(std::size_t i) const;
  // Polytope (robot, sequence) with its MeshTable when it is held and built already; empty otherwise
  // (never builds).
  BuiltPolytope builtPolytope(std::uint32_t robot, std::uint32_t sequence) const;
  const formats::PolytopeRecord& record(std::size_t i) const;
  // Indices of all polytopes in canonical (robot, sequence) order.
  std::vector<std::size_t> canonicalOrder() const;

 private:
  struct Entry;
  class OriginIndex;
  class CellCache;
  static std::uint64_t key(std::uint32_t robot, std::uint32_t sequence) { return formats::polytopeKey(robot, sequence); }
  // Where key k is or would go in index_; the entry of key k, or null.
  std::vector<std::pair<std::uint64_t, std::size_t>>::const_iterator slotOf(std::uint64_t k) const;
  const std::size_t* entryOf(std::uint64_t k) const;
  const Entry& built(std::size_t i) const;
  AddResult add(BuiltPolytope built, const std::string& source);
  // contains(x) without `except`; `learn`: let the query count toward refining its cell.
  bool inAny(const Vec3& x, bool learn) const;
  // Whether x lies in the seen space of a polytope other than index `skip` (or any, for SIZE_MAX).
  bool inAnySeen(const Vec3& x, std::size_t skip) const;
  // Polytopes whose own radius reaches x; calls visit(i) nearest-first until it returns true.
  template <class Visit>
  bool anyNear(const Vec3& x, double extra, Visit&& visit) const;

  std::uint32_t owner_ = 0;
  FrontierRule rule_;
  formats::VersionVector versions_;
  std::optional<formats::VoxelFaces> voxels_;
  std::vector<std::unique_ptr<Entry>> entries_;
  // (robot, sequence) -> entry, ascending by key: the canonical order, walked at every frontiers()
  // and toFile() (a std::map's nodes were a pointer chase per polytope).
  std::vector<std::pair<std::uint64_t, std::size_t>> index_;
  std::unique_ptr<OriginIndex> origins_;
  std::unique_ptr<CellCache> cells_;
  mutable std::size_t uncached_ = 0;  // polytopes read from a file whose mesh is not built yet
  double max_radius_ = 0;     // the largest polytope radius held
};

}  // namespace mmm::frontier
