// The planners (issue 7) against independent references: the paper's integer program written out
// for CBC (Debian coinor-cbc) on many seeded small instances, brute force for lonely routes, and the
// properties every lonely route must keep (deadline, reachability, never worse than its warm start).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <random>
#include <set>
#include <sstream>

#include "cbc_reference.hpp"
#include "freespace/cast_polytope.hpp"
#include "frontier/environment_library.hpp"
#include "frontier/mesh_table.hpp"
#include "plan/pose_graph.hpp"
#include "world/world.hpp"
#include "plan/plan_library.hpp"
#include "plan/routing.hpp"
#include "support.hpp"

namespace mmm {
namespace {

using test::cbcOptimum;

using plan::kUnreachable;

// Shortest paths over a random geometric graph (Floyd-Warshall): metric, like the pose graph's.
std::vector<double> metricLengths(std::mt19937_64& rng, std::size_t n, double side, bool holes) {
  std::uniform_real_distribution<double> u(0, side);
  std::vector<std::array<double, 2>> p(n);
  for (auto& x : p) x = {u(rng), u(rng)};
  std::vector<double> d(n * n, kUnreachable);
  for (std::size_t i = 0; i < n; ++i) {
    d[i * n + i] = 0;
    for (std::size_t j = 0; j < n; ++j) {
      if (i == j) continue;
      const double e = std::hypot(p[i][0] - p[j][0], p[i][1] - p[j][1]);
      // Obstacles: some direct links are missing, others detour.
      if (holes && rng() % 3 == 0) continue;
      d[i * n + j] = e * (1.0 + 0.3 * double(rng() % 4) / 4);
      d[j * n + i] = std::min(d[j * n + i], d[i * n + j]);
      d[i * n + j] = d[j * n + i];
    }
  }
  for (std::size_t k = 0; k < n; ++k)
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t j = 0; j < n; ++j) d[i * n + j] = std::min(d[i * n + j], d[i * n + k] + d[k * n + j]);
  return d;
}

plan::MeetingInstance randomMeeting(std::mt19937_64& rng, std::size_t robots, std::size_t nodes, double weight) {
  plan::MeetingInstance inst;
  inst.robots = robots;
  inst.nodes = nodes;
  inst.length = metricLengths(rng, robots + nodes, 50, true);
  for (std::size_t k = 0; k < robots; ++k) inst.speed.push_back(0.5 + double(rng() % 4) * 0.5);
  inst.makespan_weight = weight;
  return inst;
}

bool haveCbc() { return test::run("command -v cbc").code == 0; }

// Every node routed once (the meeting by all), each route ends at the meeting: a valid plan.
void expectValid(const plan::MeetingInstance& inst, const plan::MeetingPlan& p) {
  std::vector<int> seen(inst.nodes, 0);
  for (const auto& r : p.routes)
    for (auto v : r) ++seen[v];
  for (auto v : p.unreachable) ++seen[v];
  for (std::uint32_t v = 0; v < inst.nodes; ++v) EXPECT_EQ(seen[v], v == p.meeting ? 0 : 1) << "node " << v;
  plan::MeetingPlan again = p;
  plan::evaluate(inst, again);
  EXPECT_NEAR(again.cost, p.cost, 1e-9);
  EXPECT_LT(p.cost, kUnreachable);
}

TEST(MeetingPlanner, EqualsCbcOptimumOnSmallInstances) {
  if (!haveCbc()) GTEST_SKIP() << "cbc (Debian coinor-cbc) is not installed";
  test::TempDir dir;
  std::mt19937_64 rng(42);
  int id = 0;
  const int instances = test::scaled(24, 8);
  for (int n = 0; n < instances; ++n) {
    const std::size_t robots = 1 + rng() % 3, nodes = 1 + rng() % 10;
    const double weight = n % 4 == 3 ? 0.5 : 0.0;
    const auto inst = randomMeeting(rng, robots, nodes, weight);
    SCOPED_TRACE("instance " + std::to_string(n) + ": " + std::to_string(robots) + " robots, " + std::to_string(nodes) + " nodes, weight " +
                 std::to_string(weight));
    const auto shortest = plan::planMeeting(inst, plan::MeetingStrategy::shortest);
    expectValid(inst, shortest);
    EXPECT_TRUE(shortest.exact);
    const double joint = cbcOptimum(inst, -1, dir, id++);
    EXPECT_NEAR(shortest.cost, joint, 1e-6 * std::max(1.0, joint));
    for (auto s : {plan::MeetingStrategy::furthest, plan::MeetingStrategy::nearest}) {
      const auto p = plan::planMeeting(inst, s);
      expectValid(inst, p);
      EXPECT_GE(p.cost, shortest.cost - 1e-9);  // Shortest is the optimum over rendezvous
      EXPECT_NEAR(p.cost, cbcOptimum(inst, int(p.meeting), dir, id++), 1e-6 * std::max(1.0, p.cost));
    }
  }
}

// The local search alone (no exact solver) on the same small instances: within a few percent of the
// optimum, and valid.
TEST(MeetingPlanner, GuidedLocalSearchNearTheOptimum) {
  std::mt19937_64 rng(7);
  double worst = 0;
  for (int n = 0; n < 40; ++n) {
    const auto inst = randomMeeting(rng, 1 + rng() % 3, 4 + rng() % 7, 0.0);
    const auto m = plan::chooseMeeting(inst, plan::MeetingStrategy::furthest);
    const auto exact = plan::planRoutes(inst, m);
    plan::SolveOptions o;
    o.exact_limit = 0;
    o.time_budget_ms = 20;
    const auto gls = plan::planRoutes(inst, m, o);
    EXPECT_FALSE(gls.exact);
    expectValid(inst, gls);
    EXPECT_GE(gls.cost, exact.cost - 1e-9);
    worst = std::max(worst, gls.cost / exact.cost - 1);
  }
  EXPECT_LT(worst, 0.05);
  RecordProperty("gls_worst_gap_pct", std::to_string(100 * worst));
}

TEST(MeetingPlanner, LargeInstancesAreValidAndBeatTheConstruction) {
  std::mt19937_64 rng(9);
  for (int n = 0; n < 3; ++n) {
    auto inst = randomMeeting(rng, 10, 120, n == 2 ? 100.0 : 0.0);
    plan::SolveOptions o;
    o.time_budget_ms = 50;
    const auto p = plan::planMeeting(inst, plan::MeetingStrategy::furthest, o);
    expectValid(inst, p);
    EXPECT_FALSE(p.exact);
    EXPECT_GT(p.iterations, 0u);
  }
}

// JSON inputs the fuzzer (fuzz/fuzz_json.cpp) found escaping as other exceptions: a number too large
// for any type (nlohmann's out_of_range 406) and a value of the wrong type where a default applies.
TEST(PlanInputs, MalformedJsonIsADataErrorNamingTheFile) {
  auto refused = [](const std::function<void()>& f, const std::string& what) {
    try {
      f();
      ADD_FAILURE() << what << ": accepted";
    } catch (const DataError& e) {
      EXPECT_NE(std::string(e.what()).find(".json"), std::string::npos) << what << ": " << e.what();
    } catch (const std::exception& e) {
      ADD_FAILURE() << what << ": " << typeid(e).name() << ": " << e.what();
    }
  };
  const std::string huge = "5E" + std::string(80, '5') + "[o5{E,";
  refused([&] { plan::parseRobots(huge, "robots.json"); }, "an overflowing number");
  refused([&] { plan::parseRobots(R"({"robots": [{"id": 1, "position": [1e999, 0, 0]}]})", "robots.json"); }, "1e999");
  refused([&] { plan::parseMatrixInstance(R"({"problem": 3, "nodes": []})", "instance.json"); }, "problem: 3");
  refused([&] { plan::parseMatrixInstance(huge, "instance.json"); }, "an overflowing number");
  refused([&] { plan::parseMatrixInstance("", "instance.json"); }, "empty");
}

TEST(MeetingPlanner, BadInput) {
  plan::MeetingInstance inst;
  inst.robots = 2;
  inst.nodes = 2;
  inst.speed = {1, 1};
  inst.length.assign(16, kUnreachable);
  for (int i = 0; i < 4; ++i) inst.length[i * 4 + i] = 0;
  EXPECT_THROW(plan::chooseMeeting(inst, plan::MeetingStrategy::furthest), Error);
  EXPECT_THROW(plan::planMeeting(inst, plan::MeetingStrategy::shortest), Error);
  // A node nobody can reach is left out, reported.
  inst.length[0 * 4 + 2] = inst.length[2 * 4 + 0] = 3;
  inst.length[1 * 4 + 2] = inst.length[2 * 4 + 1] = 4;
  const auto p = plan::planMeeting(inst, plan::MeetingStrategy::nearest);
  EXPECT_EQ(p.meeting, 0u);
  EXPECT_EQ(p.unreachable, std::vector<std::uint32_t>{1});
  EXPECT_DOUBLE_EQ(p.total, 7);
}

plan::LonelyInstance randomLonely(std::mt19937_64& rng, std::size_t nodes) {
  plan::LonelyInstance inst;
  inst.nodes = nodes;
  inst.time = metricLengths(rng, nodes + 2, 40, true);
  // Some nodes cut off entirely (unreachable).
  for (std::size_t v = 0; v < nodes; ++v)
    if (rng() % 8 == 0)
      for (std::size_t t = 0; t < nodes + 2; ++t)
        if (t != v + 2) inst.time[(v + 2) * (nodes + 2) + t] = inst.time[t * (nodes + 2) + v + 2] = kUnreachable;
  // The robot and the meeting stay connected.
  if (inst.at(0, 1) == kUnreachable) inst.time[1] = inst.time[nodes + 2] = 30;
  for (std::size_t v = 0; v < nodes; ++v) inst.value.push_back(rng() % 5 == 0 ? -1.0 : double(rng() % 100) / 10);
  inst.budget = inst.at(0, 1) * (0.8 + double(rng() % 40) / 10);
  return inst;
}

// Brute force: every ordered subset.
double bruteForceLonely(const plan::LonelyInstance& inst) {
  double best = 0;
  std::vector<std::uint32_t> route;
  std::vector<bool> used(inst.nodes, false);
  std::function<void(std::size_t, double, double)> go = [&](std::size_t at, double t, double value) {
    if (t + inst.at(at, 1) <= inst.budget) best = std::max(best, value);
    for (std::uint32_t v = 0; v < inst.nodes; ++v) {
      if (used[v] || inst.at(at, v + 2) == kUnreachable || t + inst.at(at, v + 2) > inst.budget) continue;
      used[v] = true;
      go(v + 2, t + inst.at(at, v + 2), value + inst.value[v]);
      used[v] = false;
    }
  };
  go(0, 0, 0);
  return best;
}

TEST(LonelyPlanner, ThousandRandomInstancesKeepTheDeadlineAndTheWarmStart) {
  std::mt19937_64 rng(11);
  std::size_t late = 0, exact_checked = 0, warm_kept = 0, warm_replaced = 0, worthless_offered = 0;
  for (int n = 0; n < 1000; ++n) {
    const std::size_t nodes = rng() % 26;
    const auto inst = randomLonely(rng, nodes);
    // A warm start: distinct nodes in a random order; kept as it is when it makes the deadline
    // (then the result must be worth at least as much), else garbled on purpose (repeats, nodes out
    // of range, unreachable ones) to exercise the repair.
    std::vector<std::uint32_t> warm;
    for (std::uint32_t v = 0; v < nodes; ++v)
      if (rng() % 3 == 0) warm.push_back(v);
    std::shuffle(warm.begin(), warm.end(), rng);
    plan::LonelyRoute given{warm};
    plan::evaluate(inst, given);
    const bool feasible = given.time <= inst.budget;
    if (!feasible) {
      warm.push_back(std::uint32_t(nodes + 3));
      if (!warm.empty()) warm.push_back(warm.front());
    }
    plan::SolveOptions o;
    o.time_budget_ms = 2;
    if (n % 2) o.exact_limit = 0;  // half of them by the local search alone
    const auto r = plan::planLonely(inst, warm, o);
    SCOPED_TRACE("instance " + std::to_string(n));
    // Never an unreachable leg, never a node twice, never a node worth nothing (a detour for
    // nothing, even when the warm start offers it and it fits).
    ASSERT_LT(r.time, kUnreachable);
    std::vector<bool> seen(nodes, false);
    for (auto v : r.visit) {
      ASSERT_LT(v, nodes);
      ASSERT_FALSE(seen[v]);
      ASSERT_GT(inst.value[v], 0) << "node " << v;
      seen[v] = true;
    }
    if (feasible && std::any_of(warm.begin(), warm.end(), [&](std::uint32_t v) { return inst.value[v] <= 0; })) ++worthless_offered;
    if (inst.at(0, 1) > inst.budget) {
      EXPECT_TRUE(r.late);
      EXPECT_TRUE(r.visit.empty());
      ++late;
      continue;
    }
    EXPECT_FALSE(r.late);
    EXPECT_LE(r.time, inst.budget + 1e-9);
    if (feasible) {
      ++warm_kept;
      EXPECT_GE(r.value, given.value - 1e-9);
      // Another route replaces the warm start (less its nodes worth nothing) only when it is better.
      plan::LonelyRoute repaired;
      for (auto v : warm)
        if (inst.value[v] > 0) repaired.visit.push_back(v);
      plan::evaluate(inst, repaired);
      if (repaired.time <= inst.budget && r.visit != repaired.visit) {
        ++warm_replaced;
        EXPECT_TRUE(r.value > repaired.value + 1e-9 || (r.value >= repaired.value - 1e-9 && r.time < repaired.time - 1e-9))
            << "value " << r.value << " against " << repaired.value << ", time " << r.time << " against " << repaired.time;
      }
    }
    if (nodes <= 7) {
      ++exact_checked;
      const double best = bruteForceLonely(inst);
      if (r.exact) {
        EXPECT_NEAR(r.value, best, 1e-9);
      } else {
        EXPECT_LE(r.value, best + 1e-9);
      }
    }
  }
  EXPECT_GT(late, 0u);
  EXPECT_GT(exact_checked, 50u);
  EXPECT_GT(warm_kept, 100u);
  EXPECT_GT(worthless_offered, 50u);
  EXPECT_GT(warm_replaced, 50u);
}

// Two trips out from the robot and back, in either order: the same time to the bit (as when legs
// between far super viewpoints are priced by way of the robot). The warm start's order stays, by the
// exact solver and by the search alike: a tie broken the other way at each replan turned a robot back
// and forth between two scans (large world, 3 robots, seed 5).
TEST(LonelyPlanner, ATiedRouteDoesNotReplaceTheWarmStart) {
  plan::LonelyInstance inst;
  inst.nodes = 2;  // terminals: robot 0, meeting 1, east 2, west 3
  inst.time = {0, 30, 10, 10,
               30, 0, 25, 25,
               10, 25, 0, 20,
               10, 25, 20, 0};
  inst.value = {1, 1};
  inst.budget = 100;
  for (std::size_t limit : {std::size_t(12), std::size_t(0)}) {
    plan::SolveOptions o;
    o.exact_limit = limit;
    for (const std::vector<std::uint32_t>& warm : {std::vector<std::uint32_t>{0, 1}, std::vector<std::uint32_t>{1, 0}}) {
      const auto r = plan::planLonely(inst, warm, o);
      EXPECT_EQ(r.visit, warm) << "exact limit " << limit;
      EXPECT_DOUBLE_EQ(r.time, 55);
    }
  }
  // A quicker order does replace it: the meeting lies nearer the west.
  inst.time[3 * 4 + 1] = inst.time[1 * 4 + 3] = 15;
  for (std::size_t limit : {std::size_t(12), std::size_t(0)}) {
    plan::SolveOptions o;
    o.exact_limit = limit;
    const auto r = plan::planLonely(inst, {1, 0}, o);
    EXPECT_EQ(r.visit, (std::vector<std::uint32_t>{0, 1})) << "exact limit " << limit;
    EXPECT_DOUBLE_EQ(r.time, 45);
  }
}

// The score of `visit` by the instance's urgency, summed independently of the planner: each visit's
// value times exp(-arrival / urgency).
double urgencyScore(const plan::LonelyInstance& inst, const std::vector<std::uint32_t>& visit, double* time = nullptr) {
  double t = 0, score = 0;
  std::size_t at = 0;
  for (auto v : visit) {
    t += inst.at(at, v + 2);
    score += inst.value[v] * std::exp(-t / inst.urgency);
    at = v + 2;
  }
  if (time) *time = t + inst.at(at, 1);
  return score;
}

// The hole of `medium`, 2 robots, seed 11: the robot (0 m) was sent to a hole 20 m toward the
// rendezvous (100 m), and found new frontiers 30 m the other way. The quickest order leaves the hole
// for the way back; by urgency it comes first, unless the deadline allows only the quickest order.
TEST(LonelyPlanner, UrgencyVisitsWhatIsNearFirstWithinTheDeadline) {
  plan::LonelyInstance inst;
  inst.nodes = 2;  // terminals: robot 0 (x = 0), meeting 1 (x = 100), hole 2 (x = 20), west 3 (x = -30)
  const double x[4] = {0, 100, 20, -30};
  for (int a = 0; a < 4; ++a)
    for (int b = 0; b < 4; ++b) inst.time.push_back(std::abs(x[a] - x[b]));
  inst.value = {1, 1};
  inst.budget = 250;
  for (std::size_t limit : {std::size_t(12), std::size_t(0)}) {
    SCOPED_TRACE(limit);
    plan::SolveOptions o;
    o.exact_limit = limit;
    o.pass_limit = 20;
    inst.urgency = 0;
    const auto quick = plan::planLonely(inst, {}, o);
    EXPECT_EQ(quick.visit, (std::vector<std::uint32_t>{1, 0}));  // west, then the hole on the way
    EXPECT_DOUBLE_EQ(quick.time, 160);
    EXPECT_DOUBLE_EQ(quick.score, 2);
    inst.urgency = 100;
    const auto urgent = plan::planLonely(inst, {}, o);
    EXPECT_EQ(urgent.visit, (std::vector<std::uint32_t>{0, 1}));  // the hole first: e^-0.2 + e^-0.7 > e^-0.3 + e^-0.8
    EXPECT_DOUBLE_EQ(urgent.time, 200);
    EXPECT_NEAR(urgent.score, std::exp(-0.2) + std::exp(-0.7), 1e-12);
    EXPECT_DOUBLE_EQ(urgent.value, quick.value);
    // From either warm start the hole comes first: the urgent order is kept, the quicker one replaced.
    EXPECT_EQ(plan::planLonely(inst, {0, 1}, o).visit, (std::vector<std::uint32_t>{0, 1}));
    EXPECT_EQ(plan::planLonely(inst, {1, 0}, o).visit, (std::vector<std::uint32_t>{0, 1}));
    // 190 s: only the quickest order makes the meeting with both.
    inst.budget = 190;
    const auto tight = plan::planLonely(inst, {}, o);
    EXPECT_EQ(tight.visit, (std::vector<std::uint32_t>{1, 0}));
    EXPECT_LE(tight.time, 190);
    inst.budget = 250;
  }
}

// Random instances with an urgency: the planner chooses the same worth as without one (the urgency
// orders, it does not choose), keeps the deadline, scores at least what the quickest order's answer
// scores (and what the warm start does, unless the answer is worth more), and leaves no or-opt or 2-opt move that would raise
// the score within the deadline (checked by trying every one).
TEST(LonelyPlanner, UrgencyOrdersRandomRoutesToALocalOptimumWithinTheDeadline) {
  std::mt19937_64 rng(23);
  std::size_t reordered = 0, checked = 0;
  for (int n = 0; n < 400; ++n) {
    const std::size_t nodes = 2 + rng() % 20;
    auto inst = randomLonely(rng, nodes);
    std::vector<std::uint32_t> warm;
    for (std::uint32_t v = 0; v < nodes; ++v)
      if (rng() % 3 == 0 && inst.value[v] > 0) warm.push_back(v);
    std::shuffle(warm.begin(), warm.end(), rng);
    plan::SolveOptions o;
    o.pass_limit = 1000;  // the ordering runs to its end
    if (n % 2) o.exact_limit = 0;
    SCOPED_TRACE("instance " + std::to_string(n));
    inst.urgency = 0;
    const auto quick = plan::planLonely(inst, warm, o);
    inst.urgency = 5.0 + double(rng() % 100);
    const auto r = plan::planLonely(inst, warm, o);
    if (r.late) continue;
    ++checked;
    EXPECT_NEAR(r.value, quick.value, 1e-9);
    double t = 0;
    EXPECT_NEAR(r.score, urgencyScore(inst, r.visit, &t), 1e-12);
    EXPECT_DOUBLE_EQ(r.time, t);
    EXPECT_LE(r.time, inst.budget);
    EXPECT_GE(r.score, urgencyScore(inst, quick.visit) - 1e-9);
    // A warm start that makes the deadline is replaced only by a route worth more, or as much and
    // scoring higher (a route worth more may score less: its extra visits delay the others).
    double warm_time = 0, warm_value = 0;
    const double warm_score = urgencyScore(inst, warm, &warm_time);
    for (auto v : warm) warm_value += inst.value[v];
    if (warm_time <= inst.budget) {
      EXPECT_TRUE(r.value > warm_value + 1e-9 || r.score >= warm_score - 1e-9) << r.value << " " << warm_value << " " << r.score << " " << warm_score;
    }
    if (r.visit != quick.visit) ++reordered;
    const std::size_t m = r.visit.size();
    for (std::size_t i = 0; i < m; ++i)
      for (std::size_t j = 0; j < m; ++j) {
        if (i == j) continue;
        auto v = r.visit;
        const auto x = v[i];
        v.erase(v.begin() + std::ptrdiff_t(i));
        v.insert(v.begin() + std::ptrdiff_t(j), x);
        double vt = 0;
        const double s = urgencyScore(inst, v, &vt);
        EXPECT_FALSE(vt <= inst.budget && s > r.score + 1e-9) << "moving " << i << " to " << j << " scores " << s << " > " << r.score;
      }
    for (std::size_t i = 0; i + 1 < m; ++i)
      for (std::size_t j = i + 1; j < m; ++j) {
        auto v = r.visit;
        std::reverse(v.begin() + std::ptrdiff_t(i), v.begin() + std::ptrdiff_t(j + 1));
        double vt = 0;
        const double s = urgencyScore(inst, v, &vt);
        EXPECT_FALSE(vt <= inst.budget && s > r.score + 1e-9) << "reversing " << i << ".." << j << " scores " << s << " > " << r.score;
      }
  }
  EXPECT_GT(checked, 300u);
  EXPECT_GT(reordered, 50u) << "the urgency never changed an order: the test misses the rule";
}

TEST(LonelyPlanner, NoPathToTheMeetingIsAnError) {
  plan::LonelyInstance inst;
  inst.nodes = 0;
  inst.time = {0, kUnreachable, kUnreachable, 0};
  inst.budget = 10;
  EXPECT_THROW(plan::planLonely(inst), Error);
}


// The pose graph tests' setting: a 30 x 20 m world with 14 obstacles, a light sensor, and a walk
// whose next pose is a free point 1-4 m from the last, inside the library (so the graph is joined).
struct GraphScene {
  world::World w;
  freespace::StarOptions o;
  explicit GraphScene(std::uint64_t seed) : w(world::generateWorld([&] {
    world::WorldSpec spec;
    spec.size = Vec3(30, 20, 3);
    spec.obstacles = 14;
    spec.seed = seed;
    return spec;
  }())) {
    o.rays_h = 48;
    o.rays_v = 6;
  }
  Vec3 nextPose(const Vec3& at, const frontier::EnvironmentLibrary& lib, std::mt19937_64& rng) const {
    std::uniform_real_distribution<double> u(0, 1);
    for (int tries = 0; tries < 200 && lib.size(); ++tries) {
      const double a = 2 * M_PI * u(rng), r = 1 + 3 * u(rng);
      const Vec3 p = at + Vec3(r * std::cos(a), r * std::sin(a), 0);
      if (w.grid.state(p) == map::Occupancy::free && lib.contains(p)) return p;
    }
    return at;
  }
};

// A route held (plan::LonelyRequest::hold): a plan from a point on the robot's route that comes back
// late keeps the rest of that route when the rest still makes the meeting. Two polytopes along a
// clear run: A (3 m range) holds B's origin 2 m on, B (0.5 m) does not reach back. The route from A's
// origin to the meeting at B's goes straight; from a point 1 m along it, inside A alone, the pose
// graph's way goes back by A's origin: 3 m against the 1 m left. No super viewpoints: a route is the
// way to the meeting.
TEST(LonelyPlanner, ALateRouteKeepsTheRestOfTheRouteHeldWhenThatMakesTheMeeting) {
  const GraphScene scene(7);
  const auto& w = scene.w;
  Vec3 x = w.start;
  bool found = false;
  for (int k = 0; k < 400 && !found; ++k) {
    const Vec3 c = w.start + Vec3(0.37 * (k % 20), 0.41 * (k / 20), 0);
    bool clear = true;
    for (double t = -1; t <= 3.6 && clear; t += 0.05)
      for (double y = -0.7; y <= 0.7 && clear; y += 0.35) clear = w.grid.state(c + Vec3(t, y, 0)) == map::Occupancy::free;
    if (clear) x = c, found = true;
  }
  ASSERT_TRUE(found) << "no clear run in the world";
  auto cast = [&](const Vec3& at, double range, std::uint32_t seq) {
    freespace::StarOptions o = scene.o;
    o.range = range;
    return freespace::castPolytope(w.grid, "world", at, 0, o, {1, seq, 0.0});
  };
  frontier::EnvironmentLibrary lib(1);
  lib.add(cast(x, 3.0, 0));
  lib.add(cast(x + Vec3(2, 0, 0), 0.5, 1));
  const Vec3 p = x + Vec3(1, 0, 0);
  ASSERT_TRUE(lib.polytopeContains(0, x + Vec3(2, 0, 0)) && lib.polytopeContains(0, p) && !lib.polytopeContains(1, p));
  const formats::SfiRecords sfi;
  plan::MissionFile mission;
  mission.meeting_position = x + Vec3(2, 0, 0);
  mission.meeting_time = 1e6;
  mission.routes.push_back({1, 1.0, 0, {}, {}});
  auto plan = [&](const Vec3& from, double now, const plan::RouteFile* previous, bool hold = true, plan::PlanReport* rep = nullptr) {
    plan::LonelyRequest req;
    req.robot = 1;
    req.position = from;
    req.now = now;
    req.hold = hold;
    return plan::planLonelyRoute(lib, sfi, mission, req, previous, "lib", rep);
  };
  const double own = plan(p, 0, nullptr).time, rest = 1.0, now = 1.0;  // the robot drove 1 m at 1 m/s
  ASSERT_NEAR(own, 3.0, 1e-9) << "the pose graph's way from p does not go back by A's origin";
  ASSERT_NEAR(plan(x, 0, nullptr).time, 2.0, 1e-9);
  // Planned for a meeting between the two: from A's origin on time; from p, where the robot is by then, late.
  mission.meeting_time = now + (rest + own) / 2;
  plan::RouteFile held = plan(x, 0, nullptr);
  ASSERT_FALSE(held.late);
  ASSERT_EQ(held.polyline.back(), x + Vec3(2, 0, 0));
  EXPECT_TRUE(plan(p, now, nullptr).late) << "without the route held the plan is late";
  // The route's points: the segment p lies on, and the visits on them (one passed, one ahead).
  const auto& pl = held.polyline;
  std::size_t seg = pl.size();
  for (std::size_t k = 0; k + 1 < pl.size(); ++k)
    if ((pl[k] - x).norm() < 1e-9 && (pl[k + 1] - pl[k]).norm() > 1) seg = k;
  ASSERT_LT(seg, pl.size());
  held.visits = {{7, pl[seg], 0.0, 2.0}, {8, pl[seg + 1], 2.0, 3.0}};
  held.value = 5;
  plan::PlanReport rep;
  const plan::RouteFile kept = plan(p, now, &held, true, &rep);
  EXPECT_TRUE(rep.held);
  EXPECT_FALSE(kept.late);
  std::vector<Vec3> want = {p};  // (a point repeated once)
  for (std::size_t k = seg + 1; k < pl.size(); ++k)
    if (pl[k] != want.back()) want.push_back(pl[k]);
  EXPECT_EQ(kept.polyline, want);
  EXPECT_NEAR(kept.time, rest, 1e-9);
  EXPECT_LE(now + kept.time, mission.meeting_time);
  EXPECT_EQ(kept.now, now);
  EXPECT_EQ(kept.position, p);
  ASSERT_EQ(kept.visits.size(), 1u);
  EXPECT_EQ(kept.visits[0].super_viewpoint, 8u);
  EXPECT_NEAR(kept.visits[0].arrival, now + 1, 1e-9);
  EXPECT_EQ(kept.value, 3.0);
  // 0.1 m off the route (within kOnRouteTolerance), free in the library: by way of the route.
  const auto off = plan(p + Vec3(0, 0.1, 0), now, &held, true, &rep);
  EXPECT_TRUE(rep.held);
  ASSERT_GE(off.polyline.size(), 3u);
  EXPECT_LT((off.polyline[1] - p).norm(), 1e-9);
  EXPECT_NEAR(off.time, rest + 0.1, 1e-9);
  // Not kept: the rest too long by then; a robot that cannot drive on; a route for another meeting
  // time; a robot 0.5 m off the route.
  EXPECT_TRUE(plan(p, mission.meeting_time - rest + 0.01, &held, true, &rep).late);
  EXPECT_FALSE(rep.held);
  EXPECT_TRUE(plan(p, now, &held, false, &rep).late);
  EXPECT_FALSE(rep.held);
  plan::RouteFile other = held;
  other.deadline += 1;
  EXPECT_TRUE(plan(p, now, &other, true, &rep).late);
  EXPECT_FALSE(rep.held);
  ASSERT_TRUE(lib.contains(p + Vec3(0, 0.5, 0)));
  EXPECT_TRUE(plan(p + Vec3(0, 0.5, 0), now, &held, true, &rep).late);
  EXPECT_FALSE(rep.held);
  // A route that passes p three times (out, back, out again): where the robot stands is found by how
  // far it drove, so the rest is the last pass's once it drove the first two, and the first pass's
  // (too long to make the meeting) before.
  plan::RouteFile loop = held;
  loop.visits.clear();
  loop.polyline.assign(pl.begin(), pl.begin() + std::ptrdiff_t(seg + 2));
  loop.polyline.push_back(pl[seg]);
  loop.polyline.insert(loop.polyline.end(), pl.begin() + std::ptrdiff_t(seg + 1), pl.end());
  loop.now = -4;  // planned when the robot was 4 m farther back along it
  const auto third = plan(p, now, &loop, true, &rep);
  EXPECT_TRUE(rep.held);
  EXPECT_NEAR(third.time, rest, 1e-9);
  EXPECT_EQ(third.polyline, want);
  loop.now = 0;
  EXPECT_TRUE(plan(p, now, &loop, true, &rep).late);
  EXPECT_FALSE(rep.held);
}

// Super viewpoints worth visiting (plan::worthVisiting), against brute force over random SFI on a
// real library: a seed farther than the radius from every polytope origin stays as it is; a seed
// looked from is stood in for by its member viewpoint not looked from whose cluster has the most
// frontier (the first of equals), worth the frontier of all such members; with none it is left out.
TEST(SuperViewpoints, ALookedFromSeedStandsInWithTheMembersNotLookedFrom) {
  const GraphScene scene(5);
  std::mt19937_64 rng(17);
  frontier::EnvironmentLibrary lib(1);
  Vec3 at = scene.w.start;
  for (std::uint32_t k = 0; k < 12; ++k) {
    lib.add(freespace::castPolytope(scene.w.grid, "world", at, 0, scene.o, {1, k, double(k)}));
    at = scene.nextPose(at, lib, rng);
  }
  std::vector<Vec3> origins;
  for (std::size_t i = 0; i < lib.size(); ++i) origins.push_back(lib.record(i).origin);
  const double radius = 0.5;
  auto looked = [&](const Vec3& p) {
    for (const auto& o : origins)
      if ((o - p).norm() <= radius) return true;
    return false;
  };
  std::uniform_real_distribution<double> u(0, 1);
  // A point at an origin (within 0.3 m) or anywhere in the world's floor plan.
  auto somewhere = [&](bool at_origin) {
    if (at_origin) return Vec3(origins[std::size_t(u(rng) * double(origins.size())) % origins.size()] + Vec3(0.2 * u(rng), 0.2 * u(rng), 0));
    return Vec3(30 * u(rng), 20 * u(rng), 1.0);
  };
  std::size_t kept = 0, stood_in = 0, left_out = 0;
  for (int trial = 0; trial < 50; ++trial) {
    formats::SfiRecords sfi;
    const std::uint32_t clusters = 1 + std::uint32_t(u(rng) * 30), svps = 1 + std::uint32_t(u(rng) * std::min<double>(clusters, 8));
    for (std::uint32_t c = 0; c < clusters; ++c) {
      formats::ClusterRecord cr;
      cr.id = 2 * c + 1;  // ids with gaps
      cr.area = float(u(rng) < 0.2 ? 1.0 : 3 * u(rng));  // some equal areas: the tie rule
      sfi.clusters.push_back(cr);
      formats::ViewpointRecord v;
      v.cluster = cr.id;
      v.super_viewpoint = 3 * std::uint32_t(u(rng) * svps);
      v.position = somewhere(u(rng) < 0.5);
      v.direction = {float(u(rng)), 1.f, 0.f};
      sfi.viewpoints.push_back(v);
    }
    for (std::uint32_t k = 0; k < svps; ++k) {
      formats::SuperViewpointRecord s;
      s.id = 3 * k;
      s.position = somewhere(u(rng) < 0.6);
      s.area = 100 + float(k);
      sfi.super_viewpoints.push_back(s);
    }
    const auto got = plan::worthVisiting(lib, sfi, radius);
    std::vector<formats::SuperViewpointRecord> want;
    for (const auto& s : sfi.super_viewpoints) {
      if (!looked(s.position)) {
        want.push_back(s), ++kept;
        continue;
      }
      const formats::ViewpointRecord* best = nullptr;
      double best_area = -1, area = 0;
      for (const auto& v : sfi.viewpoints) {
        if (v.super_viewpoint != s.id || looked(v.position)) continue;
        double a = 0;
        for (const auto& c : sfi.clusters)
          if (c.id == v.cluster) a = c.area;
        area += a;
        if (a > best_area) best_area = a, best = &v;
      }
      if (!best) {
        ++left_out;
        continue;
      }
      auto w = s;
      w.position = best->position, w.direction = best->direction, w.area = float(area);
      want.push_back(w), ++stood_in;
    }
    ASSERT_EQ(got.size(), want.size()) << "trial " << trial;
    for (std::size_t i = 0; i < got.size(); ++i) {
      EXPECT_EQ(got[i].id, want[i].id);
      EXPECT_EQ(got[i].position, want[i].position);
      EXPECT_EQ(got[i].direction, want[i].direction);
      EXPECT_FLOAT_EQ(got[i].area, want[i].area);
    }
  }
  // Every case occurred.
  EXPECT_GT(kept, 10u);
  EXPECT_GT(stood_in, 10u);
  EXPECT_GT(left_out, 5u);
}

// The pose graph a robot keeps between plans (PoseGraphCache: the last graph extended in place while
// the library only grows, a build reusing its edges otherwise) is the fresh build's, neighbour for neighbour and in the same order, as its library grows scan by
// scan; so is a build from a graph of the same polytopes in another order or of a larger library.
// And the fresh build's edges are brute force's: i and j joined when either origin lies in the
// other's polytope (every tetrahedron asked).
TEST(PoseGraph, ReusedGraphEqualsAFreshBuildAndBruteForce) {
  const GraphScene scene(4);
  const auto& w = scene.w;
  const auto& o = scene.o;
  std::mt19937_64 rng(8);
  std::uniform_real_distribution<double> u(0, 1);
  frontier::EnvironmentLibrary lib(1);
  plan::PoseGraphCache cache;
  std::uint32_t seq[3] = {0, 0, 0};
  Vec3 at[3] = {w.start, w.start, w.start};
  const int scans = test::scaled(36, 12);
  auto same = [](const plan::PoseGraph& a, const plan::PoseGraph& b, const std::string& what) {
    ASSERT_EQ(a.polytopes(), b.polytopes()) << what;
    for (std::size_t i = 0; i < a.polytopes(); ++i) ASSERT_EQ(a.neighbours(i), b.neighbours(i)) << what << ", polytope " << i;
  };
  // Fixed points over the whole world (the kept graph remembers their containing polytopes and
  // bounded searches between calls): the kept graph's lengths and polylines are a fresh graph's.
  std::vector<Vec3> points = {w.start};
  while (points.size() < 20) {
    const Vec3 p(30 * u(rng), 20 * u(rng), w.start.z());
    if (w.grid.state(p) == map::Occupancy::free) points.push_back(p);
  }
  auto sameLengths = [&](const plan::PoseGraph& kept, const plan::PoseGraph& fresh, const std::string& what) {
    plan::PosePaths pk, pf;
    const auto lk = kept.lengths(points, &pk, 2, 4.0), lf = fresh.lengths(points, &pf, 2, 4.0);
    ASSERT_EQ(lk, lf) << what;
    for (std::size_t a = 0; a < points.size(); ++a)
      for (std::size_t b = 0; b < points.size(); ++b) ASSERT_EQ(pk.polyline(a, b), pf.polyline(a, b)) << what << ", " << a << " -> " << b;
  };
  for (int k = 0; k < scans; ++k) {
    const std::uint32_t robot = 1 + std::uint32_t(k % 2);
    at[robot] = scene.nextPose(at[robot], lib, rng);
    lib.add(freespace::castPolytope(w.grid, "world", at[robot], 0, o, {robot, seq[robot]++, double(k)}));
    const plan::PoseGraph& kept = cache.update(lib);
    const plan::PoseGraph fresh(lib);
    same(kept, fresh, "after scan " + std::to_string(k));
    points[1] = at[robot];  // (a hub that moves, as a robot does)
    sameLengths(kept, fresh, "after scan " + std::to_string(k));
  }
  EXPECT_GT(cache.update(lib).searchesReused(), std::size_t(scans)) << "no search was answered from memory: nothing tested";
  EXPECT_GT(cache.update(lib).searchesRepaired(), std::size_t(scans)) << "no search was repaired: nothing tested";
  const plan::PoseGraph fresh(lib);
  std::size_t edges = 0;
  for (std::size_t i = 0; i < lib.size(); ++i) {
    std::set<std::uint32_t> want;
    for (std::size_t j = 0; j < lib.size(); ++j)
      if (j != i && (frontier::insideByBruteForce(lib.polytope(i), lib.record(j).origin) ||
                     frontier::insideByBruteForce(lib.polytope(j), lib.record(i).origin)))
        want.insert(std::uint32_t(j));
    std::set<std::uint32_t> got;
    for (const auto& [j, d] : fresh.neighbours(i)) {
      got.insert(j);
      EXPECT_DOUBLE_EQ(d, (lib.record(i).origin - lib.record(j).origin).norm());
    }
    EXPECT_EQ(got, want) << "polytope " << i;
    edges += got.size();
  }
  EXPECT_GT(edges, 2 * lib.size()) << "too few edges to test anything";
  // The same polytopes in canonical order (robot 1's first), from a graph in the order they were added.
  const auto reread = frontier::EnvironmentLibrary::fromFile(lib.toFile(), "reread");
  same(plan::PoseGraph(reread, &fresh), plan::PoseGraph(reread), "canonical order");
  // A smaller library (robot 1's polytopes only) from the whole one's graph.
  frontier::EnvironmentLibrary one(1);
  for (std::size_t i = 0; i < lib.size(); ++i)
    if (lib.record(i).robot == 1) one.add(lib.record(i));
  same(plan::PoseGraph(one, &fresh), plan::PoseGraph(one), "robot 1's polytopes");
  // The cache's library object replaced in place by one in another order (as a merge may): the cache
  // must notice that its polytopes moved rather than extend the old graph.
  lib = frontier::EnvironmentLibrary::fromFile(lib.toFile(), "reread");
  same(cache.update(lib), plan::PoseGraph(lib), "library replaced in place");
}

// Legs a robot found blocked (plan::BlockedLeg) cut the pose graph: its edges are the uncut graph's
// less exactly those running along a leg (plan::runsAlong, asked of every edge), in the same order;
// no polyline between any two points runs along one, the robot standing on a leg included; and the
// graph a PoseGraphCache keeps as the library grows and legs are added (rebuilt when they change) is
// the fresh cut build's, edge for edge, length for length, polyline for polyline.
TEST(PoseGraph, BlockedLegsCutExactlyTheEdgesAndJoinsAlongThem) {
  const GraphScene scene(6);
  const auto& w = scene.w;
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0, 1);
  frontier::EnvironmentLibrary lib(1);
  plan::PoseGraphCache cache;
  std::vector<plan::BlockedLeg> legs;
  Vec3 at = w.start;
  std::vector<Vec3> points = {w.start};
  while (points.size() < 12) {
    const Vec3 p(30 * u(rng), 20 * u(rng), w.start.z());
    if (w.grid.state(p) == map::Occupancy::free) points.push_back(p);
  }
  const int scans = test::scaled(30, 12);
  std::size_t cut_edges = 0, cut_paths = 0;
  for (int k = 0; k < scans; ++k) {
    at = scene.nextPose(at, lib, rng);
    lib.add(freespace::castPolytope(w.grid, "world", at, 0, scene.o, {1, std::uint32_t(k), double(k)}));
    const plan::PoseGraph whole(lib);
    // Every third scan, a leg along an edge of a polytope, the last one or one the cache's graph has
    // kept edges of (a third of the way, toward its neighbour).
    const std::size_t from = k % 6 == 2 ? lib.size() - 1 : rng() % lib.size();
    if (k % 3 == 2 && !whole.neighbours(from).empty()) {
      const auto& nb = whole.neighbours(from);
      const Vec3 a = lib.record(from).origin, b = lib.record(nb[rng() % nb.size()].first).origin;
      legs.push_back({a + (b - a) / 3, b});
      points.push_back(legs.back().at);  // (a robot standing on the leg)
    }
    const plan::PoseGraph& kept = cache.update(lib, legs);
    const plan::PoseGraph fresh(lib, nullptr, legs);
    ASSERT_EQ(kept.polytopes(), fresh.polytopes());
    for (std::size_t i = 0; i < lib.size(); ++i) {
      ASSERT_EQ(kept.neighbours(i), fresh.neighbours(i)) << "scan " << k << ", polytope " << i;
      std::vector<std::pair<std::uint32_t, double>> want;
      for (const auto& e : whole.neighbours(i)) {
        bool cut = false;
        for (const auto& l : legs) cut = cut || plan::runsAlong(lib.record(i).origin, lib.record(e.first).origin, l);
        if (!cut) want.push_back(e);
        cut_edges += cut && k + 1 == scans;
      }
      ASSERT_EQ(fresh.neighbours(i), want) << "scan " << k << ", polytope " << i;
    }
    plan::PosePaths pk, pf, pw;
    const auto lk = kept.lengths(points, &pk, 2, 4.0), lf = fresh.lengths(points, &pf, 2, 4.0);
    ASSERT_EQ(lk, lf) << "scan " << k;
    whole.lengths(points, &pw);
    for (std::size_t a = 0; a < points.size(); ++a)
      for (std::size_t b = 0; b < points.size(); ++b) {
        const auto line = pf.polyline(a, b);
        ASSERT_EQ(pk.polyline(a, b), line) << "scan " << k << ", " << a << " -> " << b;
        for (std::size_t s = 0; s + 1 < line.size(); ++s)
          for (const auto& l : legs) ASSERT_FALSE(plan::runsAlong(line[s], line[s + 1], l)) << "scan " << k << ", " << a << " -> " << b;
        if (k + 1 == scans) {
          const auto uncut = pw.polyline(a, b);
          for (std::size_t s = 0; s + 1 < uncut.size(); ++s)
            for (const auto& l : legs) cut_paths += plan::runsAlong(uncut[s], uncut[s + 1], l);
        }
      }
  }
  EXPECT_GE(legs.size(), 3u);
  EXPECT_GE(cut_edges, legs.size()) << "the legs cut too few edges: nothing tested";
  // Fewer legs than the kept graph's (a caller may forget some): its edges cut by the others must
  // come back, so the cache does not reuse them.
  legs.erase(legs.begin());
  const plan::PoseGraph& fewer = cache.update(lib, legs);
  const plan::PoseGraph fresh(lib, nullptr, legs);
  for (std::size_t i = 0; i < lib.size(); ++i) ASSERT_EQ(fewer.neighbours(i), fresh.neighbours(i)) << "fewer legs, polytope " << i;
  EXPECT_GT(cut_paths, 0u) << "no uncut path ran along a leg: nothing tested";
}

// A kept search is repaired for the polytopes added since rather than searched again; the repair must
// give the fresh search's distances and predecessors bit for bit, ties included. Origins and points
// on a 1 m lattice make ties everywhere (1 + 1 = 2, a direct edge of 2 against two of 1; distances
// exactly at the 4 m reach), so the tie rules (the seed before a step, then the least (distance,
// index)) and the reach's bound are all exercised; so are edges of length 0.
TEST(PoseGraph, RepairedSearchesAreFreshSearchesOnALatticeOfTies) {
  const GraphScene scene(5);
  const auto& w = scene.w;
  std::mt19937_64 rng(11);
  std::vector<Vec3> lattice;
  for (int x = 2; x <= 14; ++x)
    for (int y = 2; y <= 12; ++y) {
      const Vec3 p(x, y, w.start.z());
      if (w.grid.state(p) == map::Occupancy::free) lattice.push_back(p);
    }
  std::shuffle(lattice.begin(), lattice.end(), rng);
  ASSERT_GT(lattice.size(), 60u);
  // A short sensor: most nodes within reach are then reached by steps, not as polytopes holding the point.
  freespace::StarOptions o = scene.o;
  o.range = 2.5;
  const std::vector<Vec3> points(lattice.begin(), lattice.begin() + 16);
  frontier::EnvironmentLibrary lib(1);
  plan::PoseGraphCache cache;
  const int scans = test::scaled(60, 30);
  for (int k = 0; k < scans; ++k) {
    const std::uint32_t robot = 1 + std::uint32_t(k % 2);
    // Every seventh scan where the last one was made (a robot that looks again where it stands): an
    // edge of length 0, after which Dijkstra's queue no longer pops in (distance, index) order.
    const Vec3 at = lattice[std::size_t(k % 7 == 6 ? k - 1 : k)];
    lib.add(freespace::castPolytope(w.grid, "world", at, 0, o, {robot, std::uint32_t(k), double(k)}));
    const plan::PoseGraph& kept = cache.update(lib);
    const plan::PoseGraph fresh(lib);
    plan::PosePaths pk, pf;
    const auto lk = kept.lengths(points, &pk, 1, 4.0), lf = fresh.lengths(points, &pf, 1, 4.0);
    ASSERT_EQ(lk, lf) << "after scan " << k;
    for (std::size_t a = 0; a < points.size(); ++a)
      for (std::size_t b = 0; b < points.size(); ++b) ASSERT_EQ(pk.polyline(a, b), pf.polyline(a, b)) << "after scan " << k << ", " << a << " -> " << b;
  }
  EXPECT_GT(cache.update(lib).searchesRepaired(), std::size_t(3 * scans)) << "too few searches repaired to test the repair";
}

// Robots scanning where others scanned (Rooker's convoy: mmm-sim's large Rooker runs ran out of
// memory tracing a cycle of predecessors). Three polytopes at one origin X: D, the last in the
// library's order, reaches far; C and E, before it, are small. A polytope A nearby holds the search's
// start, and D holds A's origin while C and E do not: D is reached first, then C and E through D at
// the same distance, and each of C and E, expanded in turn, offers the other an equal distance
// through a predecessor (D) no nearer than itself. Joined at length 0, the old tie rule made C and E
// each other's predecessor. Every path traced must end, at the length reported.
TEST(PoseGraph, PolytopesAtOneOriginGivePathsThatEnd) {
  const GraphScene scene(7);
  const auto& w = scene.w;
  // A free spot with free space 1 m along x.
  Vec3 x = w.start;
  for (int k = 0; k < 200; ++k) {
    const Vec3 c = w.start + Vec3(0.37 * (k % 20), 0.41 * (k / 20), 0);
    bool clear = true;
    for (double t = -0.6; t <= 1.6 && clear; t += 0.05) clear = w.grid.state(c + Vec3(t, 0, 0)) == map::Occupancy::free;
    if (clear) {
      x = c;
      break;
    }
  }
  auto cast = [&](const Vec3& at, double range, std::uint32_t robot, std::uint32_t seq) {
    freespace::StarOptions o = scene.o;
    o.range = range;
    return freespace::castPolytope(w.grid, "world", at, 0, o, {robot, seq, 0.0});
  };
  const Vec3 a_at = x + Vec3(1.0, 0, 0);
  frontier::EnvironmentLibrary lib(1);
  lib.add(cast(x, 0.3, 1, 0));    // C
  lib.add(cast(x, 0.3, 1, 1));    // E
  lib.add(cast(x, 3.0, 1, 2));    // D
  lib.add(cast(a_at, 0.5, 2, 0)); // A
  ASSERT_EQ(lib.size(), 4u);
  std::size_t C = 4, E = 4, D = 4, A = 4;
  for (std::size_t i = 0; i < 4; ++i) {
    const auto& r = lib.record(i);
    (r.robot == 2 ? A : r.sequence == 0 ? C : r.sequence == 1 ? E : D) = i;
  }
  ASSERT_TRUE(C < D && E < D) << "the library's order is not the one this test needs";
  ASSERT_TRUE(lib.polytopeContains(D, a_at));
  ASSERT_FALSE(lib.polytopeContains(C, a_at) || lib.polytopeContains(E, a_at) || lib.polytopeContains(A, x));
  const plan::PoseGraph graph(lib);
  // From beside A's origin (in A and D) to beside X (in C, E and D).
  const Vec3 from = a_at + Vec3(0.02, 0, 0), to = x + Vec3(0.01, 0.01, 0);
  const auto holds = graph.containing(from);
  ASSERT_TRUE(std::find(holds.begin(), holds.end(), A) != holds.end() && std::find(holds.begin(), holds.end(), C) == holds.end());
  const auto paths = graph.pathsFrom(from, {to});
  ASSERT_NE(paths[0].length, kUnreachable);
  plan::PosePaths kept;
  const auto lengths = graph.lengths({from, to}, &kept);
  for (const auto& line : {paths[0].polyline, kept.polyline(0, 1)}) {
    ASSERT_LE(line.size(), lib.size() + 2);
    // (Between two origins an edge counts at least kShortestEdge; from and to the points, as it is.)
    double length = 0;
    for (std::size_t k = 1; k < line.size(); ++k)
      length += std::max((line[k] - line[k - 1]).norm(), k > 1 && k + 1 < line.size() ? plan::PoseGraph::kShortestEdge : 0.0);
    EXPECT_NEAR(length, lengths[1], 1e-12);
  }
  EXPECT_NEAR(paths[0].length, lengths[1], 1e-12);
}

// Lengths and polylines between points, against Floyd-Warshall over the same edges: exact with
// whole searches, and with two hubs and bounded searches an upper bound that is exact from the hubs.
// Either way every pair's polyline is a real path of the length reported: it leaves its first point
// for a polytope containing it (every tetrahedron asked), steps between joined origins, and enters
// its last point from a polytope containing that; b -> a is a -> b reversed.
TEST(PoseGraph, LengthsAreFloydWarshallsAndPolylinesArePathsOfThatLength) {
  const GraphScene scene(6);
  const auto& w = scene.w;
  const auto& o = scene.o;
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0, 1);
  frontier::EnvironmentLibrary lib(1);
  Vec3 at = w.start;
  for (std::uint32_t k = 0; k < std::uint32_t(test::scaled(30, 12)); ++k) {
    at = scene.nextPose(at, lib, rng);
    lib.add(freespace::castPolytope(w.grid, "world", at, 0, o, {1, k, double(k)}));
  }
  const plan::PoseGraph graph(lib);
  const std::size_t N = lib.size();
  // Floyd-Warshall over the graph's edges.
  std::vector<double> D(N * N, plan::kUnreachable);
  for (std::size_t i = 0; i < N; ++i) {
    D[i * N + i] = 0;
    for (const auto& [j, d] : graph.neighbours(i)) D[i * N + j] = d;
  }
  for (std::size_t m = 0; m < N; ++m)
    for (std::size_t i = 0; i < N; ++i)
      for (std::size_t j = 0; j < N; ++j) D[i * N + j] = std::min(D[i * N + j], D[i * N + m] + D[m * N + j]);
  // Points: free ones in the world, most inside the library, a few outside it.
  std::vector<Vec3> points;
  std::vector<std::vector<std::size_t>> inside;
  while (points.size() < 24) {
    const Vec3 p(30 * u(rng), 20 * u(rng), w.start.z());
    if (w.grid.state(p) != map::Occupancy::free) continue;
    std::vector<std::size_t> in;
    for (std::size_t i = 0; i < N; ++i)
      if (frontier::insideByBruteForce(lib.polytope(i), p)) in.push_back(i);
    if (in.empty() && points.size() % 6 != 5) continue;
    points.push_back(p);
    inside.push_back(in);
  }
  const std::size_t n = points.size();
  auto reference = [&](std::size_t a, std::size_t b) {
    if (a == b) return 0.0;
    double best = plan::kUnreachable;
    for (auto i : inside[a])
      for (auto j : inside[b])
        if (D[i * N + j] != plan::kUnreachable)
          best = std::min(best, (points[a] - lib.record(i).origin).norm() + D[i * N + j] + (lib.record(j).origin - points[b]).norm());
    return best;
  };
  auto checkPolyline = [&](const plan::PosePaths& paths, const std::vector<double>& len, std::size_t a, std::size_t b) {
    const auto line = paths.polyline(a, b);
    SCOPED_TRACE("pair " + std::to_string(a) + " -> " + std::to_string(b));
    if (len[a * n + b] == plan::kUnreachable) {
      EXPECT_TRUE(line.empty());
      return;
    }
    ASSERT_GE(line.size(), a == b ? 1u : 3u);
    EXPECT_EQ(line.front(), points[a]);
    EXPECT_EQ(line.back(), points[b]);
    if (a == b) return;
    // Its vertices: points (its ends, and a hub it detours by) and origins; each step joins a point
    // to a polytope containing it, or two joined polytopes.
    auto pointAt = [&](const Vec3& x) { return std::size_t(std::find(points.begin(), points.end(), x) - points.begin()); };
    auto originAt = [&](const Vec3& x) {
      std::size_t i = 0;
      while (i < N && lib.record(i).origin != x) ++i;
      return i;
    };
    for (std::size_t k = 0; k + 1 < line.size(); ++k) {
      const std::size_t p0 = pointAt(line[k]), p1 = pointAt(line[k + 1]);
      const std::size_t o0 = originAt(line[k]), o1 = originAt(line[k + 1]);
      ASSERT_TRUE((p0 < n || o0 < N) && (p1 < n || o1 < N)) << "step " << k << " has an end that is no point or origin";
      if (p0 < n && k > 0) {
        EXPECT_LT(p0, 2u) << "a detour by a point that is no hub";
      }
      if (p0 < n) {
        EXPECT_TRUE(o1 < N && std::count(inside[p0].begin(), inside[p0].end(), o1)) << "step " << k;
      } else if (p1 < n) {
        EXPECT_TRUE(std::count(inside[p1].begin(), inside[p1].end(), o0)) << "step " << k;
      } else {
        const auto& nb = graph.neighbours(o0);
        EXPECT_TRUE(std::any_of(nb.begin(), nb.end(), [&](const auto& e) { return e.first == o1; })) << "step " << k;
      }
    }
    double length = 0;
    for (std::size_t k = 0; k + 1 < line.size(); ++k) length += (line[k + 1] - line[k]).norm();
    EXPECT_NEAR(length, len[a * n + b], 1e-9 * std::max(1.0, length));
    auto back = paths.polyline(b, a);
    std::reverse(back.begin(), back.end());
    EXPECT_EQ(back, line);
  };
  std::size_t reachable = 0, bounded_longer = 0;
  plan::PosePaths exact_paths, hub_paths;
  const auto exact = graph.lengths(points, &exact_paths);
  const auto hubbed = graph.lengths(points, &hub_paths, 2, 5.0);
  for (std::size_t a = 0; a < n; ++a)
    for (std::size_t b = 0; b < n; ++b) {
      const double want = reference(a, b);
      if (want == plan::kUnreachable) {
        EXPECT_EQ(exact[a * n + b], plan::kUnreachable);
        EXPECT_EQ(hubbed[a * n + b], plan::kUnreachable);
      } else {
        ++reachable;
        EXPECT_NEAR(exact[a * n + b], want, 1e-9 * std::max(1.0, want)) << a << " -> " << b;
        if (a < 2 || b < 2) {
          EXPECT_NEAR(hubbed[a * n + b], want, 1e-9 * std::max(1.0, want)) << a << " -> " << b;
        }
        EXPECT_GE(hubbed[a * n + b], want - 1e-9 * std::max(1.0, want)) << a << " -> " << b;
        bounded_longer += hubbed[a * n + b] > want + 1e-6;
      }
      checkPolyline(exact_paths, exact, a, b);
      checkPolyline(hub_paths, hubbed, a, b);
    }
  EXPECT_GT(reachable, n * n / 2) << "too few joined pairs to test anything";
  EXPECT_GT(bounded_longer, 0u) << "no pair detoured: the bounded searches were not tested";
}

}  // namespace
}  // namespace mmm
