#include "frontier/environment_library.hpp"

#include <algorithm>
#include <cmath>
#include <unordered_map>
// nanoflann 1.4 trips GCC 12's -Wmaybe-uninitialized in its own bounding-box code.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <nanoflann.hpp>
#pragma GCC diagnostic pop

#include "core/error.hpp"

namespace mmm::frontier {

struct EnvironmentLibrary::Entry {
  formats::PolytopeRecord record;
  double max_radius = 0;  // as buildPolytope computes it, from the record alone
  std::string source;     // where it came from, for errors found when it is rebuilt
  // Null until first needed; once built, it is also in the CellCache.
  std::unique_ptr<freespace::StarConvexPolytope> polytope;
  std::unique_ptr<MeshTable> table;                         // reads *polytope
  std::vector<FrontierFacet> frontiers;                     // live, ascending facet index
  bool from_file = false;  // its frontier records came from a file: check them when rebuilt
};

// A cache over MeshTable for point queries: a grid of 1 m cells, each either certainly inside some
// polytope (none of that polytope's facets comes near the cell, and the cell's centre is inside)
// or listing the polytopes whose surface passes through it. A query looks up its cell, answers at
// once when the cell is certain, and otherwise asks only the listed polytopes' MeshTables; a cell
// that is not stored lies outside every polytope. Same answers as the MeshTables, exactly.
class EnvironmentLibrary::CellCache {
 public:
  static constexpr double kCell = 1.0, kCellZ = 1.0;  // metres (0.5 m in z measured no faster: BENCHMARKS.md)
  struct Cell {
    std::int32_t inside = -1;                 // a polytope containing the whole cell, or -1
    std::vector<const MeshTable*> boundary;   // tables of the polytopes whose facets touch the cell (when inside < 0), nearest origin first
  };
  const Cell* find(const Vec3& x) const {
    const auto it = index_.find(keyOf(x));
    return it == index_.end() ? nullptr : &cells_[it->second];
  }
  // Enters polytope `idx` (mesh `p`, table `t`).
  void add(std::uint32_t idx, const freespace::StarConvexPolytope& p, const MeshTable& t) {
    Box3 box;
    for (const auto& f : p.facets)
      for (auto v : f) box.extend(p.vertices[v]);
    const Key lo = keyOf(box.min - Vec3::Constant(1e-6)), hi = keyOf(box.max + Vec3::Constant(1e-6));
    const int nx = hi.x - lo.x + 1, ny = hi.y - lo.y + 1, nz = hi.z - lo.z + 1;
    std::vector<std::uint8_t> touched(std::size_t(nx) * ny * nz, 0);
    auto at = [&](int x, int y, int z) -> std::uint8_t& { return touched[(std::size_t(z - lo.z) * ny + (y - lo.y)) * nx + (x - lo.x)]; };
    // Cells a facet's bounding box (grown by 1 micrometre) meets: a superset of those its surface meets.
    for (const auto& f : p.facets) {
      Box3 fb;
      for (auto v : f) fb.extend(p.vertices[v]);
      const Key a = keyOf(fb.min - Vec3::Constant(1e-6)), b = keyOf(fb.max + Vec3::Constant(1e-6));
      for (int z = a.z; z <= b.z; ++z)
        for (int y = a.y; y <= b.y; ++y)
          for (int x = a.x; x <= b.x; ++x) at(x, y, z) = 1;
    }
    for (int z = lo.z; z <= hi.z; ++z)
      for (int y = lo.y; y <= hi.y; ++y)
        for (int x = lo.x; x <= hi.x; ++x) {
          const Key k{x, y, z};
          if (at(x, y, z)) {
            Cell& c = cell(k);
            if (c.inside >= 0) continue;
            // Nearest origin first: the polytope most likely to hold a point of the cell is asked first.
            const Vec3 centre((x + 0.5) * kCell, (y + 0.5) * kCell, (z + 0.5) * kCellZ);
            const double d = (p.origin - centre).squaredNorm();
            auto pos = c.boundary.end();
            while (pos != c.boundary.begin() && ((*(pos - 1))->origin() - centre).squaredNorm() > d) --pos;
            c.boundary.insert(pos, &t);
          } else if (t.contains(Vec3((x + 0.5) * kCell, (y + 0.5) * kCell, (z + 0.5) * kCellZ))) {
            // No facet near the cell and its centre inside: all of it is inside.
            Cell& c = cell(k);
            if (c.inside < 0) {
              c.inside = std::int32_t(idx);
              std::vector<const MeshTable*>().swap(c.boundary);
            }
          }
        }
  }

 private:
  struct Key {
    int x, y, z;
    bool operator==(const Key&) const = default;
  };
  struct Hash {
    std::size_t operator()(const Key& k) const {
      return std::size_t(k.x) * 73856093u ^ std::size_t(k.y) * 19349663u ^ std::size_t(k.z) * 83492791u;
    }
  };
  static Key keyOf(const Vec3& x) {
    return Key{int(std::floor(x.x() / kCell)), int(std::floor(x.y() / kCell)), int(std::floor(x.z() / kCellZ))};
  }
  Cell& cell(const Key& k) {
    const auto [it, fresh] = index_.try_emplace(k, std::uint32_t(cells_.size()));
    if (fresh) cells_.emplace_back();
    return cells_[it->second];
  }
  std::unordered_map<Key, std::uint32_t, Hash> index_;
  std::vector<Cell> cells_;
};

// A k-d tree over polytope origins (nanoflann's dynamic index: points are only ever added).
class EnvironmentLibrary::OriginIndex {
 public:
  struct Points {
    std::vector<Vec3> p;
    std::size_t kdtree_get_point_count() const { return p.size(); }
    double kdtree_get_pt(std::size_t i, std::size_t d) const { return p[i][d]; }
    template <class B>
    bool kdtree_get_bbox(B&) const { return false; }
  };
  using Tree = nanoflann::KDTreeSingleIndexDynamicAdaptor<nanoflann::L2_Simple_Adaptor<double, Points>, Points, 3>;

  OriginIndex() : tree_(3, points_, nanoflann::KDTreeSingleIndexAdaptorParams(8), std::size_t(1) << 24) {}
  void add(const Vec3& o) {
    points_.p.push_back(o);
    tree_.addPoints(points_.p.size() - 1, points_.p.size() - 1);
  }
  // Calls visit(i, squared distance) for the origins within `radius` of x until visit returns true.
  template <class Visit>
  bool search(const Vec3& x, double radius, Visit& visit) const {
    Collector<Visit> c{radius * radius, visit, false};
    const double q[3] = {x.x(), x.y(), x.z()};
    tree_.findNeighbors(c, q, nanoflann::SearchParams());
    return c.found;
  }

 private:
  // nanoflann's result-set concept, turned into a visitor that can stop the search.
  template <class Visit>
  struct Collector {
    using DistanceType = double;
    using IndexType = std::size_t;
    double worst;
    Visit& visit;
    bool found;
    std::size_t size() const { return 0; }
    bool full() const { return true; }
    double worstDist() const { return found ? -1.0 : worst; }
    bool addPoint(double dist, std::size_t i) {
      if (found) return false;
      if (visit(i, dist)) found = true;
      return !found;
    }
  };
  Points points_;
  Tree tree_;
};

EnvironmentLibrary::EnvironmentLibrary(std::uint32_t owner, std::optional<Box3> region, FrontierRule rule)
    : owner_(owner), rule_(std::move(rule)), origins_(std::make_unique<OriginIndex>()), cells_(std::make_unique<CellCache>()) {
  rule_.region = std::move(region);
}
EnvironmentLibrary::~EnvironmentLibrary() = default;
EnvironmentLibrary::EnvironmentLibrary(EnvironmentLibrary&&) noexcept = default;
EnvironmentLibrary& EnvironmentLibrary::operator=(EnvironmentLibrary&&) noexcept = default;

template <class Visit>
bool EnvironmentLibrary::anyNear(const Vec3& x, double extra, Visit&& visit) const {
  if (entries_.empty()) return false;
  auto filter = [&](std::size_t i, double d2) {
    const double reach = entries_[i]->max_radius + extra;
    return d2 <= reach * reach && visit(i);
  };
  return origins_->search(x, max_radius_ + extra, filter);
}

const EnvironmentLibrary::Entry& EnvironmentLibrary::built(std::size_t i) const {
  Entry& e = *entries_[i];
  if (!e.polytope) {
    auto p = std::make_unique<freespace::StarConvexPolytope>(freespace::buildPolytope(e.record, e.source));
    if (e.from_file) {
      for (const auto& f : e.frontiers) {
        bool ok = f.facet < p->facets.size();
        if (ok) {
          const auto& t = p->facets[f.facet];
          ok = (p->vertices[t[0]] + p->vertices[t[1]] + p->vertices[t[2]]) / 3.0 == f.centre;
        }
        if (!ok)
          throw DataError(e.source, "frontier (robot " + std::to_string(f.robot) + ", sequence " + std::to_string(f.sequence) +
                                        ", facet " + std::to_string(f.facet) + ") does not match its polytope's facets");
      }
    }
    e.table = std::make_unique<MeshTable>(*p);
    e.polytope = std::move(p);
    cells_->add(std::uint32_t(i), *e.polytope, *e.table);
    --uncached_;
  }
  return e;
}

const freespace::StarConvexPolytope& EnvironmentLibrary::polytope(std::size_t i) const { return *built(i).polytope; }
const formats::PolytopeRecord& EnvironmentLibrary::record(std::size_t i) const { return entries_[i]->record; }
bool EnvironmentLibrary::polytopeContains(std::size_t i, const Vec3& x) const { return built(i).table->contains(x); }

std::vector<std::size_t> EnvironmentLibrary::canonicalOrder() const {
  std::vector<std::size_t> out;
  out.reserve(index_.size());
  for (const auto& kv : index_) out.push_back(kv.second);
  return out;
}

std::size_t EnvironmentLibrary::frontierCount() const {
  std::size_t n = 0;
  for (const auto& e : entries_) n += e->frontiers.size();
  return n;
}

std::vector<FrontierFacet> EnvironmentLibrary::frontiers() const {
  std::vector<FrontierFacet> out;
  out.reserve(frontierCount());
  for (const auto i : canonicalOrder()) out.insert(out.end(), entries_[i]->frontiers.begin(), entries_[i]->frontiers.end());
  return out;
}

bool EnvironmentLibrary::contains(const Vec3& x, std::optional<std::pair<std::uint32_t, std::uint32_t>> except) const {
  if (except) {
    // Rare (recomputing a file's frontiers): straight through the k-d tree and the MeshTables.
    const std::uint64_t skip = key(except->first, except->second);
    return anyNear(x, 1e-6, [&](std::size_t i) {
      const Entry& e = *entries_[i];
      return key(e.record.robot, e.record.sequence) != skip && built(i).table->contains(x);
    });
  }
  // Polytopes read from a file and not rebuilt yet: those within reach are rebuilt (and cached) now.
  if (uncached_ > 0 && anyNear(x, 1e-6, [&](std::size_t i) { return !entries_[i]->polytope && built(i).table->contains(x); }))
    return true;
  const CellCache::Cell* c = cells_->find(x);
  if (!c) return false;
  if (c->inside >= 0) return true;
  for (const MeshTable* t : c->boundary)
    if (t->contains(x)) return true;
  return false;
}

bool EnvironmentLibrary::containsByBruteForce(const Vec3& x,
                                              std::optional<std::pair<std::uint32_t, std::uint32_t>> except) const {
  const std::uint64_t skip = except ? key(except->first, except->second) : ~std::uint64_t(0);
  for (std::size_t i = 0; i < entries_.size(); ++i) {
    const Entry& e = *entries_[i];
    if (key(e.record.robot, e.record.sequence) != skip && insideByBruteForce(polytope(i), x)) return true;
  }
  return false;
}

namespace {
// The frontier facets the rule keeps on `p`, as records.
std::vector<FrontierFacet> candidatesOf(const freespace::StarConvexPolytope& p, const FrontierRule& rule) {
  const auto kinds = classifyFacets(p, rule);
  std::vector<FrontierFacet> out;
  for (std::uint32_t i = 0; i < p.facets.size(); ++i) {
    if (kinds[i] != FacetKind::frontier) continue;
    const auto& t = p.facets[i];
    const Vec3 &a = p.vertices[t[0]], &b = p.vertices[t[1]], &c = p.vertices[t[2]];
    FrontierFacet f;
    f.robot = p.record.robot;
    f.sequence = p.record.sequence;
    f.facet = i;
    f.centre = (a + b + c) / 3.0;
    const Vec3 n = inwardNormal(p, t);
    f.normal = {float(n.x()), float(n.y()), float(n.z())};
    f.area = float(0.5 * (b - a).cross(c - a).norm());
    out.push_back(f);
  }
  return out;
}
}  // namespace

AddResult EnvironmentLibrary::add(const formats::PolytopeRecord& record, const std::string& source) {
  if (holds(record.robot, record.sequence)) {
    AddResult r;
    r.duplicate = true;
    return r;
  }
  return add(freespace::buildPolytope(record, source), source);
}

AddResult EnvironmentLibrary::add(freespace::StarConvexPolytope polytope, const std::string& source) {
  AddResult result;
  const std::uint32_t robot = polytope.record.robot, sequence = polytope.record.sequence;
  if (holds(robot, sequence)) {
    result.duplicate = true;
    return result;
  }
  auto e = std::make_unique<Entry>();
  e->record = polytope.record;
  e->max_radius = polytope.max_radius;
  e->source = source;
  e->polytope = std::make_unique<freespace::StarConvexPolytope>(std::move(polytope));
  e->table = std::make_unique<MeshTable>(*e->polytope);
  const auto& P = *e->polytope;
  result.facets = P.facets.size();

  // New frontiers inside a polytope already held die at birth. (Everything that can throw, such as
  // rebuilding a neighbour read from a file, happens before the library changes.)
  auto candidates = candidatesOf(P, rule_);
  result.candidates = candidates.size();
  for (auto& f : candidates)
    if (!contains(f.centre)) e->frontiers.push_back(f);
  result.added = e->frontiers.size();

  // Old frontiers inside the new polytope are deleted: only polytopes whose reach overlaps it can own one.
  const MeshTable& table = *e->table;
  anyNear(P.origin, P.max_radius + 1e-6, [&](std::size_t i) {
    auto& fs = entries_[i]->frontiers;
    const std::size_t before = fs.size();
    fs.erase(std::remove_if(fs.begin(), fs.end(), [&](const FrontierFacet& f) { return table.contains(f.centre); }),
             fs.end());
    result.deleted += before - fs.size();
    return false;
  });

  const std::size_t idx = entries_.size();
  origins_->add(e->record.origin);
  max_radius_ = std::max(max_radius_, e->max_radius);
  cells_->add(std::uint32_t(idx), *e->polytope, *e->table);
  entries_.push_back(std::move(e));
  index_.emplace(key(robot, sequence), idx);
  raiseVersions({formats::VersionEntry{robot, sequence + 1}});
  return result;
}

void EnvironmentLibrary::raiseVersions(const formats::VersionVector& v) {
  for (const auto& e : v) {
    auto it = std::lower_bound(versions_.begin(), versions_.end(), e.robot,
                               [](const formats::VersionEntry& x, std::uint32_t r) { return x.robot < r; });
    if (it == versions_.end() || it->robot != e.robot) it = versions_.insert(it, formats::VersionEntry{e.robot, 0});
    it->next_sequence = std::max(it->next_sequence, e.next_sequence);
  }
}

EnvironmentLibrary EnvironmentLibrary::fromFile(formats::LibraryFile file, const std::string& name, FrontierRule rule) {
  EnvironmentLibrary lib(file.header.owner, file.header.bounded ? std::optional<Box3>(file.header.region) : std::nullopt,
                         std::move(rule));
  lib.versions_ = std::move(file.versions);
  std::sort(file.frontiers.begin(), file.frontiers.end());
  for (auto& rec : file.polytopes) {
    auto e = std::make_unique<Entry>();
    for (std::size_t i = 0; i < rec.range.size(); ++i) e->max_radius = std::max(e->max_radius, double(rec.range[i]) * rec.quantum);
    e->source = name;
    e->from_file = file.has_frontiers;
    e->record = std::move(rec);
    const std::size_t idx = lib.entries_.size();
    lib.index_.emplace(key(e->record.robot, e->record.sequence), idx);
    lib.origins_->add(e->record.origin);
    lib.max_radius_ = std::max(lib.max_radius_, e->max_radius);
    ++lib.uncached_;
    lib.entries_.push_back(std::move(e));
  }
  if (file.has_frontiers) {
    // Sorted (a file read is already), so each polytope's frontiers arrive in facet order.
    for (const auto& f : file.frontiers) lib.entries_[lib.index_.at(key(f.robot, f.sequence))]->frontiers.push_back(f);
  } else {
    // Format 1.0 kept no frontiers: the live set by its definition.
    std::vector<std::vector<FrontierFacet>> live(lib.entries_.size());
    for (std::size_t i = 0; i < lib.entries_.size(); ++i) {
      const auto& rec = lib.entries_[i]->record;
      for (auto& f : candidatesOf(lib.polytope(i), lib.rule_))
        if (!lib.contains(f.centre, std::make_pair(rec.robot, rec.sequence))) live[i].push_back(f);
    }
    for (std::size_t i = 0; i < live.size(); ++i) lib.entries_[i]->frontiers = std::move(live[i]);
  }
  return lib;
}

formats::LibraryFile EnvironmentLibrary::toFile() const {
  formats::LibraryFile f;
  f.header.owner = owner_;
  f.header.bounded = rule_.region.has_value();
  if (rule_.region) f.header.region = *rule_.region;
  else f.header.region.min = f.header.region.max = Vec3::Zero();
  f.versions = versions_;
  for (const auto i : canonicalOrder()) f.polytopes.push_back(entries_[i]->record);
  f.frontiers = frontiers();
  f.has_frontiers = true;
  return f;
}

}  // namespace mmm::frontier
