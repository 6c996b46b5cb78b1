#include "map/cast_rays.hpp"

#include <bit>
#include <cmath>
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

// A walking ray's state as its lane holds it, set up before the walk (so a lane that stops takes
// the next ray by blending it in, without storing and reloading the others).
struct alignas(32) LaneStart {
  double t[3], dt[3], max_length;
  std::int64_t lin, stride[3];
  std::uint64_t count;
};

LaneStart laneStart(const RayWalk& w, double max_length, const Index3& dims) {
  LaneStart s;
  std::uint64_t c = kGuards;
  for (int a = 0; a < 3; ++a) {
    s.t[a] = w.t[a];
    s.dt[a] = w.dt[a];
    s.stride[a] = w.stride[a];
    // An axis the ray does not move along is never the nearest boundary (its distance is infinite).
    const std::uint64_t left = w.step[a] > 0   ? std::uint64_t(dims[a] - 1 - w.idx[a])
                               : w.step[a] < 0 ? std::uint64_t(w.idx[a])
                                               : kField;
    c |= left << kShift[a];
  }
  s.max_length = detail::walkLength(max_length);
  s.lin = w.lin;
  s.count = c;
  return s;
}

// An empty lane: it never stops (an infinite length, a free voxel that it never leaves) and is
// masked out of the gathers.
constexpr LaneStart kParked = {{0, 0, 0}, {0, 0, 0}, std::numeric_limits<double>::infinity(), 0, {0, 0, 0}, kGuards};

// The lanes' registers.
struct Registers {
  __m256d tx, ty, tz, dx, dy, dz, len;
  __m256i lin, sx, sy, sz, count;
};

// Lane l's ray replaced by `s`: each register blended with the value broadcast.
__attribute__((target("avx2"), always_inline)) inline void blendIn(Registers& r, int l, const LaneStart& s) {
  const __m256i m = _mm256_cmpeq_epi64(_mm256_setr_epi64x(0, 1, 2, 3), _mm256_set1_epi64x(l));
  const __m256d md = _mm256_castsi256_pd(m);
  r.tx = _mm256_blendv_pd(r.tx, _mm256_broadcast_sd(&s.t[0]), md);
  r.ty = _mm256_blendv_pd(r.ty, _mm256_broadcast_sd(&s.t[1]), md);
  r.tz = _mm256_blendv_pd(r.tz, _mm256_broadcast_sd(&s.t[2]), md);
  r.dx = _mm256_blendv_pd(r.dx, _mm256_broadcast_sd(&s.dt[0]), md);
  r.dy = _mm256_blendv_pd(r.dy, _mm256_broadcast_sd(&s.dt[1]), md);
  r.dz = _mm256_blendv_pd(r.dz, _mm256_broadcast_sd(&s.dt[2]), md);
  r.len = _mm256_blendv_pd(r.len, _mm256_broadcast_sd(&s.max_length), md);
  r.lin = _mm256_blendv_epi8(r.lin, _mm256_set1_epi64x(s.lin), m);
  r.sx = _mm256_blendv_epi8(r.sx, _mm256_set1_epi64x(s.stride[0]), m);
  r.sy = _mm256_blendv_epi8(r.sy, _mm256_set1_epi64x(s.stride[1]), m);
  r.sz = _mm256_blendv_epi8(r.sz, _mm256_set1_epi64x(s.stride[2]), m);
  r.count = _mm256_blendv_epi8(r.count, _mm256_set1_epi64x(std::int64_t(s.count)), m);
}

// Four lanes of AVX2.
__attribute__((target("avx2"))) void castAvx2(const VoxelGrid& g, std::span<const RayQuery> q, std::vector<RayHit>& hits) {
  const Index3 dims = g.dims();
  // The starts of the rays that walk; the others stop in their first voxel and are answered here.
  std::vector<LaneStart> starts;
  std::vector<std::uint32_t> walker;  // their queries
  starts.reserve(q.size());
  walker.reserve(q.size());
  for (std::size_t i = 0; i < q.size(); ++i) {
    RayWalk w{};
    if (detail::startWalk(g, q[i].from, q[i].dir, w, hits[i])) {
      starts.push_back(laneStart(w, q[i].max_length, dims));
      walker.push_back(std::uint32_t(i));
    }
  }
  const std::size_t n = starts.size();
  std::size_t next = 0;
  constexpr int kLanes = 4;
  std::uint32_t lane_ray[kLanes] = {0, 0, 0, 0};  // index into starts
  std::uint32_t first_iteration[kLanes] = {0, 0, 0, 0};
  int live = 0;

  // Every lane blended in from nothing: its first ray, or parked.
  Registers r{};
  for (int l = 0; l < kLanes; ++l) {
    if (next < n) {
      lane_ray[l] = std::uint32_t(next);
      live |= 1 << l;
      blendIn(r, l, starts[next++]);
    } else {
      blendIn(r, l, kParked);
    }
  }
  __m256d &tx = r.tx, &ty = r.ty, &tz = r.tz, &dx = r.dx, &dy = r.dy, &dz = r.dz, &len = r.len;
  __m256i &lin = r.lin, &sx = r.sx, &sy = r.sy, &sz = r.sz, &count = r.count;

  const std::uint8_t* bytes = g.cells().data();
  const auto* cells = reinterpret_cast<const long long*>(bytes);
  const __m256i guards = _mm256_set1_epi64x(std::int64_t(kGuards));
  const __m256i one_x = _mm256_set1_epi64x(std::int64_t(1ull << kShift[0]));
  const __m256i one_y = _mm256_set1_epi64x(std::int64_t(1ull << kShift[1]));
  const __m256i one_z = _mm256_set1_epi64x(std::int64_t(1ull << kShift[2]));
  const __m256i low_byte = _mm256_set1_epi64x(0xFF);
  const __m256i free_byte = _mm256_set1_epi64x(std::int64_t(Occupancy::free));
  // 8-byte gathers read up to 7 bytes past a voxel: lanes that close to the end read on their own.
  const __m256i end = _mm256_set1_epi64x(std::int64_t(g.cells().size()) - 7);
  std::uint32_t iteration = 0;
  // The vector loop runs while two or more lanes walk.
  while (live & (live - 1)) {
    // The one-ray step, lane by lane: x first when tx < ty and tx < tz, else y when ty < tz, else z;
    // t = std::min(tx, std::min(ty, tz)) with std::min's operand order (b < a ? b : a).
    const __m256d x_first = _mm256_cmp_pd(tx, ty, _CMP_LT_OQ);
    const __m256d cx = _mm256_and_pd(x_first, _mm256_cmp_pd(tx, tz, _CMP_LT_OQ));
    const __m256d cy = _mm256_andnot_pd(x_first, _mm256_cmp_pd(ty, tz, _CMP_LT_OQ));
    const __m256d t = _mm256_min_pd(_mm256_min_pd(tz, ty), tx);
    const __m256d done = _mm256_cmp_pd(t, len, _CMP_GE_OQ);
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
    ++iteration;
    // Lanes that ran their length, left the grid, met a voxel that is not free, or could not
    // gather (parked lanes are masked out).
    const int ran_out = _mm256_movemask_pd(done);
    const int stop = (ran_out | (~_mm256_movemask_pd(_mm256_castsi256_pd(is_free)) & 0xF)) & live;
    if (__builtin_expect(stop == 0, 1)) continue;
    alignas(32) double t_now[kLanes];
    alignas(32) std::int64_t lin_now[kLanes];
    alignas(32) std::uint64_t count_now[kLanes];
    _mm256_store_pd(t_now, t);
    _mm256_store_si256(reinterpret_cast<__m256i*>(lin_now), lin);
    _mm256_store_si256(reinterpret_cast<__m256i*>(count_now), count);
    for (int l = 0; l < kLanes; ++l) {
      if (!(stop >> l & 1)) continue;
      RayHit& h = hits[walker[lane_ray[l]]];
      // The steps the one-ray walk counts: the first voxel, one per step taken (none in the
      // iteration that ran the length out).
      const std::uint32_t iterations = iteration - first_iteration[l];
      if (ran_out >> l & 1) {
        h.stop = Occupancy::free;
        h.distance = starts[lane_ray[l]].max_length;
        h.steps = iterations;  // 1 + (iterations - 1)
      } else {
        const bool inside = ((count_now[l] & kGuards) == kGuards);
        const Occupancy c = inside ? Occupancy(bytes[lin_now[l]]) : Occupancy::unknown;
        if (c == Occupancy::free) continue;  // near the end of the cells, not gathered: walk on
        h.stop = c;
        h.distance = t_now[l];
        h.steps = 1 + iterations;
      }
      if (next < n) {
        lane_ray[l] = std::uint32_t(next);
        first_iteration[l] = iteration;
        blendIn(r, l, starts[next++]);
      } else {
        live &= ~(1 << l);
        blendIn(r, l, kParked);
      }
    }
  }
  // The last ray walks alone, from where its lane left it.
  if (live) {
    const int l = std::countr_zero(unsigned(live));
    alignas(32) double t3[3][kLanes];
    alignas(32) std::int64_t lin_now[kLanes];
    alignas(32) std::uint64_t count_now[kLanes];
    _mm256_store_pd(t3[0], tx);
    _mm256_store_pd(t3[1], ty);
    _mm256_store_pd(t3[2], tz);
    _mm256_store_si256(reinterpret_cast<__m256i*>(lin_now), lin);
    _mm256_store_si256(reinterpret_cast<__m256i*>(count_now), count);
    const std::uint32_t i = walker[lane_ray[l]];
    RayWalk w{};
    RayHit& h = hits[i];
    detail::startWalk(g, q[i].from, q[i].dir, w, h);  // the steps' signs and strides
    for (int a = 0; a < 3; ++a) {
      w.t[a] = t3[a][l];
      const int left = int((count_now[l] >> kShift[a]) & kField);
      if (w.step[a] > 0) w.idx[a] = dims[a] - 1 - left;
      if (w.step[a] < 0) w.idx[a] = left;
    }
    w.lin = lin_now[l];
    h.steps = 1 + (iteration - first_iteration[l]);
    detail::finishWalk(g, w, q[i].max_length, h);
  }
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
