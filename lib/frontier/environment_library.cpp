#include "frontier/environment_library.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <unordered_map>
// nanoflann 1.4 trips GCC 12's -Wmaybe-uninitialized in its own bounding-box code.
#pragma GCC diagnostic push
#if !defined(__clang__)  // (Clang, for the fuzzers, has no such warning and warns of the unknown name)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#include <nanoflann.hpp>
#pragma GCC diagnostic pop

#include "core/error.hpp"

namespace mmm::frontier {

namespace {
constexpr std::uint32_t kNoPolytope = 0xFFFFFFFFu;
}  // namespace

struct EnvironmentLibrary::Entry {
  formats::PolytopeRecord record;
  double max_radius = 0;  // as buildPolytope computes it, from the record alone
  std::string source;     // where it came from, for errors found when it is rebuilt
  // Null until first needed; once built, it is also in the CellCache.
  std::shared_ptr<const freespace::StarConvexPolytope> polytope;
  std::shared_ptr<const MeshTable> table;
  std::shared_ptr<const freespace::StarConvexPolytope> seen;  // built with the polytope
  std::shared_ptr<const MeshTable> seen_table;
  std::vector<FrontierFacet> frontiers;                     // live, ascending facet index
  bool from_file = false;  // its frontier records came from a file: check them when rebuilt

  // Its seen space for `margin` and that space's MeshTable, from the polytope and its table (the
  // same cones: the table's cells are taken over).
  void buildSeen(double margin) {
    seen = std::make_shared<const freespace::StarConvexPolytope>(freespace::seenPolytope(*polytope, margin));
    seen_table = std::make_shared<const MeshTable>(*seen, *table);
  }
};

// A cache over MeshTable for point queries: a grid of 1 m cells, each either certainly inside some
// polytope (none of that polytope's facets comes near the cell, and the cell's centre is inside)
// or listing the polytopes whose surface passes through it, nearest origin first, each with the
// mask of the cell's 8 x 8 x 8 sub-cells (12.5 cm) its facets' bounding boxes meet. A cell that is
// not stored lies outside every polytope. A query looks up its cell and answers at once when the
// cell is certain; otherwise it asks the listed polytopes' MeshTables. A cell asked often enough
// (kRefineAfter queries since a polytope last changed it) is refined: within each listed
// polytope's untouched sub-cells, every connected region is wholly inside or wholly outside that
// polytope (its surface would touch the region otherwise), so one MeshTable query a region
// classifies it; a sub-cell some polytope holds whole is inside, one no polytope touches or holds
// is outside, and a query in any other sub-cell asks only the polytopes that touch it, first the one
// that last held a point of the same layer of the cell (under a band's cap, the nearest origins'
// polytopes seldom hold a point: their lids are lower). A point below every listed polytope's floor
// or above every cap is outside at once. Same answers as the MeshTables, exactly.
//
// The grid is dense in blocks of 16 x 16 x 4 cells (a 4 KB array of cell numbers each, allocated
// where a polytope reaches), found by a hash of block coordinates: a building-sized library has a
// few hundred blocks, which stay in cache, and a certain cell answers from its block alone.
class EnvironmentLibrary::CellCache {
 public:
  static constexpr int kSub = 8;                    // sub-cells per cell side (cells of 1 m: 0.5 m in z measured no faster, BENCHMARKS.md)
  static_assert(kSub == 8, "shifts by 3, masks by 7 and one 64-bit word a layer assume 8 sub-cells a side");
  static constexpr double kPerMetre = 8.0;          // sub-cells per metre
  static constexpr std::uint32_t kRefineAfter = 8;  // about where unrefined queries have cost one refinement

  std::size_t refinedCells() const { return refined_; }

  // Whether x is inside some polytope entered (a point in no stored cell is outside every one).
  // `learn`: count the query toward refining its cell (add() does not: its own polytope is about to
  // change the cells it asks about).
  bool contains(const Vec3& x, bool learn = true) const {
    Sub s{};
    if (!subOf(x, s)) return false;
    const std::uint32_t v = lookup(cellOf(s));
    if (v == kNone) return false;
    if (v & kInside) return true;
    Cell& c = cells_[v];
    const int sx = s.x & 7, sy = s.y & 7, sz = s.z & 7;
    if (!c.refined && learn && ++c.queries >= kRefineAfter) refine(v, cellOf(s));
    if (!(x.z() >= c.z_lo && x.z() <= c.z_hi)) return false;  // below every listed floor or above every cap
    auto holds = [&](const Boundary& b) { return b.spans(x.z()) && b.table->contains(x); };
    if (!c.refined) {
      for (const Boundary& b : c.boundary)
        if (holds(b)) return true;
      return false;
    }
    const InOut& m = masks_[std::size_t(v) * kSub + std::size_t(sz)];
    const std::uint64_t bit = std::uint64_t(1) << (sy * kSub + sx);
    if (m.in & bit) return true;
    if (m.out & bit) return false;
    // The polytope that last held a point of this layer first (it likely holds this one too: the
    // nearest origins often do not, e.g. under a band's cap, whose lid near the origin is lower).
    std::uint8_t& hint = c.hint[std::size_t(sz)];
    auto touches = [&](const Boundary& b) { return (b.touched.layer[std::size_t(sz)] & bit) != 0; };
    if (hint < c.boundary.size() && touches(c.boundary[hint]) && holds(c.boundary[hint])) return true;
    for (std::size_t i = 0; i < c.boundary.size(); ++i) {
      const Boundary& b = c.boundary[i];
      if (i != hint && touches(b) && holds(b)) {
        hint = std::uint8_t(std::min<std::size_t>(i, 255));
        return true;
      }
    }
    return false;
  }

  // Whether x is inside some polytope entered other than polytope `skip_index` (table `skip`), or
  // nullopt when x's cell is certain only by that polytope. The polytopes holding a point of a cell
  // that is not certain are all in its list: one that holds a point without touching the cell holds
  // all of it and would have made it certain.
  std::optional<bool> containsExcept(const Vec3& x, const MeshTable* skip, std::uint32_t skip_index) const {
    Sub s{};
    if (!subOf(x, s)) return false;
    const std::uint32_t v = lookup(cellOf(s));
    if (v == kNone) return false;
    if (v & kInside) return (v & ~kInside) == skip_index ? std::nullopt : std::optional<bool>(true);
    for (const Boundary& b : cells_[v].boundary)
      if (b.table != skip && b.spans(x.z()) && b.table->contains(x)) return true;
    return false;
  }

  // Enters polytope `index` (mesh `p`, table `t`).
  void add(std::uint32_t index, const freespace::StarConvexPolytope& p, const MeshTable& t) {
    if (index & kInside) throw std::length_error("a library holds at most 2^31 polytopes");
    Box3 box;
    for (const auto& f : p.facets)
      for (auto v : f) box.extend(p.vertices[v]);
    // The polytope's height range, widened by 1 micrometre (as the cells' boxes are) and rounded
    // outward to float: a point beyond it is outside by far more than any rounding of MeshTable's.
    const float z_lo = std::nextafter(float(box.min.z() - 1e-6), -HUGE_VALF), z_hi = std::nextafter(float(box.max.z() + 1e-6), HUGE_VALF);
    Sub lo_s{}, hi_s{};
    if (!subOf(box.min - Vec3::Constant(1e-6), lo_s) || !subOf(box.max + Vec3::Constant(1e-6), hi_s)) return;  // beyond any map
    const Key lo = cellOf(lo_s), hi = cellOf(hi_s);
    const int nx = hi.x - lo.x + 1, ny = hi.y - lo.y + 1, nz = hi.z - lo.z + 1;
    auto boxIndex = [&](int x, int y, int z) { return (std::size_t(z - lo.z) * ny + (y - lo.y)) * nx + (x - lo.x); };
    // Per cell of the box, 1 + its mask's place in touched_masks_, or 0 (4 bytes a cell of the box:
    // a mask for each would be 64).
    touched_at_.assign(std::size_t(nx) * ny * nz, 0);
    touched_masks_.clear();
    auto at = [&](int x, int y, int z) -> SubMask& {
      std::uint32_t& i = touched_at_[boxIndex(x, y, z)];
      if (i == 0) {
        touched_masks_.emplace_back();
        i = std::uint32_t(touched_masks_.size());
      }
      return touched_masks_[i - 1];
    };
    // Sub-cells a facet's bounding box (grown by 1 micrometre) meets: a superset of those its surface meets.
    for (const auto& f : p.facets) {
      Box3 fb;
      for (auto v : f) fb.extend(p.vertices[v]);
      Sub a{}, b{};
      if (!subOf(fb.min - Vec3::Constant(1e-6), a) || !subOf(fb.max + Vec3::Constant(1e-6), b)) continue;  // within the box: never
      // Cell by cell: one layer's bits are the sub-cells x0..x1 of each row y0..y1 (a row's byte times
      // a bit at the start of each of those rows), the same in every layer z0..z1.
      constexpr std::uint64_t kRowStarts = 0x0101010101010101ull;
      for (int cz = a.z >> 3; cz <= b.z >> 3; ++cz) {
        const int z0 = std::max(a.z, cz * kSub) & 7, z1 = std::min(b.z, cz * kSub + 7) & 7;
        for (int cy = a.y >> 3; cy <= b.y >> 3; ++cy) {
          const int y0 = std::max(a.y, cy * kSub) & 7, y1 = std::min(b.y, cy * kSub + 7) & 7;
          const std::uint64_t rows = (kRowStarts << (8 * y0)) & (kRowStarts >> (8 * (7 - y1)));
          for (int cx = a.x >> 3; cx <= b.x >> 3; ++cx) {
            const int x0 = std::max(a.x, cx * kSub) & 7, x1 = std::min(b.x, cx * kSub + 7) & 7;
            const std::uint64_t bits = (((std::uint64_t(2) << (x1 - x0)) - 1) << x0) * rows;
            SubMask& m = at(cx, cy, cz);
            for (int z = z0; z <= z1; ++z) m.layer[std::size_t(z)] |= bits;
          }
        }
      }
    }
    // The cell number of k, or null when its block does not exist and `create` is false; the last
    // block found is kept, since neighbouring cells share it.
    Key last{0, 0, 0};
    Block* last_block = nullptr;
    bool have_last = false;
    auto cellNumber = [&](const Key& k, bool create) -> std::uint32_t* {
      const Key b = blockOf(k);
      if (!have_last || !(b == last) || (!last_block && create)) {
        auto it = blocks_.find(b);
        if (it == blocks_.end() && create) {
          it = blocks_.emplace(b, std::make_unique<Block>()).first;
          it->second->fill(kNone);
        }
        last = b;
        last_block = it == blocks_.end() ? nullptr : it->second.get();
        have_last = true;
      }
      return last_block ? &(*last_block)[inBlock(k, b)] : nullptr;
    };
    for (int z = lo.z; z <= hi.z; ++z)
      for (int y = lo.y; y <= hi.y; ++y)
        for (int x = lo.x; x <= hi.x; ++x) {
          const std::uint32_t* was = cellNumber(Key{x, y, z}, false);
          if (was && *was != kNone && (*was & kInside)) continue;
          const std::uint32_t touched = touched_at_[boxIndex(x, y, z)];
          const Vec3 centre = (Vec3(x, y, z).array() + 0.5).matrix() * (kSub / kPerMetre);
          if (touched) {
            const SubMask& m = touched_masks_[touched - 1];
            std::uint32_t& v = *cellNumber(Key{x, y, z}, true);
            if (v == kNone) {
              v = std::uint32_t(cells_.size());
              cells_.emplace_back();
              masks_.resize(masks_.size() + kSub);
            }
            Cell& c = cells_[v];
            // Nearest origin first: the polytope most likely to hold a point of the cell is asked first.
            const float d = float((p.origin - centre).squaredNorm());
            auto pos = c.boundary.end();
            while (pos != c.boundary.begin() && (pos - 1)->distance2 > d) --pos;
            c.boundary.insert(pos, Boundary{&t, m, d, z_lo, z_hi});
            c.z_lo = std::min(c.z_lo, z_lo);
            c.z_hi = std::max(c.z_hi, z_hi);
            unrefine(c);
          } else if (t.contains(centre)) {
            // No facet near the cell and its centre inside: all of it is inside.
            std::uint32_t& v = *cellNumber(Key{x, y, z}, true);
            if (v != kNone) {
              unrefine(cells_[v]);
              std::vector<Boundary>().swap(cells_[v].boundary);
            }
            v = kInside | index;
          }
        }
  }

 private:
  // Bit (y * 8 + x) of layer z: sub-cell (x, y, z) of a cell.
  struct SubMask {
    std::array<std::uint64_t, kSub> layer{};
  };
  struct InOut {
    std::uint64_t in = 0, out = 0;  // one layer of a refined cell: sub-cells certainly inside / outside
  };
  struct Boundary {
    const MeshTable* table;
    SubMask touched;
    float distance2;  // from the cell's centre to the polytope's origin, squared: the list's order (kept here, not read through the table)
    // The polytope's height range (its vertices', widened): a point above or below it is outside
    // without a MeshTable query. Every polytope's floor and ceiling lie in the same layers of
    // sub-cells, so the points there that no polytope holds would otherwise ask every one.
    float z_lo, z_hi;
    bool spans(double z) const { return z >= z_lo && z <= z_hi; }
  };
  struct Cell {
    std::vector<Boundary> boundary;  // the polytopes whose facets touch the cell, nearest origin first
    std::uint32_t queries = 0;       // since the boundary last changed
    bool refined = false;            // masks_ hold its layers
    float z_lo = HUGE_VALF, z_hi = -HUGE_VALF;  // the listed polytopes' height ranges' union
    // Per layer, the place in `boundary` of the polytope that last held a point there (255: none).
    std::array<std::uint8_t, kSub> hint{255, 255, 255, 255, 255, 255, 255, 255};
  };
  struct Key {
    int x, y, z;  // a cell, or a block of cells
    bool operator==(const Key&) const = default;
  };
  struct KeyHash {
    std::size_t operator()(const Key& k) const {
      return std::size_t(k.x) * 73856093u ^ std::size_t(k.y) * 19349663u ^ std::size_t(k.z) * 83492791u;
    }
  };
  struct Sub {
    int x, y, z;  // global sub-cell coordinates: floor(coordinate * 8), exact (a power of two)
  };
  // A cell's number in its block: kNone (outside every polytope), kInside | p (certainly inside
  // polytope p), or the index of its Cell.
  static constexpr std::uint32_t kNone = 0xFFFFFFFFu, kInside = 0x80000000u;
  static constexpr int kBlockX = 16, kBlockY = 16, kBlockZ = 4;               // cells per block side
  using Block = std::array<std::uint32_t, std::size_t(kBlockX) * kBlockY * kBlockZ>;

  // False for coordinates beyond 10^8 m or not finite: no polytope reaches there.
  static bool subOf(const Vec3& x, Sub& s) {
    constexpr double kFar = 1e8;
    if (!(std::abs(x.x()) < kFar && std::abs(x.y()) < kFar && std::abs(x.z()) < kFar)) return false;
    s = Sub{int(std::floor(x.x() * kPerMetre)), int(std::floor(x.y() * kPerMetre)), int(std::floor(x.z() * kPerMetre))};
    return true;
  }
  static Key cellOf(const Sub& s) { return Key{s.x >> 3, s.y >> 3, s.z >> 3}; }  // floor(s / kSub)
  static int floorDiv(int a, int b) { return a >= 0 ? a / b : -((-a + b - 1) / b); }
  static bool any(const SubMask& m) {
    std::uint64_t a = 0;
    for (auto l : m.layer) a |= l;
    return a != 0;
  }
  static Key blockOf(const Key& k) { return Key{floorDiv(k.x, kBlockX), floorDiv(k.y, kBlockY), floorDiv(k.z, kBlockZ)}; }
  static std::size_t inBlock(const Key& k, const Key& b) {
    return std::size_t(((k.z - b.z * kBlockZ) * kBlockY + (k.y - b.y * kBlockY)) * kBlockX + (k.x - b.x * kBlockX));
  }
  std::uint32_t lookup(const Key& k) const {
    const Key b = blockOf(k);
    const auto it = blocks_.find(b);
    return it == blocks_.end() ? kNone : (*it->second)[inBlock(k, b)];
  }
  void unrefine(Cell& c) {
    if (c.refined) --refined_;
    c.refined = false;
    c.queries = 0;
    c.hint.fill(255);
  }
  // The sub-cells of `within` connected (through faces) to the lowest one: a flood fill over bits.
  static SubMask region(const SubMask& within) {
    constexpr std::uint64_t kNotX0 = ~0x0101010101010101ull, kNotX7 = ~0x8080808080808080ull;
    SubMask r;
    for (std::size_t z = 0; z < kSub; ++z)
      if (within.layer[z]) {
        r.layer[z] = within.layer[z] & (~within.layer[z] + 1);  // the lowest bit
        break;
      }
    for (bool grew = true; grew;) {
      grew = false;
      SubMask n;
      for (std::size_t z = 0; z < kSub; ++z) {
        const std::uint64_t l = r.layer[z];
        std::uint64_t g = l | ((l << 1) & kNotX0) | ((l >> 1) & kNotX7) | (l << kSub) | (l >> kSub);
        if (z > 0) g |= r.layer[z - 1];
        if (z + 1 < kSub) g |= r.layer[z + 1];
        n.layer[z] = g & within.layer[z];
        grew = grew || n.layer[z] != l;
      }
      r = n;
    }
    return r;
  }
  void refine(std::uint32_t v, const Key& k) const {
    Cell& c = cells_[v];
    SubMask in, touched_any;
    for (const Boundary& b : c.boundary) {
      SubMask open;
      for (std::size_t z = 0; z < kSub; ++z) {
        touched_any.layer[z] |= b.touched.layer[z];
        open.layer[z] = ~b.touched.layer[z] & ~in.layer[z];
      }
      while (any(open)) {
        const SubMask r = region(open);
        int rz = 0;
        while (!r.layer[std::size_t(rz)]) ++rz;
        const int bit = __builtin_ctzll(r.layer[std::size_t(rz)]);
        const Vec3 probe = (Vec3(k.x * kSub + (bit & 7), k.y * kSub + (bit >> 3), k.z * kSub + rz).array() + 0.5).matrix() / kPerMetre;
        const bool inside = b.table->contains(probe);
        for (std::size_t z = 0; z < kSub; ++z) {
          open.layer[z] &= ~r.layer[z];
          if (inside) in.layer[z] |= r.layer[z];
        }
      }
    }
    for (std::size_t z = 0; z < kSub; ++z) masks_[std::size_t(v) * kSub + z] = InOut{in.layer[z], ~in.layer[z] & ~touched_any.layer[z]};
    c.refined = true;
    ++refined_;
  }

  std::unordered_map<Key, std::unique_ptr<Block>, KeyHash> blocks_;  // absent: every cell of it outside every polytope
  // Queries count and refine (the answers never change), hence mutable.
  mutable std::vector<Cell> cells_;             // the cells that are neither outside nor certainly inside
  mutable std::vector<InOut> masks_;            // kSub layers a cell
  mutable std::size_t refined_ = 0;
  // add()'s scratch, kept to reuse its allocation.
  std::vector<std::uint32_t> touched_at_;
  std::vector<SubMask> touched_masks_;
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
    auto p = std::make_shared<const freespace::StarConvexPolytope>(freespace::buildPolytope(e.record, e.source));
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
    e.table = std::make_shared<const MeshTable>(*p);
    e.polytope = std::move(p);
    e.buildSeen(rule_.seen_margin);
    cells_->add(std::uint32_t(i), *e.polytope, *e.table);
    --uncached_;
  }
  return e;
}

std::size_t EnvironmentLibrary::refinedCells() const { return cells_->refinedCells(); }

const freespace::StarConvexPolytope& EnvironmentLibrary::polytope(std::size_t i) const { return *built(i).polytope; }
const freespace::StarConvexPolytope& EnvironmentLibrary::seenPolytope(std::size_t i) const { return *built(i).seen; }
const formats::PolytopeRecord& EnvironmentLibrary::record(std::size_t i) const { return entries_[i]->record; }

BuiltPolytope EnvironmentLibrary::builtPolytope(std::uint32_t robot, std::uint32_t sequence) const {
  const std::size_t* i = entryOf(key(robot, sequence));
  if (!i) return {};
  const Entry& e = *entries_[*i];
  return {e.polytope, e.table, e.seen, e.seen_table, rule_.seen_margin};
}
bool EnvironmentLibrary::polytopeContains(std::size_t i, const Vec3& x) const { return built(i).table->contains(x); }

bool EnvironmentLibrary::originWithin(const Vec3& x, double radius) const {
  if (entries_.empty() || !(radius >= 0)) return false;
  // The tree's squared distances with a margin, then the exact test.
  auto within = [&](std::size_t i, double) { return (entries_[i]->record.origin - x).norm() <= radius; };
  return origins_->search(x, radius * (1 + 1e-9) + 1e-9, within);
}

std::vector<std::size_t> EnvironmentLibrary::polytopesNear(const Vec3& x, double extra) const {
  std::vector<std::size_t> out;
  anyNear(x, extra, [&](std::size_t i) {
    out.push_back(i);
    return false;
  });
  return out;
}

std::vector<std::pair<std::uint64_t, std::size_t>>::const_iterator EnvironmentLibrary::slotOf(std::uint64_t k) const {
  return std::lower_bound(index_.begin(), index_.end(), k, [](const auto& e, std::uint64_t v) { return e.first < v; });
}

const std::size_t* EnvironmentLibrary::entryOf(std::uint64_t k) const {
  const auto it = slotOf(k);
  return it != index_.end() && it->first == k ? &it->second : nullptr;
}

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
  for (const auto& [k, i] : index_) out.insert(out.end(), entries_[i]->frontiers.begin(), entries_[i]->frontiers.end());
  return out;
}

bool EnvironmentLibrary::contains(const Vec3& x, std::optional<std::pair<std::uint32_t, std::uint32_t>> except) const {
  if (except) {
    const std::uint64_t skip = key(except->first, except->second);
    // Every polytope built (as when a file's frontiers are recomputed): the cell cache, unless the
    // query's cell is certain only by the polytope left out.
    if (uncached_ == 0) {
      const std::size_t* at = entryOf(skip);
      const std::uint32_t i = at ? std::uint32_t(*at) : kNoPolytope;
      const auto r = cells_->containsExcept(x, i == kNoPolytope ? nullptr : entries_[i]->table.get(), i);
      if (r) return *r;
    }
    // Otherwise straight through the k-d tree and the MeshTables.
    return anyNear(x, 1e-6, [&](std::size_t i) {
      const Entry& e = *entries_[i];
      return key(e.record.robot, e.record.sequence) != skip && built(i).table->contains(x);
    });
  }
  return inAny(x, true);
}

bool EnvironmentLibrary::inAny(const Vec3& x, bool learn) const {
  // Polytopes read from a file and not rebuilt yet: those within reach are rebuilt (and cached) now.
  if (uncached_ > 0 && anyNear(x, 1e-6, [&](std::size_t i) { return !entries_[i]->polytope && built(i).table->contains(x); }))
    return true;
  return cells_->contains(x, learn);
}

bool EnvironmentLibrary::inAnySeen(const Vec3& x, std::size_t skip) const {
  // A seen space holds its polytope: a point inside a polytope other than `skip` (the cell cache
  // answers) needs no more. Otherwise the seen spaces near x: each reaches at most seen_margin
  // beyond its polytope's radius.
  if (skip == SIZE_MAX ? inAny(x, false) : contains(x, std::make_pair(entries_[skip]->record.robot, entries_[skip]->record.sequence)))
    return true;
  return anyNear(x, rule_.seen_margin + 1e-6, [&](std::size_t i) { return i != skip && built(i).seen_table->contains(x); });
}

bool EnvironmentLibrary::seenContains(const Vec3& x, std::optional<std::pair<std::uint32_t, std::uint32_t>> except) const {
  std::size_t skip = SIZE_MAX;
  if (except) {
    const std::size_t* at = entryOf(key(except->first, except->second));
    if (at) skip = *at;
  }
  return inAnySeen(x, skip);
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

AddResult EnvironmentLibrary::add(const formats::PolytopeRecord& record, const std::string& source, const BuiltPolytope& built) {
  if (holds(record.robot, record.sequence)) {
    AddResult r;
    r.duplicate = true;
    return r;
  }
  if (built.polytope && built.table && built.polytope->record == record) return add(built, source);
  return add(freespace::buildPolytope(record, source), source);
}

AddResult EnvironmentLibrary::add(freespace::StarConvexPolytope polytope, const std::string& source) {
  if (holds(polytope.record.robot, polytope.record.sequence)) {
    AddResult r;
    r.duplicate = true;
    return r;
  }
  auto p = std::make_shared<const freespace::StarConvexPolytope>(std::move(polytope));
  auto table = std::make_shared<const MeshTable>(*p);
  BuiltPolytope b;
  b.polytope = std::move(p);
  b.table = std::move(table);
  return add(std::move(b), source);
}

AddResult EnvironmentLibrary::add(BuiltPolytope built, const std::string& source) {
  AddResult result;
  const std::uint32_t robot = built.polytope->record.robot, sequence = built.polytope->record.sequence;
  auto e = std::make_unique<Entry>();
  e->record = built.polytope->record;
  e->max_radius = built.polytope->max_radius;
  e->source = source;
  e->polytope = std::move(built.polytope);
  e->table = std::move(built.table);
  if (built.seen && built.seen_table && built.seen_margin == rule_.seen_margin) {
    e->seen = std::move(built.seen);
    e->seen_table = std::move(built.seen_table);
  } else {
    e->buildSeen(rule_.seen_margin);
  }
  const auto& P = *e->polytope;
  result.facets = P.facets.size();

  // New frontiers in the seen space of a polytope already held die at birth. (Everything that can throw, such as
  // rebuilding a neighbour read from a file, happens before the library changes.)
  auto candidates = candidatesOf(P, rule_);
  result.candidates = candidates.size();
  for (auto& f : candidates)
    if (!inAnySeen(f.centre, SIZE_MAX)) e->frontiers.push_back(f);
  result.added = e->frontiers.size();

  // Old frontiers in the new polytope's seen space are deleted: only polytopes whose reach overlaps
  // it can own one.
  const MeshTable& table = *e->seen_table;
  anyNear(P.origin, e->seen->max_radius + 1e-6, [&](std::size_t i) {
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
  const std::uint64_t k = key(robot, sequence);
  index_.insert(slotOf(k), {k, idx});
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
  lib.voxels_ = file.voxels;
  std::sort(file.frontiers.begin(), file.frontiers.end());
  for (auto& rec : file.polytopes) {
    auto e = std::make_unique<Entry>();
    for (std::size_t i = 0; i < rec.range.size(); ++i) e->max_radius = std::max(e->max_radius, double(rec.range[i]) * rec.quantum);
    e->source = name;
    e->from_file = file.has_frontiers;
    e->record = std::move(rec);
    const std::size_t idx = lib.entries_.size();
    lib.index_.emplace_back(key(e->record.robot, e->record.sequence), idx);
    lib.origins_->add(e->record.origin);
    lib.max_radius_ = std::max(lib.max_radius_, e->max_radius);
    ++lib.uncached_;
    lib.entries_.push_back(std::move(e));
  }
  std::sort(lib.index_.begin(), lib.index_.end());
  const auto twice = std::adjacent_find(lib.index_.begin(), lib.index_.end(), [](const auto& x, const auto& y) { return x.first == y.first; });
  if (twice != lib.index_.end()) {
    const auto& rec = lib.entries_[twice->second]->record;
    throw DataError(name, "second polytope with robot " + std::to_string(rec.robot) + " and sequence " + std::to_string(rec.sequence));
  }
  if (file.has_frontiers) {
    // Sorted (a file read is already), so each polytope's frontiers arrive in facet order.
    for (const auto& f : file.frontiers) {
      const std::size_t* i = lib.entryOf(key(f.robot, f.sequence));
      if (!i) throw DataError(name, "a frontier of (robot " + std::to_string(f.robot) + ", sequence " + std::to_string(f.sequence) + ") has no polytope");
      lib.entries_[*i]->frontiers.push_back(f);
    }
  } else {
    // Format 1.0 kept no frontiers: the live set by its definition (every polytope built first, so
    // that the queries go through the cell cache).
    for (std::size_t i = 0; i < lib.entries_.size(); ++i) lib.built(i);
    std::vector<std::vector<FrontierFacet>> live(lib.entries_.size());
    for (std::size_t i = 0; i < lib.entries_.size(); ++i) {
      const auto& rec = lib.entries_[i]->record;
      for (auto& f : candidatesOf(lib.polytope(i), lib.rule_))
        if (!lib.seenContains(f.centre, std::make_pair(rec.robot, rec.sequence))) live[i].push_back(f);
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
  f.voxels = voxels_;
  for (const auto& [k, i] : index_) f.polytopes.push_back(entries_[i]->record);
  f.frontiers = frontiers();
  f.has_frontiers = true;
  return f;
}

}  // namespace mmm::frontier
