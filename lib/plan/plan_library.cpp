#include "plan/plan_library.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>

#include "core/error.hpp"
#include "core/json_input.hpp"
#include "core/parse.hpp"
#include "frontier/environment_library.hpp"
#include "plan/pose_graph.hpp"

namespace mmm::plan {
namespace {

using json = nlohmann::json;
using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

std::string where(const Vec3& p) {
  char s[96];
  std::snprintf(s, sizeof s, "(%.3f, %.3f, %.3f)", p.x(), p.y(), p.z());
  return s;
}

Vec3 vec3(const json& j, const std::string& file, const std::string& field) {
  if (!j.is_array() || j.size() != 3) throw DataError(file, field + ": expected [x, y, z]");
  Vec3 v;
  for (int a = 0; a < 3; ++a) {
    if (!j[std::size_t(a)].is_number()) throw DataError(file, field + ": expected three numbers");
    v[a] = j[std::size_t(a)].get<double>();
    if (!std::isfinite(v[a]) || std::abs(v[a]) > 1e7) throw DataError(file, field + ": coordinates must be finite and within 1e7 m");
  }
  return v;
}

// The polyline of a route through terminals `stops` (indices into `paths`), joints once.
std::vector<Vec3> polylineOf(const PosePaths& paths, const std::vector<std::size_t>& stops) {
  std::vector<Vec3> out;
  for (std::size_t i = 0; i + 1 < stops.size(); ++i) {
    const auto line = paths.polyline(stops[i], stops[i + 1]);
    for (std::size_t p = out.empty() ? 0 : 1; p < line.size(); ++p) out.push_back(line[p]);
  }
  return out;
}

// A robot must stand in the library's known free space: the pose graph has nothing else to start from.
void requireInside(const PoseGraph& graph, const Vec3& p, std::uint32_t robot, const std::string& name) {
  if (graph.containing(p).empty())
    throw DataError(name, "robot " + std::to_string(robot) + " at " + where(p) + " lies in no polytope of the library: outside its known free space");
}

// The rest of the route `held` from `position`, or nothing when the robot does not stand on it. The
// robot has driven it since held.now at `speed`: of the points of the polyline within
// kOnRouteTolerance of the position, the one whose distance along the route is nearest what it drove
// is where it stands (a way out to a dead end and back passes the same place twice). A position off
// the polyline must see that point through the library's free space.
std::optional<RouteFile> restOfRoute(const frontier::EnvironmentLibrary& lib, const RouteFile& held, const Vec3& position, double now,
                                     double speed) {
  const auto& pl = held.polyline;
  if (pl.empty() || !(speed > 0)) return std::nullopt;
  const double driven = std::max(0.0, now - held.now) * speed;
  std::vector<double> along(pl.size(), 0.0);  // per point of the polyline: its distance along the route
  for (std::size_t k = 1; k < pl.size(); ++k) along[k] = along[k - 1] + (pl[k] - pl[k - 1]).norm();
  std::size_t seg = pl.size();  // the robot stands on the segment pl[seg] -> pl[seg + 1], at `at`
  Vec3 at = pl[0];
  double at_along = 0, best = std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < pl.size(); ++k) {
    const Vec3 d = k + 1 < pl.size() ? Vec3(pl[k + 1] - pl[k]) : Vec3::Zero();
    const double len2 = d.squaredNorm();
    const double u = len2 > 0 ? std::clamp((position - pl[k]).dot(d) / len2, 0.0, 1.0) : 0.0;
    const Vec3 q = pl[k] + u * d;
    if ((q - position).norm() > kOnRouteTolerance) continue;
    const double s = along[k] + u * std::sqrt(len2), gap = std::abs(s - driven);
    if (gap < best) best = gap, seg = k, at = q, at_along = s;
  }
  if (seg == pl.size()) return std::nullopt;
  const double step = (at - position).norm();
  for (double s = 0.05; s < step; s += 0.05)
    if (!lib.contains(position + (at - position) * (s / step))) return std::nullopt;
  RouteFile out = held;
  out.late = false;
  out.now = now;
  out.position = position;
  out.polyline = {position};
  if (step > 0) out.polyline.push_back(at);
  for (std::size_t k = seg + 1; k < pl.size(); ++k)
    if (pl[k] != out.polyline.back()) out.polyline.push_back(pl[k]);
  out.time = (step + along.back() - at_along) / speed;
  // The visits not yet reached: each lies on a point of the polyline, in order.
  out.visits.clear();
  out.value = 0;
  std::size_t k = 0;
  for (const auto& v : held.visits) {
    while (k < pl.size() && (pl[k] - v.position).norm() > 1e-9) ++k;
    if (k == pl.size()) break;  // not on the polyline (not a route mmm planned): the rest is driven without it
    if (k > seg) {
      out.visits.push_back(v);
      out.visits.back().arrival = now + (step + along[k] - at_along) / speed;
      out.value += v.value;
    }
  }
  return out;
}

// Shortest paths between `points` through the pose graph, with what the report counts.
std::vector<double> poseLengths(const PoseGraph& graph, const std::vector<Vec3>& points, PosePaths& paths,
                                PlanReport& rep, std::size_t super_viewpoints, Clock::time_point t0, std::size_t hubs = SIZE_MAX,
                                double radius = PoseGraph::kNoRadius) {
  auto len = graph.lengths(points, &paths, hubs, radius);
  rep.matrix_ms = msSince(t0);
  rep.pose_nodes = graph.polytopes();
  rep.pose_edges = graph.edges();
  rep.super_viewpoints = super_viewpoints;
  return len;
}

std::vector<RobotState> robotsFrom(const json& j, const std::string& file) {
  const json& list = j.is_object() && j.contains("robots") ? j["robots"] : j;
  if (!list.is_array() || list.empty()) throw DataError(file, "expected {\"robots\": [...]} with at least one robot");
  std::vector<RobotState> out;
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string at = "robots[" + std::to_string(i) + "]";
    const json& r = list[i];
    if (!r.is_object()) throw DataError(file, at + ": expected an object");
    for (const auto& [key, value] : r.items())
      if (key != "id" && key != "position" && key != "speed" && key != "last_mission")
        throw DataError(file, at + ": unknown field \"" + key + "\" (id, position, speed, last_mission)");
    RobotState s;
    if (!r.contains("id") || !r["id"].is_number_unsigned() || r["id"].get<std::uint64_t>() > 0xFFFFFFFEu)
      throw DataError(file, at + ".id: expected an unsigned 32-bit robot id");
    s.id = r["id"].get<std::uint32_t>();
    if (!r.contains("position")) throw DataError(file, at + ".position: missing");
    s.position = vec3(r["position"], file, at + ".position");
    if (r.contains("speed")) {
      if (!r["speed"].is_number() || !(r["speed"].get<double>() > 0) || r["speed"].get<double>() > 1e3)
        throw DataError(file, at + ".speed: expected a number in (0, 1000] m/s");
      s.speed = r["speed"].get<double>();
    }
    if (r.contains("last_mission")) {
      const json& m = r["last_mission"];
      if (!m.is_object() || !m.contains("position") || !m.contains("time") || !m["time"].is_number() ||
          !std::isfinite(m["time"].get<double>()))
        throw DataError(file, at + ".last_mission: expected {\"position\": [x, y, z], \"time\": seconds}");
      s.last_mission_position = vec3(m["position"], file, at + ".last_mission.position");
      s.last_mission_time = m["time"].get<double>();
    }
    for (const auto& o : out)
      if (o.id == s.id) throw DataError(file, at + ".id: robot " + std::to_string(s.id) + " is listed twice");
    out.push_back(s);
  }
  std::sort(out.begin(), out.end(), [](const RobotState& a, const RobotState& b) { return a.id < b.id; });
  return out;
}

MatrixProblem matrixProblemFrom(const json& j, const std::string& file) {
  if (!j.is_object()) throw DataError(file, "expected a JSON object");
  static const std::vector<std::string> known = {"problem", "robots", "nodes", "lengths", "makespan_weight", "speed", "budget", "warm_start", "urgency"};
  for (const auto& [key, value] : j.items())
    if (std::find(known.begin(), known.end(), key) == known.end()) throw DataError(file, "unknown field \"" + key + "\"");
  MatrixProblem p;
  const std::string problem = j.value("problem", std::string("meeting"));
  if (problem != "meeting" && problem != "lonely") throw DataError(file, "problem: expected \"meeting\" or \"lonely\"");
  p.lonely = problem == "lonely";
  auto number = [&](const json& v, const std::string& field, double lo, double hi) {
    if (!v.is_number() || !std::isfinite(v.get<double>()) || v.get<double>() < lo || v.get<double>() > hi)
      throw DataError(file, field + ": expected a number in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return v.get<double>();
  };
  auto id = [&](const json& v, const std::string& field) {
    if (!v.is_number_unsigned() || v.get<std::uint64_t>() > 0xFFFFFFFEu) throw DataError(file, field + ": expected an unsigned 32-bit id");
    return v.get<std::uint32_t>();
  };
  if (!j.contains("nodes") || !j["nodes"].is_array()) throw DataError(file, "nodes: expected an array");
  const std::size_t nodes = j["nodes"].size();
  if (nodes > 100000) throw DataError(file, "nodes: more than 100,000");
  std::vector<double> value;
  for (std::size_t i = 0; i < nodes; ++i) {
    const json& n = j["nodes"][i];
    const std::string at = "nodes[" + std::to_string(i) + "]";
    if (!n.is_object() || !n.contains("id")) throw DataError(file, at + ": expected {\"id\": ...}");
    p.node_ids.push_back(id(n["id"], at + ".id"));
    const double prize = n.contains("prize") ? number(n["prize"], at + ".prize", -1e12, 1e12) : 1.0;
    const double penalty = n.contains("penalty") ? number(n["penalty"], at + ".penalty", -1e12, 1e12) : 0.0;
    value.push_back(prize - penalty);
  }
  std::size_t robots = 1;
  if (!p.lonely) {
    if (!j.contains("robots") || !j["robots"].is_array() || j["robots"].empty()) throw DataError(file, "robots: expected a non-empty array");
    robots = j["robots"].size();
    if (robots > 10000) throw DataError(file, "robots: more than 10,000");
    for (std::size_t k = 0; k < robots; ++k) {
      const json& r = j["robots"][k];
      const std::string at = "robots[" + std::to_string(k) + "]";
      if (!r.is_object() || !r.contains("id")) throw DataError(file, at + ": expected {\"id\": ..., \"speed\": ...}");
      p.robot_ids.push_back(id(r["id"], at + ".id"));
      p.meeting.speed.push_back(r.contains("speed") ? number(r["speed"], at + ".speed", 1e-6, 1e3) : 1.0);
    }
  }
  const std::size_t T = p.lonely ? nodes + 2 : robots + nodes;
  if (!j.contains("lengths") || !j["lengths"].is_array() || j["lengths"].size() != T)
    throw DataError(file, "lengths: expected " + std::to_string(T) + " rows (" + (p.lonely ? "robot, meeting, then the nodes" : "robots, then the nodes") + ")");
  std::vector<double> len(T * T);
  for (std::size_t a = 0; a < T; ++a) {
    const json& row = j["lengths"][a];
    if (!row.is_array() || row.size() != T) throw DataError(file, "lengths[" + std::to_string(a) + "]: expected " + std::to_string(T) + " entries");
    for (std::size_t b = 0; b < T; ++b)
      len[a * T + b] = row[b].is_null() ? kUnreachable : number(row[b], "lengths[" + std::to_string(a) + "][" + std::to_string(b) + "]", 0, 1e12);
  }
  if (p.lonely) {
    const double speed = j.contains("speed") ? number(j["speed"], "speed", 1e-6, 1e3) : 1.0;
    if (!j.contains("budget")) throw DataError(file, "budget: missing (seconds until the meeting)");
    p.lone.nodes = nodes;
    p.lone.budget = number(j["budget"], "budget", -1e12, 1e12);
    p.lone.urgency = j.contains("urgency") ? number(j["urgency"], "urgency", 0, 1e7) : 0.0;
    p.lone.value = value;
    p.lone.time.resize(T * T);
    for (std::size_t i = 0; i < T * T; ++i) p.lone.time[i] = len[i] / speed;
    if (j.contains("warm_start")) {
      if (!j["warm_start"].is_array()) throw DataError(file, "warm_start: expected an array of node ids");
      for (const auto& w : j["warm_start"]) {
        const auto wid = id(w, "warm_start");
        const auto it = std::find(p.node_ids.begin(), p.node_ids.end(), wid);
        if (it != p.node_ids.end()) p.warm.push_back(std::uint32_t(it - p.node_ids.begin()));  // unknown ids: dropped
      }
    }
  } else {
    p.meeting.robots = robots;
    p.meeting.nodes = nodes;
    p.meeting.length = std::move(len);
    p.meeting.makespan_weight = j.contains("makespan_weight") ? number(j["makespan_weight"], "makespan_weight", 0, 1e6) : 0.0;
  }
  return p;
}

}  // namespace

std::vector<RobotState> parseRobots(const std::string& text, const std::string& file) {
  const json j = parseJson(text, file);
  return interpretJson(file, [&] { return robotsFrom(j, file); });
}

MatrixProblem parseMatrixInstance(const std::string& text, const std::string& file) {
  const json j = parseJson(text, file);
  return interpretJson(file, [&] { return matrixProblemFrom(j, file); });
}

std::vector<formats::SuperViewpointRecord> worthVisiting(const frontier::EnvironmentLibrary& lib, const formats::SfiRecords& sfi,
                                                         double radius) {
  std::vector<formats::SuperViewpointRecord> out;
  // Member viewpoints by super viewpoint (then cluster order), sorted on the first seed looked from.
  std::vector<const formats::ViewpointRecord*> members;
  for (const auto& s : sfi.super_viewpoints) {
    if (!lib.originWithin(s.position, radius)) {
      out.push_back(s);
      continue;
    }
    if (members.empty() && !sfi.viewpoints.empty()) {
      for (const auto& v : sfi.viewpoints) members.push_back(&v);
      std::stable_sort(members.begin(), members.end(), [](const auto* a, const auto* b) { return a->super_viewpoint < b->super_viewpoint; });
    }
    // The members not looked from stand in: the one whose cluster has the most frontier, worth the
    // frontier of them all.
    const formats::ViewpointRecord* best = nullptr;
    double best_area = -1, area = 0;
    const auto from = std::lower_bound(members.begin(), members.end(), s.id, [](const auto* v, std::uint32_t id) { return v->super_viewpoint < id; });
    for (auto m = from; m != members.end() && (*m)->super_viewpoint == s.id; ++m) {
      const auto& v = **m;
      if (lib.originWithin(v.position, radius)) continue;
      const std::size_t c = formats::clusterIndex(sfi.clusters, v.cluster);
      const double a = c < sfi.clusters.size() ? double(sfi.clusters[c].area) : 0.0;
      area += a;
      if (a > best_area) best_area = a, best = &v;
    }
    if (!best) continue;
    auto stand_in = s;
    stand_in.position = best->position;
    stand_in.direction = best->direction;
    stand_in.area = float(area);
    out.push_back(stand_in);
  }
  return out;
}

std::vector<bool> largeEnough(const std::vector<formats::SuperViewpointRecord>& svps, const std::vector<bool>& usable, double min_area) {
  bool any = false;
  for (std::size_t i = 0; i < svps.size(); ++i) any = any || (usable[i] && double(svps[i].area) >= min_area);
  std::vector<bool> out(svps.size(), true);
  if (any)
    for (std::size_t i = 0; i < svps.size(); ++i) out[i] = double(svps[i].area) >= min_area;
  return out;
}

MissionFile planMission(const frontier::EnvironmentLibrary& lib, const formats::SfiRecords& sfi, const std::vector<RobotState>& robots,
                        const MeetingRequest& request, const std::string& name, PlanReport* report) {
  PlanReport rep;
  if (robots.empty()) throw UsageError("a meeting needs at least one robot");
  const auto all = worthVisiting(lib, sfi, request.looked_radius);
  if (all.empty())
    throw DataError(name, sfi.super_viewpoints.empty()
                              ? "the library has no super viewpoints (run mmm-cluster and mmm-viewpoint; none left means exploration is done)"
                              : "every super viewpoint of the library, and every member viewpoint of each, lies where a scan was made already: nothing left to look at");
  auto t0 = Clock::now();
  const PoseGraph graph(lib);
  std::vector<Vec3> points;
  for (const auto& r : robots) points.push_back(r.position);
  for (const auto& s : all) points.push_back(s.position);
  std::vector<std::size_t> last_index(robots.size(), 0);
  for (std::size_t k = 0; k < robots.size(); ++k)
    if (robots[k].last_mission_position) last_index[k] = points.size(), points.push_back(*robots[k].last_mission_position);
  PosePaths paths;
  const auto len = poseLengths(graph, points, paths, rep, all.size(), t0);
  for (const auto& r : robots) requireInside(graph, r.position, r.id, name);
  const std::size_t R = robots.size(), n = points.size();
  // The minimum-area rule among the super viewpoints every robot can reach (a rendezvous must be).
  std::vector<bool> usable(all.size(), true);
  for (std::size_t v = 0; v < all.size(); ++v)
    for (std::size_t k = 0; k < R; ++k) usable[v] = usable[v] && len[k * n + R + v] != kUnreachable;
  const auto large = largeEnough(all, usable, request.min_area);
  std::vector<formats::SuperViewpointRecord> svps;
  std::vector<std::size_t> point_of;  // per terminal of the instance: its point (robots, then the kept super viewpoints)
  for (std::size_t k = 0; k < R; ++k) point_of.push_back(k);
  for (std::size_t v = 0; v < all.size(); ++v)
    if (large[v]) svps.push_back(all[v]), point_of.push_back(R + v);

  MeetingInstance inst;
  inst.robots = R;
  inst.nodes = svps.size();
  inst.makespan_weight = request.makespan_weight;
  const std::size_t T = inst.terminals();
  inst.length.resize(T * T);
  for (std::size_t a = 0; a < T; ++a)
    for (std::size_t b = 0; b < T; ++b) inst.length[a * T + b] = len[point_of[a] * n + point_of[b]];
  for (const auto& r : robots) inst.speed.push_back(r.speed);
  t0 = Clock::now();
  MeetingPlan plan;
  try {
    plan = planMeeting(inst, request.strategy, request.solve);
  } catch (const DataError&) {
    throw;
  } catch (const Error& e) {
    throw DataError(name, e.what());
  }
  rep.solve_ms = msSince(t0);
  rep.unreachable = plan.unreachable.size();
  rep.iterations = plan.iterations;
  rep.exact = plan.exact;

  MissionFile m;
  m.now = request.now;
  m.extra_time = request.extra_time;
  m.meeting_id = svps[plan.meeting].id;
  m.meeting_position = svps[plan.meeting].position;
  m.strategy = std::uint8_t(request.strategy);
  m.makespan_weight = float(request.makespan_weight);
  m.total = plan.total;
  m.makespan = plan.makespan;
  m.cost = plan.cost;
  const std::size_t meet = point_of[R + plan.meeting];
  // T_c: everyone can finish the longest route, and everyone can come from its last rendezvous.
  double latest = plan.makespan + request.now;
  for (std::size_t k = 0; k < robots.size(); ++k) {
    if (!robots[k].last_mission_position) continue;
    double d = len[last_index[k] * n + meet];
    if (d == kUnreachable) d = (*robots[k].last_mission_position - m.meeting_position).norm();  // no path known: straight line
    latest = std::max(latest, robots[k].last_mission_time + d / robots[k].speed);
  }
  m.meeting_time = request.extra_time + latest;
  for (std::size_t k = 0; k < robots.size(); ++k) {
    MissionRoute r;
    r.robot = robots[k].id;
    r.speed = robots[k].speed;
    r.time = plan.route_time[k];
    std::vector<std::size_t> stops = {k};
    double t = request.now;
    std::size_t at = k;
    for (auto v : plan.routes[k]) {
      const std::size_t term = R + v;
      t += inst.time(k, at, term);
      r.visits.push_back({svps[v].id, svps[v].position, t, 0.0});
      stops.push_back(point_of[term]);
      at = term;
    }
    stops.push_back(meet);
    r.polyline = polylineOf(paths, stops);
    m.routes.push_back(std::move(r));
  }
  if (report) *report = rep;
  return m;
}

std::vector<BlockedLeg> parseBlockedLegs(const std::string& text, const std::string& name) {
  std::vector<BlockedLeg> legs;
  forEachDataLine(text, name, [&](const std::string& line, const std::string& at) {
    const auto a_end = line.find_first_of(" \t");
    const auto b_begin = a_end == std::string::npos ? a_end : line.find_first_not_of(" \t", a_end);
    if (b_begin == std::string::npos || line.find_first_of(" \t", b_begin) != std::string::npos)
      throw DataError(at, "expected two points 'AX,AY,AZ BX,BY,BZ' (where the robot stood, where it headed), got '" + line + "'");
    const auto p = parseNumbers(line.substr(0, a_end), ',', 3, 3, "the point it stood at");
    const auto q = parseNumbers(line.substr(b_begin), ',', 3, 3, "the point it headed for");
    const BlockedLeg leg{Vec3(p[0], p[1], p[2]), Vec3(q[0], q[1], q[2])};
    if (leg.at == leg.toward) throw DataError(at, "the leg's two points are the same");
    if (legs.size() == kMaxBlockedLegs)
      throw DataError(at, "more than " + std::to_string(kMaxBlockedLegs) + " legs (each plan tests every pose graph edge against every leg)");
    legs.push_back(leg);
  });
  return legs;
}

RouteFile planLonelyRoute(const frontier::EnvironmentLibrary& lib, const formats::SfiRecords& sfi, const MissionFile& mission,
                          const LonelyRequest& request, const RouteFile* previous, const std::string& name, PlanReport* report) {
  PlanReport rep;
  const auto own = std::find_if(mission.routes.begin(), mission.routes.end(), [&](const MissionRoute& r) { return r.robot == request.robot; });
  if (own == mission.routes.end())
    throw DataError(request.mission_name, "the mission has no route for robot " + std::to_string(request.robot));
  Vec3 position;
  if (request.position) {
    position = *request.position;
  } else {
    // The origin of the robot's latest polytope.
    bool found = false;
    std::uint32_t latest = 0;
    for (std::size_t i = 0; i < lib.size(); ++i) {
      const auto& rec = lib.record(i);
      if (rec.robot == request.robot && (!found || rec.sequence >= latest)) latest = rec.sequence, position = rec.origin, found = true;
    }
    if (!found) throw DataError(name, "robot " + std::to_string(request.robot) + " has no polytope in the library: give its position");
  }
  auto t0 = Clock::now();
  std::optional<PoseGraph> own_graph;
  const PoseGraph& graph = request.graphs ? request.graphs->update(lib, request.blocked) : own_graph.emplace(lib, nullptr, request.blocked);
  requireInside(graph, position, request.robot, name);
  const auto svps = worthVisiting(lib, sfi, request.looked_radius);
  std::vector<Vec3> points = {position, mission.meeting_position};
  for (const auto& s : svps) points.push_back(s.position);
  PosePaths paths;
  // The robot and the meeting are the hubs: their paths to everything are exact.
  const auto len = poseLengths(graph, points, paths, rep, svps.size(), t0, 2, request.search_radius);
  if (len[1] == kUnreachable)
    throw DataError(name, "no path through the library's free space from robot " + std::to_string(request.robot) + " at " + where(position) +
                              " to the meeting position " + where(mission.meeting_position));

  LonelyInstance inst;
  inst.nodes = svps.size();
  inst.budget = mission.meeting_time - request.now;
  inst.time.resize(points.size() * points.size());
  for (std::size_t i = 0; i < inst.time.size(); ++i) inst.time[i] = len[i] / own->speed;
  // Values: the frontier area, less the penalty on super viewpoints another robot was sent to.
  auto near = [&](const Vec3& p, bool others) {
    for (const auto& r : mission.routes) {
      if ((r.robot == request.robot) == others) continue;
      for (const auto& v : r.visits)
        if ((v.position - p).norm() <= request.match_radius) return true;
    }
    return false;
  };
  for (const auto& s : svps) {
    const bool theirs = near(s.position, true) && !near(s.position, false);
    inst.value.push_back(double(s.area) * (theirs ? 1.0 - request.penalty : 1.0));
  }
  // The minimum-area rule among the super viewpoints worth a detour that the robot can visit and
  // still make the deadline: the others are worth nothing (never visited).
  std::vector<bool> usable(svps.size());
  for (std::size_t v = 0; v < svps.size(); ++v)
    usable[v] = inst.value[v] > 0 && inst.at(0, v + 2) + inst.at(v + 2, 1) <= inst.budget;
  const auto large = largeEnough(svps, usable, request.min_area);
  for (std::size_t v = 0; v < svps.size(); ++v)
    if (!large[v]) inst.value[v] = 0;
  // What is near is worth more than what is far: a robot sweeps the frontiers around it before it
  // crosses the map, instead of leaving slivers behind that later each cost a trip back.
  if (request.discount > 0)
    for (std::size_t v = 0; v < svps.size(); ++v) inst.value[v] *= std::exp(-inst.at(0, v + 2) / request.discount);
  inst.urgency = request.urgency;
  std::vector<std::uint32_t> warm;
  if (previous)
    for (const auto& v : previous->visits) {
      double best = request.match_radius;
      std::uint32_t pick = std::uint32_t(svps.size());
      for (std::uint32_t i = 0; i < svps.size(); ++i) {
        const double d = (svps[i].position - v.position).norm();
        if (d <= best) best = d, pick = i;
      }
      if (pick < svps.size()) warm.push_back(pick);
    }
  t0 = Clock::now();
  const LonelyRoute route = planLonely(inst, warm, request.solve);
  rep.solve_ms = msSince(t0);
  rep.iterations = route.iterations;
  rep.exact = route.exact;

  RouteFile out;
  out.robot = request.robot;
  out.late = route.late;
  out.now = request.now;
  out.deadline = mission.meeting_time;
  out.position = position;
  out.meeting = mission.meeting_position;
  out.time = route.time;
  out.value = route.value;
  std::vector<std::size_t> stops = {0};
  double t = request.now;
  std::size_t at = 0;
  for (auto v : route.visit) {
    t += inst.at(at, v + 2);
    out.visits.push_back({svps[v].id, svps[v].position, t, inst.value[v]});
    stops.push_back(v + 2);
    at = v + 2;
  }
  stops.push_back(1);
  out.polyline = polylineOf(paths, stops);
  if (out.late && previous && request.hold && previous->robot == request.robot && previous->deadline == mission.meeting_time &&
      previous->meeting == mission.meeting_position) {
    auto rest = restOfRoute(lib, *previous, position, request.now, own->speed);
    if (rest && request.now + rest->time <= mission.meeting_time) {
      out = std::move(*rest);
      rep.held = true;
    }
  }
  if (report) *report = rep;
  return out;
}

}  // namespace mmm::plan
