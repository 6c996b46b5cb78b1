// mmm-plan as a host and a robot run it, on the libraries of the README's round (two robots that
// met): missions by every strategy visit every super viewpoint once and end at the rendezvous, along
// polylines that are free in the ground-truth map; lonely routes keep the deadline and their warm
// start; the matrix mode answers as JSON; bad input exits with its code and writes nothing.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "map/map_io.hpp"
#include "map/voxel_grid.hpp"
#include "plan/mission.hpp"
#include "plan/pose_graph.hpp"
#include "support.hpp"

namespace mmm {
namespace {

using test::run;
using test::toolPath;
using json = nlohmann::json;

struct Fixture {
  test::TempDir dir;
  std::string round, host, robots;
  map::VoxelGrid world;
};

// The round's outputs: the ctest fixture Pipelines.WorldRoundWithAMeeting made them (tests/CMakeLists.txt);
// run alone (not through ctest), the program makes them itself.
const Fixture& fixture() {
  static Fixture f = [] {
    Fixture x;
    x.round = MMM_ROUND_DIR;
    if (!std::filesystem::exists(x.round + "/host.mmm") || !std::filesystem::exists(x.round + "/route1.mmm")) {
      x.round = x.dir / "round";
      const auto r = run("MMM_BIN=" + std::string(MMM_TOOLS_DIR) + " bash " + MMM_SOURCE_DIR + "/pipelines/world-round.sh " + x.round);
      EXPECT_EQ(r.code, 0) << r.err;
    }
    x.host = x.round + "/host.mmm";
    x.world = map::loadMap(x.round + "/world.bt");
    x.robots = x.dir / "robots.json";
    // Where the two robots of the round ended, robot 2 faster and back from the start's meeting.
    std::ofstream(x.robots) << R"({"robots": [{"id": 1, "position": [25, 26.5, 1]},
      {"id": 2, "position": [23.5, 23.5, 1], "speed": 1.5, "last_mission": {"position": [25, 25, 1], "time": 0}}]})";
    return x;
  }();
  return f;
}

json info(const std::string& file) {
  const auto r = run(toolPath("mmm-info") + " --json --full " + file);
  EXPECT_EQ(r.code, 0) << r.err;
  return json::parse(r.out);
}
json summary(const std::string& path) { return json::parse(test::slurp(path)); }

// Every point of the polyline, every 5 cm, free in the ground truth.
void expectFree(const map::VoxelGrid& g, const json& line) {
  ASSERT_GE(line.size(), 2u);
  for (std::size_t i = 0; i + 1 < line.size(); ++i) {
    const Vec3 a(line[i][0].get<double>(), line[i][1].get<double>(), line[i][2].get<double>());
    const Vec3 b(line[i + 1][0].get<double>(), line[i + 1][1].get<double>(), line[i + 1][2].get<double>());
    const int steps = std::max(1, int(std::ceil((b - a).norm() / 0.05)));
    for (int s = 0; s <= steps; ++s) {
      const Vec3 p = a + (b - a) * (double(s) / steps);
      ASSERT_EQ(g.state(p), map::Occupancy::free) << "polyline point " << p.transpose() << " is not free";
    }
  }
}

TEST(MmmPlan, MissionsVisitEverySuperViewpointOnceAlongFreePolylines) {
  const auto& f = fixture();
  test::TempDir d;
  std::set<std::uint32_t> svps;
  const json host = info(f.host);
  for (const auto& s : host["super_viewpoints"]) svps.insert(s["id"].get<std::uint32_t>());
  ASSERT_GT(svps.size(), 3u);
  std::map<std::string, double> cost;
  for (const std::string strategy : {"furthest", "nearest", "shortest"}) {
    SCOPED_TRACE(strategy);
    const std::string mission = d / (strategy + ".mmm");
    // --min-area 0: every super viewpoint is planned (the default's smaller ones wait: below).
    const auto r = run(toolPath("mmm-plan") + " meeting " + f.host + " --robots " + f.robots + " --strategy " + strategy +
                       " --now 10 --extra-time 5 --min-area 0 -o " + mission + " --json " + (d / "s.json"));
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_TRUE(r.out.empty());
    const json m = info(mission);
    EXPECT_EQ(m["meeting"]["strategy"], strategy);
    const std::uint32_t meet = m["meeting"]["super_viewpoint"];
    EXPECT_TRUE(svps.count(meet));
    std::multiset<std::uint32_t> visited;
    ASSERT_EQ(m["routes"].size(), 2u);
    double longest = 0;
    for (const auto& route : m["routes"]) {
      for (const auto& v : route["visits"]) visited.insert(v.get<std::uint32_t>());
      expectFree(f.world, route["polyline"]);
      const auto& last = route["polyline"].back();
      EXPECT_NEAR((Vec3(last[0], last[1], last[2]) -
                   Vec3(m["meeting"]["position"][0], m["meeting"]["position"][1], m["meeting"]["position"][2])).norm(), 0, 1e-9);
      longest = std::max(longest, route["time"].get<double>());
    }
    std::multiset<std::uint32_t> expected(svps.begin(), svps.end());
    expected.erase(meet);
    EXPECT_EQ(visited, expected);
    EXPECT_GE(m["meeting"]["time"].get<double>(), 10 + 5 + longest - 1e-9);  // T_c
    cost[strategy] = m["meeting"]["cost"];
    const json s = summary(d / "s.json");
    EXPECT_GT(s["counts"]["pose_graph_edges"].get<int>(), 0);
  }
  // Shortest is the best rendezvous; with more super viewpoints than the exact solver takes (here 17)
  // each search is a heuristic under a time budget, so within 1%.
  EXPECT_LE(cost["shortest"], cost["furthest"] * 1.01);
  EXPECT_LE(cost["shortest"], cost["nearest"] * 1.01);
}

// --min-area: super viewpoints with less frontier area are left out of the mission while a larger
// one remains (the default, 0.5 m^2, and the round's median area), and all are planned when none
// is that large; the areas read back by mmm-info.
TEST(MmmPlan, SmallSuperViewpointsWaitWhileALargerOneRemains) {
  const auto& f = fixture();
  test::TempDir d;
  const json host = info(f.host);
  std::vector<double> areas;
  for (const auto& s : host["super_viewpoints"]) areas.push_back(s["area"].get<double>());
  std::sort(areas.begin(), areas.end());
  ASSERT_GT(areas.size(), 3u);
  const double median = areas[areas.size() / 2];
  std::size_t filtered = 0;
  for (const double min_area : {0.5, median, areas.back() * 2}) {
    SCOPED_TRACE(min_area);
    std::multiset<std::uint32_t> expected;
    const bool any = areas.back() >= min_area;
    for (const auto& s : host["super_viewpoints"])
      if (!any || s["area"].get<double>() >= min_area) expected.insert(s["id"].get<std::uint32_t>());
    filtered += host["super_viewpoints"].size() - expected.size();
    const std::string mission = d / "m.mmm";
    std::ostringstream a;
    a.precision(17);
    a << min_area;
    const auto r = run(toolPath("mmm-plan") + " meeting " + f.host + " --robots " + f.robots + " --now 10 --min-area " + a.str() +
                       " -o " + mission);
    ASSERT_EQ(r.code, 0) << r.err;
    const json m = info(mission);
    std::multiset<std::uint32_t> planned = {m["meeting"]["super_viewpoint"].get<std::uint32_t>()};
    for (const auto& route : m["routes"])
      for (const auto& v : route["visits"]) planned.insert(v.get<std::uint32_t>());
    EXPECT_EQ(planned, expected);
  }
  EXPECT_GT(filtered, 0u) << "no super viewpoint was small enough to wait: the test misses the filter";
  const auto bad = run(toolPath("mmm-plan") + " meeting " + f.host + " --robots " + f.robots + " --min-area nan -o " + (d / "x.mmm"));
  EXPECT_EQ(bad.code, 64) << bad.err;
  EXPECT_FALSE(std::filesystem::exists(d / "x.mmm"));
}

TEST(MmmPlan, LonelyRoutesKeepTheDeadlineAndTheirWarmStart) {
  const auto& f = fixture();
  test::TempDir d;
  const std::string mission = d / "m.mmm", route = d / "r.mmm", again = d / "r2.mmm";
  ASSERT_EQ(run(toolPath("mmm-plan") + " meeting " + f.host + " --robots " + f.robots + " --makespan-weight 1 -o " + mission).code, 0);
  const double deadline = info(mission)["meeting"]["time"];
  for (const std::string robot : {"1", "2"}) {
    const std::string lib = f.round + (robot == "1" ? "/library.mmm" : "/library2-as-1.mmm");
    auto r = run(toolPath("mmm-plan") + " lonely " + lib + " --robot " + robot + " --mission " + mission + " --now 12 -o " + route);
    ASSERT_EQ(r.code, 0) << r.err;
    const json a = info(route)["route"];
    EXPECT_FALSE(a["late"].get<bool>());
    EXPECT_LE(12 + a["time"].get<double>(), deadline + 1e-9);
    // The same moment with the route as warm start: worth at least as much (it is still feasible).
    r = run(toolPath("mmm-plan") + " lonely " + lib + " --robot " + robot + " --mission " + mission + " --now 12 --previous " + route +
            " --time-budget-ms 5 -o " + again);
    ASSERT_EQ(r.code, 0) << r.err;
    const json b = info(again)["route"];
    EXPECT_LE(12 + b["time"].get<double>(), deadline + 1e-9);
    EXPECT_GE(b["value"].get<double>(), a["value"].get<double>() - 1e-9);
  }
  // Too late to make it: straight to the meeting, flagged and warned, exit 0.
  const auto r = run(toolPath("mmm-plan") + " lonely " + f.round + "/library.mmm --robot 1 --mission " + mission + " --now " +
                     std::to_string(deadline) + " -o " + route);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("cannot reach the meeting by its time"), std::string::npos) << r.err;
  const json late = info(route)["route"];
  EXPECT_TRUE(late["late"].get<bool>());
  EXPECT_EQ(late["visits"].size(), 0u);
}

// A visit is worth its super viewpoint's frontier area times exp(-T / discount), T the robot's shortest
// travel time to it: the first visit's T is its arrival (its leg starts at the robot), every later one's
// at most its arrival. Penalised super viewpoints (on robot 2's route) are worth nothing (penalty 1).
TEST(MmmPlan, LonelyValuesAreDiscountedByTravelTime) {
  const auto& f = fixture();
  test::TempDir d;
  const std::string mission = d / "m.mmm", route = d / "r.mmm";
  ASSERT_EQ(run(toolPath("mmm-plan") + " meeting " + f.host + " --robots " + f.robots + " -o " + mission).code, 0);
  const std::string lib = f.round + "/library.mmm";
  const json held = info(lib);
  std::map<std::uint32_t, double> area;
  for (const auto& s : held["super_viewpoints"]) area[s["id"].get<std::uint32_t>()] = s["area"].get<double>();
  ASSERT_GT(area.size(), 3u);
  std::size_t discounted = 0;
  for (const double discount : {0.0, 100.0, 20.0}) {
    SCOPED_TRACE(discount);
    const auto r = run(toolPath("mmm-plan") + " lonely " + lib + " --robot 1 --mission " + mission + " --now 12 --min-area 0 --discount " +
                       std::to_string(discount) + " -o " + route);
    ASSERT_EQ(r.code, 0) << r.err;
    const json a = info(route)["route"];
    ASSERT_GT(a["visits"].size(), 0u);
    double sum = 0;
    for (std::size_t k = 0; k < a["visits"].size(); ++k) {
      const auto& v = a["visits"][k];
      const double full = area.at(v["super_viewpoint"].get<std::uint32_t>()), value = v["value"].get<double>();
      const double t = v["arrival"].get<double>() - 12;
      sum += value;
      if (discount == 0) {
        EXPECT_NEAR(value, full, 1e-4 * full);
      } else if (k == 0) {
        EXPECT_NEAR(value, full * std::exp(-t / discount), 1e-4 * full);
      } else {
        EXPECT_LE(value, full * (1 + 1e-6));
        EXPECT_GE(value, full * std::exp(-t / discount) * (1 - 1e-6));
      }
      discounted += discount > 0 && value < full * 0.99;
    }
    EXPECT_NEAR(a["value"].get<double>(), sum, 1e-9 * std::max(1.0, sum));
  }
  EXPECT_GT(discounted, 0u) << "no visit was far enough to be discounted: the test misses the rule";
  const auto bad = run(toolPath("mmm-plan") + " lonely " + lib + " --robot 1 --mission " + mission + " --discount -1 -o " + (d / "x.mmm"));
  EXPECT_EQ(bad.code, 64) << bad.err;
  EXPECT_FALSE(std::filesystem::exists(d / "x.mmm"));
}

// --urgency orders the visits worth the most soonest: the same super viewpoints as the quickest
// order (--urgency 0), within the deadline, and a higher sum of value x exp(-arrival / urgency),
// summed here from the route file's visits (--penalty 0: the other robot's super viewpoints count too, for
// more visits to order).
TEST(MmmPlan, LonelyUrgencyOrdersTheSameVisitsWorthTheMostSoonest) {
  const auto& f = fixture();
  test::TempDir d;
  const std::string mission = d / "m.mmm";
  ASSERT_EQ(run(toolPath("mmm-plan") + " meeting " + f.host + " --robots " + f.robots + " -o " + mission).code, 0);
  const std::string lib = f.round + "/library.mmm";
  auto plan = [&](double urgency) {
    const std::string route = d / ("r" + std::to_string(int(urgency)) + ".mmm");
    const auto r = run(toolPath("mmm-plan") + " lonely " + lib + " --robot 1 --mission " + mission + " --now 12 --min-area 0 --penalty 0 --passes 20 --urgency " +
                       std::to_string(urgency) + " -o " + route);
    EXPECT_EQ(r.code, 0) << r.err;
    return info(route)["route"];
  };
  auto score = [](const json& a, double urgency) {
    double s = 0;
    for (const auto& v : a["visits"]) s += v["value"].get<double>() * std::exp(-(v["arrival"].get<double>() - 12) / urgency);
    return s;
  };
  auto ids = [](const json& a) {
    std::vector<std::uint32_t> out;
    for (const auto& v : a["visits"]) out.push_back(v["super_viewpoint"].get<std::uint32_t>());
    return out;
  };
  const json quick = plan(0), urgent = plan(30);
  ASSERT_GT(quick["visits"].size(), 2u);
  auto a = ids(quick), b = ids(urgent);
  EXPECT_NE(a, b) << "the same order either way: the test misses the rule";
  std::sort(a.begin(), a.end());
  std::sort(b.begin(), b.end());
  EXPECT_EQ(a, b);
  EXPECT_NEAR(urgent["value"].get<double>(), quick["value"].get<double>(), 1e-6);
  EXPECT_LE(urgent["time"].get<double>(), urgent["deadline"].get<double>() - 12 + 1e-6);
  EXPECT_GT(score(urgent, 30), score(quick, 30) + 1e-9);
  const auto bad = run(toolPath("mmm-plan") + " lonely " + lib + " --robot 1 --mission " + mission + " --urgency nan -o " + (d / "x.mmm"));
  EXPECT_EQ(bad.code, 64) << bad.err;
  EXPECT_FALSE(std::filesystem::exists(d / "x.mmm"));
}

TEST(MmmPlan, MatrixModeAnswersAsJson) {
  test::TempDir d;
  const std::string meeting = d / "meeting.json", lonely = d / "lonely.json";
  // Two robots at 0 and 10 on a line, nodes at 2, 4, 8 (ids 10, 11, 12).
  auto line = [](const std::vector<double>& xs) {
    json rows = json::array();
    for (double a : xs) {
      json row = json::array();
      for (double b : xs) row.push_back(std::abs(a - b));
      rows.push_back(row);
    }
    return rows;
  };
  std::ofstream(meeting) << json{{"robots", {{{"id", 0}, {"speed", 1}}, {{"id", 1}, {"speed", 1}}}},
                                 {"nodes", {{{"id", 10}}, {{"id", 11}}, {{"id", 12}}}},
                                 {"lengths", line({0, 10, 2, 4, 8})}}.dump();
  auto r = run(toolPath("mmm-plan") + " matrix " + meeting + " --strategy shortest");
  ASSERT_EQ(r.code, 0) << r.err;
  const json a = json::parse(r.out);
  EXPECT_TRUE(a["exact"].get<bool>());
  // Meeting at 4 or 8 costs 4 + 6 = 10 (each robot walks to it, picking up what lies between).
  EXPECT_NEAR(a["cost"].get<double>(), 10, 1e-9);
  std::multiset<int> seen;
  for (const auto& route : a["routes"])
    for (const auto& v : route["visits"]) seen.insert(v.get<int>());
  seen.insert(a["meeting"].get<int>());
  EXPECT_EQ(seen, (std::multiset<int>{10, 11, 12}));
  // A lonely instance: robot at 0, meeting at 10, nodes at 2 (prize 1), 20 (prize 5), 5 (prize 2, penalty 2).
  std::ofstream(lonely) << json{{"problem", "lonely"},
                                {"nodes", {{{"id", 1}, {"prize", 1}}, {{"id", 2}, {"prize", 5}}, {{"id", 3}, {"prize", 2}, {"penalty", 2}}}},
                                {"lengths", line({0, 10, 2, 20, 5})},
                                {"budget", 12},
                                {"warm_start", {1}}}.dump();
  r = run(toolPath("mmm-plan") + " matrix " + lonely + " -o " + (d / "answer.json"));
  ASSERT_EQ(r.code, 0) << r.err;
  const json b = json::parse(test::slurp(d / "answer.json"));
  EXPECT_EQ(b["visits"], json::array({1}));  // node 2 is 30 s away and back: past the budget
  EXPECT_NEAR(b["time"].get<double>(), 10, 1e-9);
  // Bad instances: exit 65 naming the file.
  for (const std::string& bad : {std::string("{\"nodes\": [], \"lengths\": [[0]]}"), std::string("{\"robots\": [{\"id\": 0}], \"nodes\": [], \"lengths\": [[0, 1]]}"),
                                 std::string("{\"robots\": [{\"id\": 0}], \"nodes\": [], \"lengths\": [[0]], \"typo\": 1}"), std::string("not json"),
                                 std::string("{\"problem\": \"lonely\", \"nodes\": [], \"lengths\": [[0, 1], [1, 0]]}")}) {
    std::ofstream(d / "bad.json") << bad;
    r = run(toolPath("mmm-plan") + " matrix " + (d / "bad.json"));
    EXPECT_EQ(r.code, 65) << bad << ": " << r.err;
    EXPECT_NE(r.err.find("bad.json"), std::string::npos) << r.err;
  }
}

// A robot stopped by the ground truth on a leg of its route plans again from where it stood with that
// leg in --blocked: no segment of the new route runs along it (plan::runsAlong), while the same
// plan without --blocked takes it again (what made a robot stop there every step: the simulator's
// Simulator.AnMmmRobotBlockedOnItsRouteDoesNotTakeThatLegAgain). A bad legs file is a data error
// naming its line, and writes nothing.
TEST(MmmPlan, LonelyRoutesTakeNoBlockedLeg) {
  const auto& f = fixture();
  test::TempDir d;
  const std::string mission = d / "m.mmm", route = d / "r.mmm", lib = f.round + "/library.mmm", legs = d / "legs.txt";
  ASSERT_EQ(run(toolPath("mmm-plan") + " meeting " + f.host + " --robots " + f.robots + " -o " + mission).code, 0);
  const auto lonely = [&](const std::string& at, const std::string& more) {
    return run(toolPath("mmm-plan") + " lonely " + lib + " --robot 1 --mission " + mission + " --now 12 --passes 20 --position " + at + " " + more +
               " -o " + route);
  };
  auto text = [](const Vec3& p) {
    std::ostringstream o;
    o.precision(17);
    o << p.x() << "," << p.y() << "," << p.z();
    return o.str();
  };
  auto r = lonely("25,26.5,1", "");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto first = plan::loadRouteFile(route).polyline;
  ASSERT_GE(first.size(), 3u);
  auto along = [](const std::vector<Vec3>& line, const plan::BlockedLeg& leg) {
    for (std::size_t k = 0; k + 1 < line.size(); ++k)
      if (plan::runsAlong(line[k], line[k + 1], leg)) return true;
    return false;
  };
  std::size_t replanned = 0;
  // Each leg of the first route in turn: the robot stopped a third of the way along it.
  for (std::size_t k = 0; k + 1 < first.size(); ++k) {
    SCOPED_TRACE("leg " + std::to_string(k));
    const plan::BlockedLeg leg{first[k] + (first[k + 1] - first[k]) / 3, first[k + 1]};
    r = lonely(text(leg.at), "");
    ASSERT_EQ(r.code, 0) << r.err;
    if (!along(plan::loadRouteFile(route).polyline, leg)) continue;  // (the plan from there goes another way anyway)
    std::ofstream(legs) << "# where it stood, where it headed\n" << text(leg.at) << " " << text(leg.toward) << "\n";
    r = lonely(text(leg.at), "--blocked " + legs);
    if (r.code == 65) {
      EXPECT_NE(r.err.find("no path"), std::string::npos) << r.err;  // (the leg was the only way)
      continue;
    }
    ASSERT_EQ(r.code, 0) << r.err;
    const auto line = plan::loadRouteFile(route).polyline;
    EXPECT_FALSE(along(line, leg));
    EXPECT_EQ(line.front(), leg.at);
    ++replanned;
  }
  EXPECT_GT(replanned, 0u) << "no plan from a leg took it again (or found another way): nothing tested";
  // Bad legs files: data errors naming the line; nothing written.
  std::filesystem::remove(route);
  for (const std::string& bad : {std::string("1,2,3\n"), std::string("\n1,2,3 4,5\n"), std::string("nan,0,0 1,2,3\n"),
                                 std::string("1,2,3 1,2,3\n"), std::string("1,2,3 4,5,6 7,8,9\n"), std::string("1,2,x 4,5,6\n")}) {
    std::ofstream(legs) << bad;
    r = lonely("25,26.5,1", "--blocked " + legs);
    EXPECT_EQ(r.code, 65) << bad << ": " << r.err;
    EXPECT_NE(r.err.find("legs.txt: line "), std::string::npos) << r.err;
    EXPECT_FALSE(std::filesystem::exists(route));
  }
  {
    std::ofstream many(legs);
    for (int k = 0; k <= 10000; ++k) many << k << ",0,1 " << k << ",1,1\n";
  }
  r = lonely("25,26.5,1", "--blocked " + legs);
  EXPECT_EQ(r.code, 65) << r.err;
  EXPECT_NE(r.err.find("legs.txt: line 10001: more than 10000 legs"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(route));
  // An empty file (no leg yet) plans as without one.
  std::ofstream(legs) << "";
  ASSERT_EQ(lonely("25,26.5,1", "--blocked " + legs).code, 0);
  EXPECT_EQ(plan::loadRouteFile(route).polyline, first);
  std::filesystem::remove(route);
  r = lonely("25,26.5,1", "--blocked " + (d / "missing.txt"));
  EXPECT_EQ(r.code, 66) << r.err;
  EXPECT_FALSE(std::filesystem::exists(route));
}

TEST(MmmPlan, BadInputExitsWithItsCodeAndWritesNothing) {
  const auto& f = fixture();
  test::TempDir d;
  const std::string out = d / "o.mmm";
  auto code = [&](const std::string& args) { return run(toolPath("mmm-plan") + " " + args).code; };
  EXPECT_EQ(code("meeting " + f.host + " -o " + out), 64);  // --robots missing
  EXPECT_EQ(code("meeting " + f.host + " --robots " + f.robots + " --strategy best -o " + out), 64);
  EXPECT_EQ(code("meeting " + f.host + " --robots " + f.robots + " --makespan-weight -1 -o " + out), 64);
  EXPECT_EQ(code(""), 64);
  EXPECT_EQ(code("meeting missing.mmm --robots " + f.robots + " -o " + out), 66);
  for (const std::string& bad : {std::string("{\"robots\": []}"), std::string("{\"robots\": [{\"id\": 1}]}"),
                                 std::string("{\"robots\": [{\"id\": 1, \"position\": [1, 2]}]}"),
                                 std::string("{\"robots\": [{\"id\": 1, \"position\": [25, 26.5, 1], \"speed\": 0}]}"),
                                 std::string("{\"robots\": [{\"id\": 1, \"position\": [25, 26.5, 1]}, {\"id\": 1, \"position\": [25, 26.5, 1]}]}"),
                                 std::string("{\"robots\": [{\"id\": 1, \"position\": [99, 99, 1]}]}"), std::string("[{]")}) {
    std::ofstream(d / "robots.json") << bad;
    const auto r = run(toolPath("mmm-plan") + " meeting " + f.host + " --robots " + (d / "robots.json") + " -o " + out);
    EXPECT_EQ(r.code, 65) << bad << ": " << r.err;
  }
  // A library without super viewpoints.
  const std::string bare = d / "bare.mmm";
  ASSERT_EQ(run(toolPath("mmm-frontier") + " --library " + bare + " --region 0,0,0,50,50,3 " + f.round + "/polytopes.mmm -o " + bare).code, 0);
  auto r = run(toolPath("mmm-plan") + " meeting " + bare + " --robots " + f.robots + " -o " + out);
  EXPECT_EQ(r.code, 65);
  EXPECT_NE(r.err.find("no super viewpoints"), std::string::npos) << r.err;
  // A corrupted mission.
  const std::string mission = d / "m.mmm";
  ASSERT_EQ(run(toolPath("mmm-plan") + " meeting " + f.host + " --robots " + f.robots + " -o " + mission).code, 0);
  Bytes b = test::slurpBytes(mission);
  b[b.size() / 2] ^= 1;
  test::spit(d / "bad-mission.mmm", b);
  r = run(toolPath("mmm-plan") + " lonely " + f.host + " --robot 1 --mission " + (d / "bad-mission.mmm") + " -o " + out);
  EXPECT_EQ(r.code, 65) << r.err;
  r = run(toolPath("mmm-plan") + " lonely " + f.host + " --robot 7 --mission " + mission + " -o " + out);
  EXPECT_EQ(r.code, 65);
  EXPECT_NE(r.err.find("no route for robot 7"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(out));
}

}  // namespace
}  // namespace mmm
