// mmm-sim (issue 8): exploration by the mission protocol on seeded worlds and the shared maps,
// checked against the ground truth: coverage, every trajectory segment free, every meeting held in
// range and sight, on time, with the same library everywhere; determinism; lost robots and packets.
#include <gtest/gtest.h>

#include <functional>
#include <map>
#include <random>
#include <set>

#include "map/map_io.hpp"
#include "plan/routing.hpp"
#include "sim/coverage.hpp"
#include "sim/frontier_assignment.hpp"
#include "sim/simulator.hpp"
#include "support.hpp"
#include "world/world.hpp"

namespace {

using nlohmann::json;
using mmm::Vec3;

struct SmallWorld {
  mmm::map::VoxelGrid grid;
  Vec3 start;
};

// Under the sanitizer pass (MMM_TEST_SCALE below 1) the worlds shrink by a third: a run there costs
// ten times what it costs in the release pass, which runs them whole.
SmallWorld smallWorld(std::uint64_t seed, double size = 20, int obstacles = 8, bool shrink = true) {
  mmm::world::WorldSpec spec;
  if (shrink && mmm::test::testScale() < 1) size = std::round(size * 0.65), obstacles = std::max(2, obstacles / 2);
  spec.size = Vec3(size, size, 3);
  spec.obstacles = obstacles;
  spec.seed = seed;
  auto w = mmm::world::generateWorld(spec);
  return {std::move(w.grid), w.start};
}

Vec3 at(const json& p) { return Vec3(p[0].get<double>(), p[1].get<double>(), p[2].get<double>()); }
// The place of a trajectory entry [t, x, y, z].
Vec3 place(const json& q) { return Vec3(q[1].get<double>(), q[2].get<double>(), q[3].get<double>()); }

bool segmentFree(const mmm::map::VoxelGrid& g, const Vec3& a, const Vec3& b) {
  const Vec3 d = b - a;
  const double len = d.norm();
  if (len < 1e-12) return g.state(a) == mmm::map::Occupancy::free;
  return g.castRay(a, d / len, len).stop == mmm::map::Occupancy::free;
}

// Every property of a run the ground truth can check. `on_time`: every participant of a planned
// meeting arrived by its time (false when a robot was held up on purpose).
void checkRun(const mmm::map::VoxelGrid& truth, const json& run, double comm_range, const std::string& what, bool on_time = true) {
  SCOPED_TRACE(what);
  // No robot moves through an occupied or unknown voxel: every segment of every trajectory.
  std::size_t segments = 0;
  for (const auto& r : run["robots"]) {
    const auto& tr = r["trajectory"];
    for (std::size_t i = 1; i < tr.size(); ++i) {
      const Vec3 a = place(tr[i - 1]), b = place(tr[i]);
      ASSERT_TRUE(segmentFree(truth, a, b)) << "robot " << r["id"] << " from " << a.transpose() << " to " << b.transpose() << " at "
                                           << tr[i][0];
      ASSERT_GE(tr[i][0].get<double>(), tr[i - 1][0].get<double>() - 1e-9);
      ++segments;
    }
  }
  EXPECT_GT(segments, 0u);
  // Every robot stays in the counted height band (the start's height +- 1 m, within the world): its
  // libraries' region ends there, so no frontier or viewpoint above or below it draws one.
  const double z_start = run["options"]["start"][2].get<double>();
  for (const auto& r : run["robots"])
    for (const auto& p : r["trajectory"]) {
      ASSERT_GE(p[3].get<double>(), z_start - 1 - 1e-9) << "robot " << r["id"] << " at " << p[0];
      ASSERT_LE(p[3].get<double>(), z_start + 1 + 1e-9) << "robot " << r["id"] << " at " << p[0];
    }
  // Every meeting: the participants in one group by range and sight in the ground truth, each on
  // time for the mission it completes, all holding the same library afterwards; a robot it reports
  // presumed lost was given up at a meeting's timeout (this one or an earlier one), not merely
  // released from the mission by an accidental meeting.
  std::set<std::uint32_t> given_up;
  for (const auto& m : run["meetings"]) {
    if (m["kind"] == "timeout")
      for (auto p : m["presumed_lost"]) given_up.insert(p.get<std::uint32_t>());
    for (auto p : m.value("presumed_lost", json::array()))
      EXPECT_TRUE(given_up.count(p.get<std::uint32_t>())) << "meeting " << m["id"] << " (" << m["kind"] << ") reports robot " << p
                                                          << " presumed lost, which no timeout gave up";
    const auto parts = m["participants"].get<std::vector<std::uint32_t>>();
    std::map<std::uint32_t, Vec3> pos;
    for (auto it = m["positions"].begin(); it != m["positions"].end(); ++it) pos[std::stoul(it.key())] = at(it.value());
    std::set<std::uint32_t> reached = {parts.front()};
    for (bool grew = true; grew;) {
      grew = false;
      for (const auto& [a, pa] : pos)
        for (const auto& [b, pb] : pos)
          if (reached.count(a) && !reached.count(b) && (pa - pb).norm() <= comm_range && segmentFree(truth, pa, pb))
            reached.insert(b), grew = true;
    }
    for (auto p : parts) EXPECT_TRUE(reached.count(p)) << "meeting " << m["id"] << ": robot " << p << " out of range or sight";
    if (on_time && m.contains("mission_time")) {
      for (auto p : parts) {
        EXPECT_LE(m["arrivals"][std::to_string(p)].get<double>(), m["mission_time"].get<double>() + 1e-6)
            << "meeting " << m["id"] << ": robot " << p << " late";
      }
    }
    std::set<std::uint32_t> crcs;
    for (auto p : parts) crcs.insert(m["library_crc"][std::to_string(p)].get<std::uint32_t>());
    EXPECT_EQ(crcs.size(), 1u) << "meeting " << m["id"] << ": the participants hold different libraries";
  }
  EXPECT_TRUE(run["plan_errors"].empty()) << run["plan_errors"].dump();
  // Every robot's library reads back with every integrity check, its frontiers those of its polytopes.
  for (const auto& r : run["robots"]) EXPECT_TRUE(r["library_valid"].get<bool>()) << "robot " << r["id"];
}

mmm::sim::SimOptions options(std::size_t robots, const Vec3& start, std::uint64_t seed = 1) {
  mmm::sim::SimOptions o;
  o.robots = robots;
  o.start = start;
  o.seed = seed;
  o.time_limit = 900;
  o.sense_every = 3;  // lighter runs; the benchmark runs the default
  o.check_libraries = true;
  return o;
}

TEST(Coverage, CountsReachableClearCellsAndMarksByBruteForce) {
  // Closed 6 x 5 x 3 rooms with a pillar or more: the reference by brute force over every voxel.
  // Cells of 0.5 m centre on voxel centres (a ball's offsets of exactly r voxels count); 0.4 and 0.3 m
  // cells do not.
  struct Case {
    int obstacles;
    std::uint64_t seed;
    double cell, clearance, z_min = 0, z_max = 2;
  };
  // The last case's top cells lie exactly r voxels below the ceiling, its bottom ones r above the floor.
  for (const Case& k : {Case{1, 4, 0.5, 0.3}, Case{8, 5, 0.4, 0.3}, Case{8, 6, 0.5, 0.2}, Case{6, 7, 0.3, 0.45},
                        Case{10, 8, 0.5, 0.3}, Case{3, 9, 0.5, 0.5, 0.2, 3}}) {
    mmm::world::WorldSpec spec;
    spec.size = Vec3(6, 5, 3);
    spec.obstacles = k.obstacles;
    spec.seed = k.seed;
    spec.start_clear = 1;
    const auto w = mmm::world::generateWorld(spec);
    mmm::sim::CoverageOptions co;
    co.z_min = k.z_min, co.z_max = k.z_max, co.cell = k.cell, co.clearance = k.clearance;
    const mmm::sim::CoverageGrid cov(w.grid, w.start, co);
    std::size_t expect = 0;
    for (int iz = 0; k.z_min + (iz + 1) * co.cell <= std::min(3.0, k.z_max) + 1e-9; ++iz)
      for (int iy = 0; (iy + 1) * co.cell <= 5 + 1e-9; ++iy)
        for (int ix = 0; (ix + 1) * co.cell <= 6 + 1e-9; ++ix) {
          const Vec3 c = (Vec3(ix, iy, iz).array() + 0.5).matrix() * co.cell + Vec3(0, 0, k.z_min);
          if (w.grid.state(c) != mmm::map::Occupancy::free) continue;
          // Every voxel within a window wider than the ball (the room's walls close it: the window
          // never needs to leave the grid).
          bool clear = true;
          const mmm::map::Index3 at = w.grid.indexOf(c);
          const int r = int(co.clearance / w.grid.resolution()) + 2;
          for (int z = at.z() - r; z <= at.z() + r && clear; ++z)
            for (int y = at.y() - r; y <= at.y() + r && clear; ++y)
              for (int x = at.x() - r; x <= at.x() + r && clear; ++x) {
                const mmm::map::Index3 v(x, y, z);
                if (w.grid.at(v) != mmm::map::Occupancy::free && (w.grid.centre(v) - c).norm() <= co.clearance + 1e-9) clear = false;
              }
          expect += clear;  // the room is one connected space (mmm-world fills pockets)
        }
    EXPECT_EQ(cov.reachableCells(), expect) << k.obstacles << " obstacles, cell " << k.cell << ", clearance " << k.clearance;
    ASSERT_GT(expect, 100u);
  }
  mmm::world::WorldSpec spec;
  spec.size = Vec3(6, 5, 3);
  spec.obstacles = 1;
  spec.seed = 4;
  spec.start_clear = 1;
  const auto w = mmm::world::generateWorld(spec);
  mmm::sim::CoverageOptions co;
  co.z_min = 0, co.z_max = 2;
  const std::size_t expect = mmm::sim::CoverageGrid(w.grid, w.start, co).reachableCells();
  // Marking by a ball: the cells counted are exactly the reachable ones whose centre is in it.
  mmm::sim::CoverageGrid marked(w.grid, w.start, co);
  const Vec3 c(3, 2.5, 1);
  mmm::Box3 box;
  box.extend(c - Vec3::Constant(2)), box.extend(c + Vec3::Constant(2));
  marked.markSeen(box, 0, [&](const Vec3& x) { return (x - c).norm() <= 2; });
  marked.markSeen(box, 1, [&](const Vec3& x) { return (x - c).norm() <= 1; });
  std::size_t in2 = 0, in1 = 0;
  mmm::sim::CoverageGrid probe(w.grid, w.start, co);
  for (double z = co.cell / 2; z < 2; z += co.cell)
    for (double y = co.cell / 2; y < 5; y += co.cell)
      for (double x = co.cell / 2; x < 6; x += co.cell) {
        const Vec3 p(x, y, z);
        const std::size_t before = probe.knownCells();
        mmm::Box3 b;
        b.extend(p), b.extend(p);
        probe.markSeen(b, 5, [&](const Vec3& x) { return (x - p).norm() < 1e-6; });  // is p a counted cell?
        if (probe.knownCells() == before) continue;
        in2 += (p - c).norm() <= 2;
        in1 += (p - c).norm() <= 1;
      }
  EXPECT_EQ(marked.knownCells(), in2);
  EXPECT_NEAR(marked.repeatedShare(), double(in1) / double(in2), 1e-12);
  EXPECT_NEAR(marked.coverage(), double(in2) / double(expect), 1e-12);
  // Without `known`, a second sight is a second exploration.
  EXPECT_NEAR(marked.reexploredShare(), double(in1) / double(in2), 1e-12);

  // Re-explored: robot 1 explores the ball of 2 m; robot 2 sees the ball of 1.5 m around a point 1 m
  // away, while its library holds the half-space x < 3 (merged from robot 1); robot 3 sees that ball
  // with an empty library.
  mmm::sim::CoverageGrid re(w.grid, w.start, co);
  const Vec3 c2 = c + Vec3(1, 0, 0);
  auto in_ball2 = [&](const Vec3& x) { return (x - c2).norm() <= 1.5; };
  re.markSeen(box, 0, [&](const Vec3& x) { return (x - c).norm() <= 2; });
  re.markSeen(box, 1, in_ball2, [&](const Vec3& x) { return x.x() < 3; });
  const double after_two = re.reexploredShare();
  re.markSeen(box, 2, in_ball2, [](const Vec3&) { return false; });
  // The same counts cell by cell: explorers of each cell, by the rule written out.
  std::size_t known = 0, known_two = 0, twice = 0, explored_twice = 0, explored_twice_two = 0;
  for (double z = co.cell / 2; z < 2; z += co.cell)
    for (double y = co.cell / 2; y < 5; y += co.cell)
      for (double x = co.cell / 2; x < 6; x += co.cell) {
        const Vec3 p(x, y, z);
        mmm::sim::CoverageGrid one(w.grid, w.start, co);
        mmm::Box3 b;
        b.extend(p), b.extend(p);
        one.markSeen(b, 5, [&](const Vec3& q) { return (q - p).norm() < 1e-6; });
        if (one.knownCells() == 0) continue;  // not a counted cell
        const bool s1 = (p - c).norm() <= 2, s2 = in_ball2(p);
        const int seers = int(s1) + 2 * int(s2);
        if (seers == 0) continue;
        ++known;
        twice += seers >= 2;
        // Robot 1 explores what it sees; robot 2 what it sees outside its library, or everything
        // when nobody explored the cell before it; robot 3 everything it sees (its library is empty).
        const int explorers_two = int(s1) + int(s2 && (!s1 || p.x() >= 3));
        explored_twice_two += explorers_two >= 2;
        explored_twice += explorers_two + int(s2) >= 2;
        known_two += s1 || s2;
      }
  ASSERT_GT(known, 0u);
  ASSERT_GT(explored_twice_two, 0u);
  EXPECT_LT(explored_twice_two, explored_twice);  // robot 2's library spared some cells
  EXPECT_NEAR(after_two, double(explored_twice_two) / double(known_two), 1e-12);
  EXPECT_EQ(re.knownCells(), known);
  EXPECT_NEAR(re.repeatedShare(), double(twice) / double(known), 1e-12);
  EXPECT_NEAR(re.reexploredShare(), double(explored_twice) / double(known), 1e-12);
  EXPECT_LT(re.reexploredShare(), re.repeatedShare() + 1e-12);
}

// 2, 3 and 4 robots on seeded worlds reach 99% within the time limit, and every run satisfies the protocol.
TEST(Simulator, TeamsOfTwoToFourCoverSeededWorldsByTheProtocol) {
  // The sanitizer pass: one team of three (the release pass runs every size on two worlds each).
  const bool whole = mmm::test::testScale() >= 1;
  for (std::size_t robots : {2u, 3u, 4u})
    for (int s = 0; s < (whole ? 2 : robots == 3 ? 1 : 0); ++s) {
      const auto w = smallWorld(std::uint64_t(10 + s));
      const auto o = options(robots, w.start, std::uint64_t(s + 1));
      const json run = mmm::sim::simulate(w.grid, "seeded world", o);
      const std::string what = std::to_string(robots) + " robots, world seed " + std::to_string(10 + s);
      EXPECT_TRUE(run["finished"].get<bool>()) << what << ": " << run["end"] << " at coverage " << run["coverage"];
      EXPECT_GE(run["coverage"].get<double>(), 0.99) << what;
      EXPECT_FALSE(run["exploration_time"]["99"].is_null()) << what;
      EXPECT_GE(run["meetings"].size(), 1u) << what;
      EXPECT_EQ(run["meetings"][0]["kind"], "first") << what;
      EXPECT_EQ(run["meetings"][0]["participants"].size(), robots) << what;
      EXPECT_GT(run["bytes"]["total"].get<std::uint64_t>(), 0u) << what;
      checkRun(w.grid, run, o.comm_range, what);
    }
}

TEST(Simulator, SameSeedSameRunJsonByteForByte) {
  const auto w = smallWorld(21);
  auto o = options(2, w.start, 7);
  o.packet_loss = 0.2;
  const std::string a = mmm::sim::simulate(w.grid, "w", o).dump();
  const std::string b = mmm::sim::simulate(w.grid, "w", o).dump();
  EXPECT_EQ(a, b);
  if (mmm::test::testScale() < 1) return;  // (the release pass checks the other seed)
  o.seed = 8;  // another seed: other losses
  EXPECT_NE(mmm::sim::simulate(w.grid, "w", o).dump(), a);
}

TEST(Simulator, ALostRobotIsPresumedLostAndTheOtherGoesOn) {
  const auto w = smallWorld(12, 28, 10, false);  // whole: in a smaller world robot 1 is done before the rendezvous
  auto o = options(2, w.start, 3);
  o.failures.push_back({2, 8.0});
  o.meeting_timeout = 10;
  o.target = 0.999;  // (so that robot 1 is not done before the rendezvous)
  // Robot 1 alone: it waits at the first rendezvous, gives robot 2 up and explores on by missions to itself.
  const json run = mmm::sim::simulate(w.grid, "w", o);
  EXPECT_TRUE(run["finished"].get<bool>()) << run["end"] << " at " << run["coverage"];
  ASSERT_GE(run["meetings"].size(), 2u);
  EXPECT_EQ(run["meetings"][1]["kind"], "timeout");
  EXPECT_GE(run["meetings"][1]["time"].get<double>(), run["meetings"][1]["mission_time"].get<double>() + o.meeting_timeout - 1e-9);
  EXPECT_FALSE(run["robots"][1]["alive"].get<bool>());
  bool presumed = false;
  for (const auto& m : run["meetings"]) {
    if (m["time"].get<double>() <= 8.0) continue;
    for (auto p : m["participants"]) EXPECT_NE(p.get<int>(), 2) << "the failed robot took part in meeting " << m["id"];
    for (auto p : m.value("presumed_lost", json::array())) presumed |= p.get<int>() == 2;
  }
  EXPECT_TRUE(presumed) << "no meeting presumed robot 2 lost";
  checkRun(w.grid, run, o.comm_range, "robot 2 fails at 8 s");
}

TEST(Simulator, LostPacketsAreSentAgainAndCounted) {
  const auto w = smallWorld(13);
  auto o = options(2, w.start, 5);
  const json clean = mmm::sim::simulate(w.grid, "w", o);
  o.packet_loss = 0.3;
  const json lossy = mmm::sim::simulate(w.grid, "w", o);
  EXPECT_TRUE(lossy["finished"].get<bool>());
  EXPECT_GT(lossy["bytes"]["packets_lost"].get<std::uint64_t>(), 0u);
  EXPECT_EQ(clean["bytes"]["packets_lost"].get<std::uint64_t>(), 0u);
  // The same exploration (retransmission takes no simulated time), more bytes on the air.
  EXPECT_EQ(lossy["exploration_time"], clean["exploration_time"]);
  EXPECT_GT(lossy["bytes"]["total"].get<std::uint64_t>(), clean["bytes"]["total"].get<std::uint64_t>());
  std::uint64_t by_record = 0;
  for (const auto& [k, v] : lossy["bytes"]["by_record"].items()) by_record += v.get<std::uint64_t>();
  EXPECT_EQ(by_record, lossy["bytes"]["total"].get<std::uint64_t>());
  checkRun(w.grid, lossy, o.comm_range, "30% packet loss");
}

TEST(Simulator, DuplicatedAndOvertakenPacketsChangeNothingButTheBytes) {
  // A duplicate repeats what the receiver has just applied; an overtaken copy arrives after its content
  // came by the retransmission: both must be ignored as replays. So the run is the clean run, meeting
  // for meeting and library for library, with more bytes on the air.
  const auto w = smallWorld(16);
  auto o = options(3, w.start, 4);
  const json clean = mmm::sim::simulate(w.grid, "w", o);
  o.duplicate = 0.5;
  o.reorder = 0.5;
  const json faulty = mmm::sim::simulate(w.grid, "w", o);
  EXPECT_TRUE(faulty["finished"].get<bool>()) << faulty["end"];
  const auto& b = faulty["bytes"];
  EXPECT_GT(b["packets_duplicated"].get<std::uint64_t>(), 0u);
  EXPECT_GT(b["packets_overtaken"].get<std::uint64_t>(), 0u);
  EXPECT_EQ(b["packets_refused"].get<std::uint64_t>(), 0u) << faulty["packet_errors"].dump();
  EXPECT_GE(b["packets_ignored"].get<std::uint64_t>(), b["packets_duplicated"].get<std::uint64_t>());
  EXPECT_EQ(clean["bytes"]["packets_ignored"].get<std::uint64_t>(), 0u);
  EXPECT_GT(b["total"].get<std::uint64_t>(), clean["bytes"]["total"].get<std::uint64_t>());
  EXPECT_EQ(faulty["exploration_time"], clean["exploration_time"]);
  ASSERT_EQ(faulty["meetings"].size(), clean["meetings"].size());
  for (std::size_t i = 0; i < clean["meetings"].size(); ++i)
    EXPECT_EQ(faulty["meetings"][i]["library_crc"], clean["meetings"][i]["library_crc"]) << "meeting " << i + 1;
  checkRun(w.grid, faulty, o.comm_range, "duplicated and overtaken packets");
}

// Where a robot of the run was at time t (its last trajectory point at or before t).
Vec3 positionAt(const json& run, std::uint32_t robot, double t) {
  Vec3 p = Vec3::Zero();
  for (const auto& q : run["robots"][robot - 1]["trajectory"]) {
    if (q[0].get<double>() > t + 1e-9) break;
    p = place(q);
  }
  return p;
}

TEST(Simulator, ARobotLateToItsMeetingIsWaitedForOrGivenUp) {
  const auto w = smallWorld(12, 28, 10, false);
  auto o = options(2, w.start, 3);
  o.meeting_timeout = 10;
  o.target = 1.0;    // (so that the run is not done before the second rendezvous)
  o.min_area = 0;    // (every super viewpoint planned: with the default, robot 1 meets robot 2 early, standing)
  // The first meeting (at the start) plans mission 1: rendezvous R at time T. Robot 2 is held where
  // it is at time H until some time E; the later E, the later it comes. Each E ends in a meeting
  // before T, or robot 1 waits for it past T, or gives it up at T + timeout. The rule is checked in
  // every run; the E's are spread so that both of the last two happen (where they fall moves with
  // every change to the polytopes, so they are not fixed). H is the first of a few times at which
  // robot 2, held past the timeout, is not met on robot 1's way before T (where robot 1 passes
  // moves with the polytopes too).
  const json on_time = mmm::sim::simulate(w.grid, "w", o);
  ASSERT_GE(on_time["meetings"].size(), 2u);
  const json& plan = on_time["meetings"][0]["next"];
  ASSERT_EQ(plan["mission"], 1);
  const double T = plan["time"].get<double>();
  const Vec3 R = at(plan["rendezvous"]);
  // Mission 1 as robot 1 saw it (robot 2, coming after it gave up, gives robot 1 up in turn).
  auto missionOne = [](const json& run) {
    for (const auto& x : run["meetings"])
      if (x.value("mission", 0) == 1 && x["participants"][0] == 1) return &x;
    return static_cast<const json*>(nullptr);
  };
  double H = -1;
  json held_past;  // H's run held until T + 30, the last of `ends` below
  for (double h : {10.0, 20.0, 5.0, 15.0, 30.0}) {
    if ((positionAt(on_time, 2, h) - R).norm() <= o.comm_range + 1) continue;
    o.delays = {{2, h, T + 30 - h}};
    json held = mmm::sim::simulate(w.grid, "w", o);
    const json* m = missionOne(held);
    if (m && (*m)["kind"] == "timeout") {
      H = h;
      held_past = std::move(held);
      break;
    }
  }
  ASSERT_GE(H, 0) << "robot 2 held at any of the times tried is met before T, or near its rendezvous";
  std::vector<double> ends = {T + 30};
  if (mmm::test::testScale() >= 1) ends = {T - 30, T - 20, T - 10, T - 5, T, T + 5, T + 30};  // (the sanitizer pass: the timeout alone)
  bool waited = false, given_up = false;
  for (double end : ends) {
    o.delays = {{2, H, end - H}};
    const json run = end == T + 30 ? held_past : mmm::sim::simulate(w.grid, "w", o);
    const std::string what = "held until " + std::to_string(end) + " s (T = " + std::to_string(T) + " s)";
    SCOPED_TRACE(what);
    EXPECT_TRUE(run["finished"].get<bool>()) << run["end"];
    const json* m = missionOne(run);
    ASSERT_NE(m, nullptr) << "mission 1 never met";
    EXPECT_EQ((*m)["mission_time"].get<double>(), T);
    if ((*m)["participants"].size() == 2 && (*m)["time"].get<double>() > T) {
      // Late, within the timeout: robot 1 waited; the meeting is when robot 2 came in reach.
      waited = true;
      EXPECT_EQ((*m)["participants"], json::array({1, 2}));
      EXPECT_LE((*m)["time"].get<double>(), T + o.meeting_timeout + o.dt + 1e-9);
      EXPECT_EQ((*m)["arrivals"]["2"].get<double>(), (*m)["time"].get<double>());
      EXPECT_TRUE((*m)["presumed_lost"].empty());
      EXPECT_TRUE(run["robots"][0]["presumes_lost"].empty());
    } else if ((*m)["kind"] == "timeout") {
      // Given up: robot 2 was not in reach at T + timeout; robot 1 explores on alone by missions to
      // itself, and robot 2, moving again, is not lost for good (they may meet again).
      given_up = true;
      EXPECT_EQ((*m)["participants"], json::array({1}));
      EXPECT_EQ((*m)["presumed_lost"], json::array({2}));
      EXPECT_NEAR((*m)["time"].get<double>(), T + o.meeting_timeout, o.dt + 1e-9);
      EXPECT_GT((positionAt(run, 2, T + o.meeting_timeout) - R).norm(), o.comm_range - 1e-9);
      EXPECT_TRUE(run["robots"][1]["alive"].get<bool>());
      const auto& tr = run["robots"][1]["trajectory"];
      EXPECT_GT(tr.back()[0].get<double>(), end) << "robot 2 never moved again";
    }
    checkRun(w.grid, run, o.comm_range, what, false);
  }
  EXPECT_TRUE(given_up);
  if (mmm::test::testScale() >= 1) {
    EXPECT_TRUE(waited);
  }
}

TEST(Simulator, OneRobotExploresAloneByMissionsToItself) {
  const auto w = smallWorld(14);
  const auto o = options(1, w.start);
  const json run = mmm::sim::simulate(w.grid, "w", o);
  EXPECT_TRUE(run["finished"].get<bool>()) << run["end"] << " at " << run["coverage"];
  EXPECT_EQ(run["independent_percent"].get<double>(), 0.0);
  EXPECT_EQ(run["repeated_percent"].get<double>(), 0.0);
  EXPECT_EQ(run["reexplored_percent"].get<double>(), 0.0);
  checkRun(w.grid, run, o.comm_range, "one robot");
}

TEST(Simulator, BadOptionsAndStartsAreRefused) {
  const auto w = smallWorld(15);
  auto o = options(2, w.start);
  o.method = "frontier";
  EXPECT_THROW(mmm::sim::simulate(w.grid, "w", o), mmm::UsageError);
  o = options(0, w.start);
  EXPECT_THROW(mmm::sim::simulate(w.grid, "w", o), mmm::UsageError);
  o = options(2, w.start);
  o.packet_loss = 0.95;
  EXPECT_THROW(mmm::sim::simulate(w.grid, "w", o), mmm::UsageError);
  o = options(2, Vec3(0.05, 0.05, 0.05));  // in the floor and the wall
  EXPECT_THROW(mmm::sim::simulate(w.grid, "w", o), mmm::DataError);
  o = options(2, Vec3(std::nan(""), 1, 1));
  EXPECT_THROW(mmm::sim::simulate(w.grid, "w", o), mmm::UsageError);
  o = options(2, w.start);
  o.failures.push_back({3, 1.0});
  EXPECT_THROW(mmm::sim::simulate(w.grid, "w", o), mmm::UsageError);
  o = options(2, w.start);
  o.delays.push_back({1, 5.0, -1.0});
  EXPECT_THROW(mmm::sim::simulate(w.grid, "w", o), mmm::UsageError);
  o = options(2, w.start);
  o.duplicate = std::nan("");
  EXPECT_THROW(mmm::sim::simulate(w.grid, "w", o), mmm::UsageError);
  o = options(2, w.start);
  o.reorder = 1.0;
  EXPECT_THROW(mmm::sim::simulate(w.grid, "w", o), mmm::UsageError);
}

// The world maps of the shared data (the real scans are not worlds; fr_078's start is given).
TEST(Simulator, SharedWorldMapsAreCoveredByTwoRobots) {
  struct Case {
    const char* file;
  };
  const Case cases[] = {{"office_surface.pcd"}, {"pillar.pcd"}};
  // A shared map costs a minute and a half under ASan: the sanitizer pass leaves them to the release pass.
  if (mmm::test::testScale() < 1) GTEST_SKIP() << "the release pass runs the shared maps (MMM_TEST_SCALE < 1)";
  for (int i = 0; i < 2; ++i) {
    const auto& c = cases[i];
    if (!std::filesystem::exists(mmm::test::dataDir() / c.file)) GTEST_SKIP() << "shared data " << c.file << " not found";
    const auto grid = mmm::map::loadMap((mmm::test::dataDir() / c.file).string());
    const Vec3 start = mmm::sim::defaultStart(grid);
    ASSERT_EQ(grid.state(start), mmm::map::Occupancy::free) << c.file;
    const auto o = options(2, start);
    const json run = mmm::sim::simulate(grid, c.file, o);
    EXPECT_TRUE(run["finished"].get<bool>()) << c.file << ": " << run["end"] << " at " << run["coverage"];
    checkRun(grid, run, o.comm_range, c.file);
  }
}

}  // namespace

// ---- the baselines (--method burgard|rooker|global) -------------------------------------------------

// Burgard's Table I against a brute force over every order in which robots could be served: the
// greedy pick is the pair with the best utility minus scaled cost at each round.
TEST(FrontierAssignment, FollowsBurgardsTableIAgainstAReferenceByHand) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0, 20);
  for (int trial = 0; trial < 200; ++trial) {
    mmm::sim::AssignmentProblem p;
    const std::size_t robots = 1 + trial % 4, targets = 1 + std::size_t(trial % 7);
    for (std::size_t t = 0; t < targets; ++t) p.targets.push_back(Vec3(u(rng), u(rng), 1));
    for (std::size_t i = 0; i < robots; ++i) {
      std::vector<double> c;
      for (std::size_t t = 0; t < targets; ++t) c.push_back(trial % 5 == 0 && t == 0 ? mmm::plan::kUnreachable : 1 + u(rng));
      p.cost.push_back(c);
    }
    if (trial % 3 == 0) p.held.push_back(Vec3(u(rng), u(rng), 1));
    const auto got = mmm::sim::assignTargets(p);
    ASSERT_EQ(got.size(), robots);
    // The reference, written out again: utilities, discounts, the best pair per round.
    std::vector<double> U(targets, 1);
    auto P = [&](const Vec3& a, const Vec3& b) { const double d = (a - b).norm(); return d < p.range ? 1 - d / p.range : 0.0; };
    for (const auto& h : p.held)
      for (std::size_t t = 0; t < targets; ++t) U[t] -= P(h, p.targets[t]);
    std::vector<double> most(robots, 0);
    for (std::size_t i = 0; i < robots; ++i)
      for (double c : p.cost[i])
        if (c != mmm::plan::kUnreachable) most[i] = std::max(most[i], c);
    std::set<std::size_t> served;
    for (std::size_t round = 0; round < robots; ++round) {
      double best = -1e300;
      std::size_t bi = robots, bt = 0;
      for (std::size_t i = 0; i < robots; ++i)
        for (std::size_t t = 0; t < targets && !served.count(i); ++t)
          if (p.cost[i][t] != mmm::plan::kUnreachable && U[t] - p.cost[i][t] / most[i] > best) best = U[t] - p.cost[i][t] / most[i], bi = i, bt = t;
      if (bi == robots) break;
      ASSERT_TRUE(got[bi].has_value()) << "trial " << trial << ": robot " << bi;
      EXPECT_EQ(*got[bi], bt) << "trial " << trial << ": robot " << bi;
      served.insert(bi);
      for (std::size_t t = 0; t < targets; ++t) U[t] -= P(p.targets[bt], p.targets[t]);
    }
    for (std::size_t i = 0; i < robots; ++i)
      if (!served.count(i)) {
        EXPECT_FALSE(got[i].has_value()) << "trial " << trial << ": robot " << i << " reaches no target";
      }
  }
  // The point of the discount: two robots side by side, two targets equally far in opposite
  // directions, get one each (without it both would take the first).
  mmm::sim::AssignmentProblem two;
  two.targets = {Vec3(-8, 0, 1), Vec3(8, 0, 1)};
  two.cost = {{8, 8}, {8, 8}};
  const auto g = mmm::sim::assignTargets(two);
  ASSERT_TRUE(g[0] && g[1]);
  EXPECT_NE(*g[0], *g[1]);
}

// Positions of every robot at each step's end (the last trajectory point at or before it).
std::vector<std::vector<Vec3>> positionsByStep(const json& run, double dt) {
  std::vector<std::vector<Vec3>> out;
  const double end = run["time"].get<double>();
  for (double t = 0; t <= end + 1e-9; t += dt) {
    std::vector<Vec3> at_t;
    for (std::uint32_t k = 1; k <= run["robots"].size(); ++k) at_t.push_back(positionAt(run, k, t));
    out.push_back(at_t);
  }
  return out;
}

bool connected(const mmm::map::VoxelGrid& truth, const std::vector<Vec3>& p, double range) {
  std::set<std::size_t> reached = {0};
  for (bool grew = true; grew;) {
    grew = false;
    for (std::size_t a = 0; a < p.size(); ++a)
      for (std::size_t b = 0; b < p.size(); ++b)
        if (reached.count(a) && !reached.count(b) && (p[a] - p[b]).norm() <= range && segmentFree(truth, p[a], p[b])) reached.insert(b), grew = true;
  }
  return reached.size() == p.size();
}

// Each baseline explores a seeded world to 99% in the same simulator, through free space only;
// global never leaves anyone out of contact, and rooker keeps the team connected at every step.
TEST(Baselines, BurgardRookerAndGlobalCoverSeededWorlds) {
  const auto w = smallWorld(10);
  // (The sanitizer pass: rooker alone, which goes through every path the others take but the contact exchange.)
  const bool whole = mmm::test::testScale() >= 1;
  for (const char* method : {"burgard", "global", "rooker"}) {
    if (!whole && std::string(method) != "rooker") continue;
    auto o = options(2, w.start, 2);
    o.method = method;
    o.time_limit = 1500;
    const json run = mmm::sim::simulate(w.grid, "seeded world", o);
    SCOPED_TRACE(method);
    EXPECT_EQ(run["method"], method);
    EXPECT_TRUE(run["finished"].get<bool>()) << run["end"] << " at coverage " << run["coverage"];
    EXPECT_TRUE(run["meetings"].empty());
    checkRun(w.grid, run, o.comm_range, method);
    if (std::string(method) == "global") {
      EXPECT_EQ(run["independent_percent"].get<double>(), 0.0);
    }
    if (std::string(method) == "burgard") {
      EXPECT_GT(run["bytes"]["total"].get<std::uint64_t>(), 0u);
    }
    if (std::string(method) == "rooker") {
      std::size_t steps = 0;
      for (const auto& p : positionsByStep(run, o.dt)) {
        ASSERT_TRUE(connected(w.grid, p, o.comm_range)) << "the team split at step " << steps;
        ++steps;
      }
      EXPECT_GT(steps, 10u);
      EXPECT_EQ(run["independent_percent"].get<double>(), 0.0);
    }
  }
}

// The `preset` world of `seed`, as `mmm-sim --world PRESET --world-seed S` makes it.
mmm::world::World presetWorld(const std::string& preset, std::uint64_t seed) {
  auto spec = mmm::world::presetSpec(preset);
  spec.seed = seed;
  return mmm::world::generateWorld(spec);
}

// A run in the `preset` world of `seed` (world and run alike), as `mmm-sim --world PRESET
// --world-seed S --seed S` makes it, cut at `time_limit`; `tweak` changes its options (the default:
// none), and the world is kept in `world` when given.
json presetRun(const std::string& preset, std::uint64_t seed, std::size_t robots, const std::string& method, double time_limit,
               const std::function<void(mmm::sim::SimOptions&)>& tweak = {}, mmm::world::World* world = nullptr) {
  const auto w = presetWorld(preset, seed);
  mmm::sim::SimOptions o;
  o.robots = robots;
  o.start = w.start;
  o.seed = seed;
  o.method = method;
  o.time_limit = time_limit;
  if (tweak) tweak(o);
  json run = mmm::sim::simulate(w.grid, preset + " world, seed " + std::to_string(seed), o);
  if (world) *world = w;
  return run;
}

json largeRun(std::uint64_t seed, std::size_t robots, const std::string& method, double time_limit) {
  return presetRun("large", seed, robots, method, time_limit);
}

// Rooker's team keeps moving and stays connected. Before 0f3b987 the followers in convoy kept 0.2 m
// behind the one they followed; where a leader's step turned a corner, the step's end lay out of a
// follower's sight, so the leader waited for the follower and the follower for the leader: from 344 s
// of this run on no robot moved again (14 of the grid's 47 Rooker runs of two to four robots stuck
// so). The test failed on that code. Since the anchor lost its team mates' discount (3f959a5) the
// team no longer comes to that corner here, so the test guards the property (in every 60 s window
// some robot moves more than a metre; the team connected at every step), not that one regression.
TEST(Baselines, RookersConvoyTurnsCornersAndKeepsMoving) {
  if (mmm::test::testScale() < 1) GTEST_SKIP() << "a 5,500 m^2 world, 4 robots: the release pass runs this";
  constexpr double kEnd = 420;
  mmm::world::World w;
  const json run = presetRun("medium", 3, 4, "rooker", kEnd, {}, &w);
  ASSERT_EQ(run["robots"].size(), 4u);
  for (double t0 = 0; t0 + 60 <= kEnd; t0 += 10) {
    double farthest = 0;
    for (std::uint32_t k = 1; k <= 4; ++k)
      for (double t = t0; t <= t0 + 60; t += 2) farthest = std::max(farthest, (positionAt(run, k, t) - positionAt(run, k, t0)).norm());
    ASSERT_GT(farthest, 1.0) << "no robot moved a metre from " << t0 << " s to " << t0 + 60 << " s";
  }
  std::size_t step = 0;
  for (const auto& p : positionsByStep(run, mmm::sim::SimOptions{}.dt)) {
    ASSERT_TRUE(connected(w.grid, p, mmm::sim::SimOptions{}.comm_range)) << "the team split at step " << step;
    ++step;
  }
}

// Every window of `span` seconds of trajectory `tr` that ends before it does: `window(i, j, farthest)`
// with its first entry i, its last entry j and how far any entry of it lies from entry i; stops at the
// first fatal failure. Returns how many windows there were.
template <class Window>
std::size_t trajectoryWindows(const json& tr, double span, Window&& window) {
  std::size_t windows = 0;
  for (std::size_t i = 0; i < tr.size(); ++i) {
    const double t0 = tr[i][0].get<double>();
    if (t0 + span > tr.back()[0].get<double>()) break;
    const Vec3 p0 = place(tr[i]);
    double farthest = 0;
    std::size_t j = i;
    for (; j + 1 < tr.size() && tr[j + 1][0].get<double>() <= t0 + span; ++j) farthest = std::max(farthest, (place(tr[j + 1]) - p0).norm());
    window(i, j, farthest);
    ++windows;
    if (::testing::Test::HasFatalFailure()) break;  // the first window that fails is the report
  }
  return windows;
}

// Rooker's team of two keeps together, so it can always do what one robot alone does, with a second
// sensor along: it is no slower (10% allowed). Before, the anchor discounted its targets by those its
// follower held, which lie within reach of the anchor's own last target: it was driven away from
// where it was going, and back, and drove twice one robot's way (811 s against 394 s here).
TEST(Baselines, RookersTeamOfTwoIsNoSlowerThanOneRobot) {
  if (mmm::test::testScale() < 1) GTEST_SKIP() << "two whole explorations: the release pass runs this";
  const json one = presetRun("small", 1, 1, "rooker", 2500), two = presetRun("small", 1, 2, "rooker", 2500);
  ASSERT_TRUE(one["finished"].get<bool>() && two["finished"].get<bool>());
  const double t1 = one["exploration_time"]["99"].get<double>(), t2 = two["exploration_time"]["99"].get<double>();
  EXPECT_LE(t2, 1.1 * t1) << "two robots " << t2 << " s, one " << t1 << " s";
}

// Alone, a Rooker robot has no team to keep and a Burgard robot no team mate's target to discount:
// both are the same greedy frontier explorer, and explore alike, step for step (the fairness row of
// BENCHMARKS.md, issue 9). Before, a lone Rooker robot ended each step at its first scan, as a robot
// with a team must (the way on was not checked against the team), and took 2-8% longer: on this
// world 348.5 s to 99% against 336.5 s, and over the grid's single-robot runs 412 s against 394 s on
// the small world, which put the row at 1.19.
TEST(Baselines, ALoneRookerRobotExploresAsALoneBurgardRobot) {
  const json rooker = presetRun("small", 3, 1, "rooker", 1500), burgard = presetRun("small", 3, 1, "burgard", 1500);
  ASSERT_TRUE(rooker["finished"].get<bool>() && burgard["finished"].get<bool>());
  EXPECT_EQ(rooker["exploration_time"], burgard["exploration_time"]);
  EXPECT_EQ(rooker["robots"][0]["trajectory"], burgard["robots"][0]["trajectory"]);
  EXPECT_EQ(rooker["coverage_over_time"], burgard["coverage_over_time"]);
}

// Polytopes that clip corners often (16 x 3 rays a ring, no refinement, cast without their margin
// and safety rounds): what makes robots meet the ground truth on their routes, for the tests of what
// they do then.
void coarsePolytopes(mmm::sim::SimOptions& o) {
  o.star.margin = 0;
  o.star.safety_rounds = 0;
  o.star.rays_h = 16;
  o.star.rays_v = 3;
  o.star.refine_depth = 0;
}

// A baseline robot whose step the ground truth blocks twice where it stands gives its target up: the
// way found again from there is the same (its library cannot show what stops it). The default
// polytopes clip a corner too rarely to show it (no grid run of any method is blocked twice), so
// here they are coarse (16 x 3 rays a ring, no refinement) and cast without their margin and safety
// rounds, and clip corners often. Without the rule Burgard's robots were blocked 170, 893 and 1,570
// times in these runs and none finished in 600 s; with it, 22-38 times, and all finish.
TEST(Baselines, ARobotBlockedTwiceWhereItStandsGivesItsTargetUp) {
  for (std::uint64_t seed : {1, 2, 3}) {
    SCOPED_TRACE(seed);
    const json run = presetRun("small", seed, 2, "burgard", 600, coarsePolytopes);
    EXPECT_TRUE(run["finished"].get<bool>()) << run["end"] << " at coverage " << run["coverage"];
    EXPECT_GT(run["blocked_moves"].get<std::uint64_t>(), 0u);  // (the runs do show what the rule is for)
    EXPECT_LT(run["blocked_moves"].get<std::uint64_t>(), 100u);
  }
}

// An MMM robot stopped by the ground truth on a leg of its route never plans that leg again (its
// pose graph cuts it: plan::BlockedLeg). Its library holds the leg free, so the way planned again from
// where it stands was the same, and the robot was stopped there every step to the time limit, scanning
// each time. With coarsePolytopes, these runs were blocked 1,546, 409 and 2,686 times, and the first
// and last did not finish in 900 s (58% and 92%); with the cut, 11, 2 and 1 times, and all three finish.
TEST(Simulator, AnMmmRobotBlockedOnItsRouteDoesNotTakeThatLegAgain) {
  for (const auto& [seed, robots] : {std::pair<std::uint64_t, std::size_t>{1, 1}, {3, 1}, {3, 2}}) {
    SCOPED_TRACE("seed " + std::to_string(seed) + ", " + std::to_string(robots) + " robots");
    const json run = presetRun("small", seed, robots, "mmm", 900, coarsePolytopes);
    EXPECT_TRUE(run["finished"].get<bool>()) << run["end"] << " at coverage " << run["coverage"];
    EXPECT_GT(run["blocked_moves"].get<std::uint64_t>(), 0u);  // (the runs do show what the cut is for)
    EXPECT_LT(run["blocked_moves"].get<std::uint64_t>(), 50u);
  }
}

// A baseline robot finds the way to its target again after every scan; a new way is taken only when
// shorter than the rest of the one held. Before that rule, from 447 s of this run on, the way from
// each of two scans 2 m apart passed by the other's origin, and the robot drove back and forth
// between them to the time limit. Here: in no 60 s window does the robot stay within 3 m of where
// the window began (at 1 m/s it drives 60 m in one).
TEST(Baselines, ARobotDoesNotTurnBackAndForthOnItsWayToATarget) {
  if (mmm::test::testScale() < 1) GTEST_SKIP() << "a 10,000 m^2 world: the release pass runs this";
  const json run = largeRun(4, 1, "burgard", 600);
  const auto& tr = run["robots"][0]["trajectory"];
  ASSERT_GT(tr.size(), 100u);
  const std::size_t windows = trajectoryWindows(tr, 60, [&](std::size_t i, std::size_t, double farthest) {
    ASSERT_GT(farthest, 3.0) << "the robot stayed within " << farthest << " m of " << place(tr[i]).transpose() << " from " << tr[i][0]
                             << " s for 60 s";
  });
  EXPECT_GT(windows, 100u);
}

// An MMM robot's lonely route keeps its order on a tie (plan::planLonely). Before that rule, from
// 728 s of this run on, robot 1's route from each of two scans 2 m apart went first to the other
// side of the world, east from one and west from the other, at the same time to the bit, and the
// robot drove back and forth between them to the end of the run (848.5 s). Here: no robot drives
// more than 20 m in a 60 s window and stays within 3 m of where the window began (a robot waiting
// at a rendezvous drives nothing, and is not turning back and forth).
TEST(MmmSim, ARobotDoesNotTurnBackAndForthOnATiedRoute) {
  if (mmm::test::testScale() < 1) GTEST_SKIP() << "a 10,000 m^2 world with 3 robots: the release pass runs this";
  const json run = largeRun(5, 3, "mmm", 800);
  std::size_t windows = 0;
  for (const auto& robot : run["robots"]) {
    const auto& tr = robot["trajectory"];
    ASSERT_GT(tr.size(), 100u);
    std::vector<double> driven = {0};  // along the trajectory, to each entry
    for (std::size_t i = 1; i < tr.size(); ++i) driven.push_back(driven.back() + (place(tr[i]) - place(tr[i - 1])).norm());
    windows += trajectoryWindows(tr, 60, [&](std::size_t i, std::size_t j, double farthest) {
      ASSERT_FALSE(farthest <= 3.0 && driven[j] - driven[i] > 20) << "robot " << robot["id"] << " drove " << driven[j] - driven[i] << " m within "
                                                                  << farthest << " m of " << place(tr[i]).transpose() << " from " << tr[i][0] << " s";
    });
  }
  EXPECT_GT(windows, 300u);
}

// The floor plan in run.json agrees with the coverage: as many known columns as the curve implies
// at least, each marked by a robot of the run, and nothing known where nothing is reachable.
TEST(Simulator, FloorPlanShowsWhoExploredWhat) {
  const auto w = smallWorld(11);
  const json run = mmm::sim::simulate(w.grid, "w", options(2, w.start, 4));
  const auto& fp = run["floor_plan"];
  ASSERT_EQ(fp["rows"].size(), fp["height"].get<std::size_t>());
  std::map<char, std::size_t> count;
  for (const auto& row : fp["rows"]) {
    ASSERT_EQ(row.get<std::string>().size(), fp["width"].get<std::size_t>());
    for (char c : row.get<std::string>()) ++count[c];
  }
  for (const auto& [c, n] : count) EXPECT_TRUE(c == ' ' || c == '.' || c == '1' || c == '2') << "unexpected '" << c << "'";
  EXPECT_GT(count['1'] + count['2'], 10 * count['.']) << "a finished run leaves little unknown";
  // A column is known when some reachable cell of it is: known columns x cells per column bound the known cells.
  const double cells_per_column = std::floor(2.0 / fp["cell"].get<double>());
  EXPECT_GE(double(count['1'] + count['2']) * cells_per_column, run["coverage"].get<double>() * run["world"]["reachable_cells"].get<double>() - 1e-9);
}
