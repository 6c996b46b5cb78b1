#include "map/cast_rays.hpp"

#include <cstdint>
#include <limits>

#include "map/ray_walk.hpp"

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#define MMM_LANES 1
#endif

namespace mmm::map {

void castRaysOneByOne(const VoxelGrid& grid, std::span<const RayQuery> queries, std::vector<RayHit>& hits) {
  hits.resize(queries.size());
  for (std::size_t i = 0; i < queries.size(); ++i)
    hits[i] = grid.castRay(queries[i].from, queries[i].dir, queries[i].max_length);
}

#ifdef MMM_LANES
namespace {

using detail::RayWalk;

// Each lane counts down, per axis, the steps its ray can take before it leaves the grid: three
// 20-bit counts in one word, each under a guard bit that the step too many borrows. So "still in
// the grid" is one AND and one compare for four rays, and the counts step like the linear index.
constexpr int kShift[3] = {42, 21, 0};
constexpr std::uint64_t kGuards = (1ull << 62) | (1ull << 41) | (1ull << 20);
constexpr std::uint64_t kField = (1ull << 20) - 1;
constexpr int kMaxDim = 1 << 20;

std::uint64_t countdowns(const RayWalk& w, const Index3& dims) {
  std::uint64_t c = kGuards;
  for (int a = 0; a < 3; ++a) {
    // An axis the ray does not move along is never the nearest boundary (its distance is infinite).
    const std::uint64_t left = w.step[a] > 0   ? std::uint64_t(dims[a] - 1 - w.idx[a])
                               : w.step[a] < 0 ? std::uint64_t(w.idx[a])
                                               : kField;
    c |= left << kShift[a];
  }
  return c;
}

// The lanes' state as arrays, loaded into vector registers for the walk and stored back when a
// lane stops (rare: once per ray).
template <int L>
struct Lanes {
  alignas(32) double t[3][L];
  alignas(32) double dt[3][L];
  alignas(32) double max_length[L];
  alignas(32) double t_now[L];
  alignas(32) std::int64_t lin[L];
  alignas(32) std::int64_t stride[3][L];
  alignas(32) std::uint64_t count[L];
  RayWalk walk[L];     // the start, for the steps' signs and the index along a still axis
  std::size_t ray[L];  // the query a lane walks
  std::uint32_t first_iteration[L];
  bool alive[L];

  int live() const {
    int m = 0;
    for (int l = 0; l < L; ++l) m |= int(alive[l]) << l;
    return m;
  }
  void park(int l) {
    alive[l] = false;
    for (int a = 0; a < 3; ++a) t[a][l] = dt[a][l] = 0.0, stride[a][l] = 0;
    max_length[l] = std::numeric_limits<double>::infinity();
    lin[l] = 0;
    count[l] = kGuards;
  }
  void load(int l, std::size_t i, const RayWalk& w, double len, const Index3& dims, std::uint32_t iteration) {
    alive[l] = true;
    ray[l] = i;
    walk[l] = w;
    first_iteration[l] = iteration;
    for (int a = 0; a < 3; ++a) t[a][l] = w.t[a], dt[a][l] = w.dt[a], stride[a][l] = w.stride[a];
    max_length[l] = len;
    lin[l] = w.lin;
    count[l] = countdowns(w, dims);
  }
  // The lane's walk as the one-ray walk would hold it now.
  RayWalk current(int l, const Index3& dims) const {
    RayWalk w = walk[l];
    for (int a = 0; a < 3; ++a) {
      w.t[a] = t[a][l];
      const int left = int((count[l] >> kShift[a]) & kField);
      if (w.step[a] > 0) w.idx[a] = dims[a] - 1 - left;
      if (w.step[a] < 0) w.idx[a] = left;
    }
    w.lin = lin[l];
    return w;
  }
};

// What the vector loops share: handing out rays, answering the lanes that stopped, and the last
// ray's walk alone. The loops themselves (one per instruction set) step every lane until one
// stops, then store their registers into `s` and call settle().
template <int L>
class LaneWalk {
 public:
  LaneWalk(const VoxelGrid& g, std::span<const RayQuery> q, std::vector<RayHit>& hits)
      : g_(g), q_(q), hits_(hits), dims_(g.dims()), cells_(g.cells().data()) {
    for (int l = 0; l < L; ++l) alive_ += fill(l);
  }
  Lanes<L> s;
  std::uint32_t iteration = 0;
  // Lanes walking; the vector loop runs while two or more do.
  int alive() const { return alive_; }
  // 8-byte gathers read up to 7 bytes past a voxel: lanes that close to the end read on their own.
  std::int64_t gatherEnd() const { return std::int64_t(g_.cells().size()) - 7; }

  // Answers the lanes in `stop` (those that ran their length out are in `ran_out`) and refills them.
  void settle(int stop, int ran_out) {
    for (int l = 0; l < L; ++l) {
      if (!(stop >> l & 1)) continue;
      RayHit& h = hits_[s.ray[l]];
      // The steps the one-ray walk counts: the first voxel, one per step taken (none in the
      // iteration that ran the length out).
      const std::uint32_t iterations = iteration - s.first_iteration[l];
      if (ran_out >> l & 1) {
        h.stop = Occupancy::free;
        h.distance = s.max_length[l];
        h.steps = iterations;  // 1 + (iterations - 1)
      } else {
        const bool inside = ((s.count[l] & kGuards) == kGuards);
        const Occupancy c = inside ? Occupancy(cells_[s.lin[l]]) : Occupancy::unknown;
        if (c == Occupancy::free) continue;  // near the end of the cells, not gathered: walk on
        h.stop = c;
        h.distance = s.t_now[l];
        h.steps = 1 + iterations;
      }
      alive_ -= !fill(l);
    }
  }
  // The last ray walks alone.
  void finish() {
    for (int l = 0; l < L; ++l)
      if (s.alive[l]) {
        RayWalk w = s.current(l, dims_);
        RayHit& h = hits_[s.ray[l]];
        h.steps = 1 + (iteration - s.first_iteration[l]);
        detail::finishWalk(g_, w, s.max_length[l], h);
      }
  }

 private:
  // Gives lane l the next ray that has a walk (the others are answered at once); false when none is left.
  bool fill(int l) {
    while (next_ < q_.size()) {
      const std::size_t i = next_++;
      RayWalk w;
      if (detail::startWalk(g_, q_[i].from, q_[i].dir, w, hits_[i])) {
        s.load(l, i, w, q_[i].max_length, dims_, iteration);
        return true;
      }
    }
    s.park(l);
    return false;
  }
  const VoxelGrid& g_;
  std::span<const RayQuery> q_;
  std::vector<RayHit>& hits_;
  Index3 dims_;
  const std::uint8_t* cells_;
  std::size_t next_ = 0;
  int alive_ = 0;
};

// Four lanes of AVX2.
__attribute__((target("avx2"))) void castAvx2(const VoxelGrid& g, std::span<const RayQuery> q, std::vector<RayHit>& hits) {
  LaneWalk<4> w(g, q, hits);
  Lanes<4>& s = w.s;
  const auto* cells = reinterpret_cast<const long long*>(g.cells().data());
  const __m256i guards = _mm256_set1_epi64x(std::int64_t(kGuards));
  const __m256i one_x = _mm256_set1_epi64x(std::int64_t(1ull << kShift[0]));
  const __m256i one_y = _mm256_set1_epi64x(std::int64_t(1ull << kShift[1]));
  const __m256i one_z = _mm256_set1_epi64x(std::int64_t(1ull << kShift[2]));
  const __m256i low_byte = _mm256_set1_epi64x(0xFF);
  const __m256i free_byte = _mm256_set1_epi64x(std::int64_t(Occupancy::free));
  const __m256i end = _mm256_set1_epi64x(w.gatherEnd());
  while (w.alive() > 1) {
    __m256d tx = _mm256_load_pd(s.t[0]), ty = _mm256_load_pd(s.t[1]), tz = _mm256_load_pd(s.t[2]);
    const __m256d dx = _mm256_load_pd(s.dt[0]), dy = _mm256_load_pd(s.dt[1]), dz = _mm256_load_pd(s.dt[2]);
    const __m256d len = _mm256_load_pd(s.max_length);
    __m256i lin = _mm256_load_si256(reinterpret_cast<const __m256i*>(s.lin));
    const __m256i sx = _mm256_load_si256(reinterpret_cast<const __m256i*>(s.stride[0]));
    const __m256i sy = _mm256_load_si256(reinterpret_cast<const __m256i*>(s.stride[1]));
    const __m256i sz = _mm256_load_si256(reinterpret_cast<const __m256i*>(s.stride[2]));
    __m256i count = _mm256_load_si256(reinterpret_cast<const __m256i*>(s.count));
    const int live = s.live();
    __m256d t, done;
    int stop;
    for (;;) {
      // The one-ray step, lane by lane: x first when tx < ty and tx < tz, else y when ty < tz, else z;
      // t = std::min(tx, std::min(ty, tz)) with std::min's operand order (b < a ? b : a).
      const __m256d x_first = _mm256_cmp_pd(tx, ty, _CMP_LT_OQ);
      const __m256d cx = _mm256_and_pd(x_first, _mm256_cmp_pd(tx, tz, _CMP_LT_OQ));
      const __m256d cy = _mm256_andnot_pd(x_first, _mm256_cmp_pd(ty, tz, _CMP_LT_OQ));
      t = _mm256_min_pd(_mm256_min_pd(tz, ty), tx);
      done = _mm256_cmp_pd(t, len, _CMP_GE_OQ);
      tx = _mm256_add_pd(tx, _mm256_and_pd(cx, dx));
      ty = _mm256_add_pd(ty, _mm256_and_pd(cy, dy));
      tz = _mm256_add_pd(tz, _mm256_andnot_pd(_mm256_or_pd(cx, cy), dz));
      const __m256i mx = _mm256_castpd_si256(cx), my = _mm256_castpd_si256(cy);
      lin = _mm256_add_epi64(lin, _mm256_blendv_epi8(_mm256_blendv_epi8(sz, sy, my), sx, mx));
      count = _mm256_sub_epi64(count, _mm256_blendv_epi8(_mm256_blendv_epi8(one_z, one_y, my), one_x, mx));
      const __m256i in = _mm256_cmpeq_epi64(_mm256_and_si256(count, guards), guards);
      const __m256i readable = _mm256_and_si256(in, _mm256_cmpgt_epi64(end, lin));
      const __m256i v = _mm256_mask_i64gather_epi64(_mm256_setzero_si256(), cells, lin, readable, 1);
      const __m256i is_free = _mm256_cmpeq_epi64(_mm256_and_si256(v, low_byte), free_byte);
      ++w.iteration;
      // Lanes that ran their length, left the grid, met a voxel that is not free, or could not
      // gather (parked lanes are masked out).
      stop = (_mm256_movemask_pd(done) | (~_mm256_movemask_pd(_mm256_castsi256_pd(is_free)) & 0xF)) & live;
      if (__builtin_expect(stop != 0, 0)) break;
    }
    _mm256_store_pd(s.t[0], tx);
    _mm256_store_pd(s.t[1], ty);
    _mm256_store_pd(s.t[2], tz);
    _mm256_store_pd(s.t_now, t);
    _mm256_store_si256(reinterpret_cast<__m256i*>(s.lin), lin);
    _mm256_store_si256(reinterpret_cast<__m256i*>(s.count), count);
    w.settle(stop, _mm256_movemask_pd(done));
  }
  w.finish();
}

}  // namespace

bool rayLanesSupported(RayLanes lanes) {
  switch (lanes) {
    case RayLanes::none: return true;
    case RayLanes::avx2: return __builtin_cpu_supports("avx2");
  }
  return false;
}

RayLanes bestRayLanes() {
  static const RayLanes best = rayLanesSupported(RayLanes::avx2) ? RayLanes::avx2 : RayLanes::none;
  return best;
}

void castRays(const VoxelGrid& grid, std::span<const RayQuery> queries, std::vector<RayHit>& hits, RayLanes lanes) {
  const Index3& d = grid.dims();
  if (lanes == RayLanes::none || !rayLanesSupported(lanes) || queries.size() < 2 || grid.cells().size() < 8 ||
      d.x() >= kMaxDim || d.y() >= kMaxDim || d.z() >= kMaxDim)
    return castRaysOneByOne(grid, queries, hits);
  hits.resize(queries.size());
  castAvx2(grid, queries, hits);
}
#else
bool rayLanesSupported(RayLanes lanes) { return lanes == RayLanes::none; }
RayLanes bestRayLanes() { return RayLanes::none; }
void castRays(const VoxelGrid& grid, std::span<const RayQuery> queries, std::vector<RayHit>& hits, RayLanes) {
  castRaysOneByOne(grid, queries, hits);
}
#endif

}  // namespace mmm::map
