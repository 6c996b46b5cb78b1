// The meeting planner's benchmark (issue 7; paper V-A-2, Fig. 8): the paper's three cases (3 robots
// with 30-35 super viewpoints, 6 with 45-60, 10 with 100-120), 20 instances each in 100 x 100 m
// worlds with 100-150 obstacles (mmm-world; five worlds, the instances spread over them), robots
// and super viewpoints at random free points reachable from the start,
// travel lengths by Dijkstra on the world's free cells at robot height (8-connected, 0.5 m cells).
// For each strategy: the cost J (sum of route times, 1 m/s) and the solve time with the default 50 ms
// budget; for Furthest (the paper's choice) the gap to a 10 s run of our own search (CBC does not
// finish these sizes in 10 minutes; the small instances below are the exact case). Then small
// instances (up to 3 robots, 10 super viewpoints), solved exactly: the time.
// --lonely: instead, lonely routes (20, 40 and 60 super viewpoints on the same floors, the robot and
// the meeting at random cells, 200-800 s more than the direct time to the meeting, 20 passes as
// mmm-sim plans), solved with --urgency 0 and 100 s side by side: the solve time and the route's score.
// Usage: bench_plan [--instances N] [--reference-ms MS] [--budget-ms MS (the planner's, 50)] [--case 0|1|2 (one case, no small instances)] [--lonely]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <queue>
#include <random>
#include <string>
#include <vector>

#include "plan/routing.hpp"
#include "world/world.hpp"

namespace {

using namespace mmm;
using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

struct Grid2 {
  int w = 0, h = 0;
  double cell = 0.5;
  std::vector<std::uint8_t> free;
};

// The world's floor plan at robot height, 0.5 m cells (free when every 0.1 m voxel in it is free).
Grid2 floorPlan(const world::World& w) {
  Grid2 g;
  const auto& v = w.grid;
  const int step = int(std::lround(g.cell / v.resolution()));
  g.w = v.dims().x() / step;
  g.h = v.dims().y() / step;
  g.free.assign(std::size_t(g.w * g.h), 0);
  const int k = v.indexOf(w.start).z();
  for (int y = 0; y < g.h; ++y)
    for (int x = 0; x < g.w; ++x) {
      bool ok = true;
      for (int j = 0; j < step && ok; ++j)
        for (int i = 0; i < step && ok; ++i) ok = v.at({x * step + i, y * step + j, k}) == map::Occupancy::free;
      g.free[std::size_t(y * g.w + x)] = ok;
    }
  return g;
}

std::vector<double> dijkstra(const Grid2& g, int from) {
  std::vector<double> d(g.free.size(), plan::kUnreachable);
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> q;
  d[std::size_t(from)] = 0;
  q.push({0, from});
  const double diag = std::sqrt(2.0) * g.cell;
  while (!q.empty()) {
    const auto [dist, c] = q.top();
    q.pop();
    if (dist > d[std::size_t(c)]) continue;
    const int x = c % g.w, y = c / g.w;
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        if (!dx && !dy) continue;
        const int nx = x + dx, ny = y + dy;
        if (nx < 0 || ny < 0 || nx >= g.w || ny >= g.h || !g.free[std::size_t(ny * g.w + nx)]) continue;
        if (dx && dy && (!g.free[std::size_t(y * g.w + nx)] || !g.free[std::size_t(ny * g.w + x)])) continue;  // no corner cutting
        const double nd = dist + (dx && dy ? diag : g.cell);
        if (nd < d[std::size_t(ny * g.w + nx)]) d[std::size_t(ny * g.w + nx)] = nd, q.push({nd, ny * g.w + nx});
      }
  }
  return d;
}

// A 100 x 100 m world with 100-150 obstacles, its floor plan and the cells reachable from its start.
struct Floor {
  Grid2 grid;
  std::vector<int> cells;
};
Floor makeFloor(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  world::WorldSpec spec;
  spec.size = Vec3(100, 100, 3);
  spec.obstacles = 100 + int(rng() % 51);
  spec.seed = seed;
  const world::World w = world::generateWorld(spec);
  Floor f{floorPlan(w), {}};
  const int start = int(std::floor(w.start.y() / f.grid.cell)) * f.grid.w + int(std::floor(w.start.x() / f.grid.cell));
  const auto reach = dijkstra(f.grid, start);
  for (std::size_t c = 0; c < reach.size(); ++c)
    if (reach[c] != plan::kUnreachable) f.cells.push_back(int(c));
  return f;
}

// Robots and nodes at random reachable cells of `f`.
plan::MeetingInstance makeInstance(const Floor& f, std::mt19937_64& rng, std::size_t robots, std::size_t nodes) {
  std::vector<int> terms;
  for (std::size_t i = 0; i < robots + nodes; ++i) terms.push_back(f.cells[rng() % f.cells.size()]);
  plan::MeetingInstance inst;
  inst.robots = robots;
  inst.nodes = nodes;
  inst.speed.assign(robots, 1.0);
  const std::size_t T = robots + nodes;
  inst.length.resize(T * T);
  for (std::size_t a = 0; a < T; ++a) {
    const auto d = dijkstra(f.grid, terms[a]);
    for (std::size_t b = 0; b < T; ++b) inst.length[a * T + b] = d[std::size_t(terms[b])];
  }
  return inst;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}
double maxOf(const std::vector<double>& v) { return v.empty() ? 0 : *std::max_element(v.begin(), v.end()); }

// A lonely instance on `f`: the robot, the meeting and `nodes` super viewpoints at random reachable
// cells, values of 0.5-10 m^2, a budget of the direct time and 200-800 s (1 m/s; mmm-sim's missions
// leave robots minutes, and routes of 10-40 visits).
plan::LonelyInstance makeLonely(const Floor& f, std::mt19937_64& rng, std::size_t nodes) {
  const auto m = makeInstance(f, rng, 2, nodes);  // terminals: robot, meeting, then the nodes
  plan::LonelyInstance inst;
  inst.nodes = nodes;
  inst.time = m.length;
  for (std::size_t v = 0; v < nodes; ++v) inst.value.push_back(0.5 + double(rng() % 96) / 10);
  inst.budget = inst.at(0, 1) + 200 + double(rng() % 601);
  return inst;
}

int lonelyBench(const std::vector<Floor>& floors, int instances) {
  std::printf("| super viewpoints | visits (median) | solve median, urgency 0 (ms) | urgency 100 s (ms) | ratio | max, urgency 100 s (ms) | score, urgency 100 over 0 (median) | route time, 100 over 0 (median) |\n|---|---|---|---|---|---|---|---|\n");
  for (std::size_t nodes : {20, 40, 60}) {
    std::mt19937_64 rng(nodes);
    std::vector<double> ms[2], score_ratio, time_ratio, visits;
    for (int n = 0; n < instances; ++n) {
      auto inst = makeLonely(floors[std::size_t(n) % floors.size()], rng, nodes);
      plan::SolveOptions o;
      o.pass_limit = 20;
      plan::LonelyRoute r[2];
      for (int u = 0; u < 2; ++u) {  // side by side, the quickest order first
        inst.urgency = u ? 100 : 0;
        const auto t0 = Clock::now();
        r[u] = plan::planLonely(inst, {}, o);
        ms[u].push_back(msSince(t0));
      }
      plan::LonelyRoute quick = r[0];
      inst.urgency = 100;
      plan::evaluate(inst, quick);  // the quickest order's score by the urgency
      if (quick.score > 0) score_ratio.push_back(r[1].score / quick.score);
      if (r[0].time > 0) time_ratio.push_back(r[1].time / r[0].time);
      visits.push_back(double(r[1].visit.size()));
    }
    std::printf("| %zu | %.0f | %.2f | %.2f | %.2f | %.2f | %.3f | %.3f |\n", nodes, median(visits), median(ms[0]), median(ms[1]), median(ms[1]) / median(ms[0]), maxOf(ms[1]),
                median(score_ratio), median(time_ratio));
    std::fflush(stdout);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  int instances = 20, only_case = -1;
  double reference_ms = 10000, budget_ms = 50;
  bool lonely = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--instances" && i + 1 < argc) instances = std::atoi(argv[++i]);
    else if (a == "--reference-ms" && i + 1 < argc) reference_ms = std::atof(argv[++i]);
    else if (a == "--budget-ms" && i + 1 < argc) budget_ms = std::atof(argv[++i]);
    else if (a == "--case" && i + 1 < argc) only_case = std::atoi(argv[++i]);
    else if (a == "--lonely") lonely = true;
    else {
      std::fprintf(stderr, "usage: bench_plan [--instances N] [--reference-ms MS] [--budget-ms MS] [--case 0|1|2] [--lonely]\n");
      return 64;
    }
  }
  struct Case {
    std::size_t robots, lo, hi;
  };
  const std::vector<Case> cases = {{3, 30, 35}, {6, 45, 60}, {10, 100, 120}};
  const char* names[] = {"furthest", "nearest", "shortest"};
  std::vector<Floor> floors;  // five worlds, the instances spread over them
  for (std::uint64_t seed = 1; seed <= 5; ++seed) floors.push_back(makeFloor(seed));
  if (lonely) return lonelyBench(floors, instances);
  std::printf("| case | strategy | J median (s) | J mean (s) | solve median (ms) | solve max (ms) | Furthest's gap to the %.0f s run: median, max |\n",
              reference_ms / 1000);
  std::fprintf(stderr, "bench_plan: the planner's budget %.0f ms\n", budget_ms);
  std::printf("|---|---|---|---|---|---|---|\n");
  plan::SolveOptions solve;
  solve.time_budget_ms = budget_ms;
  for (std::size_t ci = 0; ci < cases.size(); ++ci) {
    if (only_case >= 0 && std::size_t(only_case) != ci) continue;
    const auto& c = cases[ci];
    std::vector<plan::MeetingInstance> set;
    std::mt19937_64 rng(c.robots);
    for (int n = 0; n < instances; ++n) set.push_back(makeInstance(floors[std::size_t(n) % floors.size()], rng, c.robots, c.lo + rng() % (c.hi - c.lo + 1)));
    std::vector<double> gaps;
    for (int s = 0; s < 3; ++s) {
      std::vector<double> cost, ms;
      for (const auto& inst : set) {
        const auto t0 = Clock::now();
        const auto p = plan::planMeeting(inst, plan::MeetingStrategy(s), solve);
        ms.push_back(msSince(t0));
        cost.push_back(p.cost);
        if (s == 0) {
          plan::SolveOptions ref;
          ref.time_budget_ms = reference_ms;
          const auto best = plan::planRoutes(inst, p.meeting, ref);
          gaps.push_back(100 * (p.cost / std::min(best.cost, p.cost) - 1));
        }
      }
      double mean = 0;
      for (double x : cost) mean += x / double(cost.size());
      char gap[64] = "";
      if (s == 0) std::snprintf(gap, sizeof gap, "%.2f%%, %.2f%%", median(gaps), maxOf(gaps));
      std::printf("| %zu robots, %zu-%zu super viewpoints | %s | %.0f | %.0f | %.1f | %.1f | %s |\n", c.robots, c.lo, c.hi, names[s], median(cost), mean,
                  median(ms), maxOf(ms), gap);
      std::fflush(stdout);
    }
  }
  if (only_case >= 0) return 0;
  // Small instances, solved exactly (the CBC-checked case of tests/test_plan.cpp).
  std::vector<double> small_ms[3];
  std::mt19937_64 rng(5);
  for (int n = 0; n < 100; ++n) {
    const std::size_t robots = 1 + rng() % 3, nodes = 1 + rng() % 10;
    const auto inst = makeInstance(floors[std::size_t(n) % floors.size()], rng, robots, nodes);
    for (int s = 0; s < 3; ++s) {
      const auto t0 = Clock::now();
      const auto p = plan::planMeeting(inst, plan::MeetingStrategy(s), {});
      small_ms[s].push_back(msSince(t0));
      if (!p.exact) std::fprintf(stderr, "bench_plan: a small instance was not solved exactly\n");
    }
  }
  std::printf("\n| small instances (1-3 robots, 1-10 super viewpoints), 100, exact | furthest | nearest | shortest |\n|---|---|---|---|\n");
  std::printf("| solve median (ms) | %.3f | %.3f | %.3f |\n", median(small_ms[0]), median(small_ms[1]), median(small_ms[2]));
  std::printf("| solve max (ms) | %.3f | %.3f | %.3f |\n", maxOf(small_ms[0]), maxOf(small_ms[1]), maxOf(small_ms[2]));
  return 0;
}
