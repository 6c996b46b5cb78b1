#pragma once
// Planning on a library (mmm-plan meeting, mmm-plan lonely): the pose graph's shortest paths between
// the robots and the super viewpoints become the cost matrix of plan/routing.hpp, and the answer
// becomes a mission (the host's) or a route (a robot's own), with polylines through known free space.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/geometry.hpp"
#include "formats/records.hpp"
#include "plan/mission.hpp"
#include "plan/pose_graph.hpp"
#include "plan/routing.hpp"

namespace mmm::frontier { class EnvironmentLibrary; }

namespace mmm::plan {

// A robot as robots.json describes it (formats/PLANNING.md).
struct RobotState {
  std::uint32_t id = 0;
  Vec3 position = Vec3::Zero();
  double speed = 1.0;  // m/s
  std::optional<Vec3> last_mission_position;  // (P_l, T_l) of the paper's T_c
  double last_mission_time = 0;
};

// Parses robots.json (text `json` read from `file`); DataError naming the file and the field.
std::vector<RobotState> parseRobots(const std::string& json, const std::string& file);

// Super viewpoints with less frontier area wait while a usable larger one remains (largeEnough).
inline constexpr double kDefaultMinFrontierArea = 0.5;  // m^2
// Lonely routes: a super viewpoint's value is discounted by exp(-T / this), T the robot's travel time
// to it (s); 0 = no discount (formats/PLANNING.md, "Lonely routes").
inline constexpr double kDefaultLonelyDiscount = 100;
// Lonely routes: the visits go in the order worth the most soonest, value x exp(-arrival / this),
// arrival the robot's time along the route to the visit (s); 0 = the quickest order
// (formats/PLANNING.md, "Lonely routes").
inline constexpr double kDefaultLonelyUrgency = 100;

struct MeetingRequest {
  MeetingStrategy strategy = MeetingStrategy::furthest;
  SolveOptions solve;
  double makespan_weight = 0;
  double extra_time = 0;  // T_e
  double now = 0;         // T_cur
  double looked_radius = 0.5;  // metres: see worthVisiting
  double min_area = kDefaultMinFrontierArea;  // m^2: see largeEnough
};

struct PlanReport {
  std::size_t pose_nodes = 0, pose_edges = 0, super_viewpoints = 0, unreachable = 0, iterations = 0;
  bool exact = false;
  bool held = false;  // lonely: the plan came back late and the route held was kept (LonelyRequest::hold)
  double matrix_ms = 0, solve_ms = 0;
};

// The super viewpoints worth planning: those farther than `radius` from every polytope origin of the
// library. A scan was made from each origin, and a scan from (nearly) the same place sees the same,
// so a frontier still live beside an origin cannot be cleared from there: going back would only
// repeat that scan (a robot would oscillate between such viewpoints forever). A super viewpoint whose
// seed was looked from is planned at its member viewpoint (sfi.viewpoints) not looked from whose
// cluster has the most frontier, worth the frontier of those members; with none, it is left out. (A
// seed looked from had otherwise hidden every frontier its members still saw: runs stalled that way.)
std::vector<formats::SuperViewpointRecord> worthVisiting(const frontier::EnvironmentLibrary& lib, const formats::SfiRecords& sfi,
                                                         double radius);

// The minimum-area rule, applied once the planner knows which super viewpoints it can use (reach):
// per entry of `svps`, whether to plan it. Those with less than `min_area` m^2 of frontier are left
// out while a usable one with more remains: slivers beside obstacles and in corners, half of a
// library's super viewpoints in the tail of an exploration, would otherwise each cost a trip (and a
// meeting's routes visit them all). Once no usable larger one is left, every one is planned again, so
// that nothing is left unexplored; an unreachable large one never hides the small ones.
std::vector<bool> largeEnough(const std::vector<formats::SuperViewpointRecord>& svps, const std::vector<bool>& usable, double min_area);

// The host's mission: the rendezvous by the strategy, a route per robot, T_c as in the paper
// (T_e + max(T_b + T_cur, max_k T_l^k + T_m(P_l^k, P_c)), T_b the longest route). Throws DataError
// (naming `name`) when the library has no super viewpoints worth visiting, a robot lies outside its polytopes, or
// no super viewpoint is reachable by every robot.
MissionFile planMission(const frontier::EnvironmentLibrary& lib, const formats::SfiRecords& sfi, const std::vector<RobotState>& robots,
                        const MeetingRequest& request, const std::string& name, PlanReport* report = nullptr);

struct LonelyRequest {
  std::uint32_t robot = 0;
  std::optional<Vec3> position;  // default: the origin of the robot's latest polytope in the library
  double now = 0;
  double penalty = 1.0;          // a super viewpoint on another robot's route is worth (1 - penalty) x its area
  double match_radius = 1.0;     // metres: a super viewpoint this close to one of the mission's is that one
  double looked_radius = 0.5;    // metres: see worthVisiting
  double min_area = kDefaultMinFrontierArea;  // m^2: see largeEnough
  double discount = kDefaultLonelyDiscount;   // s: see kDefaultLonelyDiscount
  double urgency = kDefaultLonelyUrgency;     // s: see kDefaultLonelyUrgency
  // Paths between super viewpoints are searched this far (metres); farther pairs go by way of the
  // robot or the meeting position (PoseGraph::lengths): real paths, upper bounds, far faster on big libraries.
  double search_radius = 30.0;
  std::string mission_name = "<mission>";  // for messages
  SolveOptions solve;
  // The caller's pose graph of this library, kept between plans (the simulator keeps one a robot):
  // updated, not rebuilt. None: built afresh. The route is the same either way.
  PoseGraphCache* graphs = nullptr;
  // Whether the robot can drive on along `previous` (false: it was blocked on it). When the plan comes
  // back late, the rest of `previous` from the robot's position is kept if it still makes the meeting
  // (formats/PLANNING.md, "A route held").
  bool hold = true;
  // The legs of its routes the robot found blocked so far (BlockedLeg): the pose graph neither joins
  // points nor polytopes along them. Kept for good: the obstacle that stopped the robot stays.
  std::vector<BlockedLeg> blocked;
};

// The legs a robot found blocked, as `mmm-plan lonely --blocked` reads them (formats/PLANNING.md,
// "Blocked legs"): one a line, `AX,AY,AZ BX,BY,BZ` (where the robot stood, the point it headed for),
// finite and distinct; blank lines and lines starting with '#' are skipped. Throws DataError naming
// `name` and the line. At most kMaxBlockedLegs legs (a robot is stopped a few times a run, if at all).
inline constexpr std::size_t kMaxBlockedLegs = 10000;
std::vector<BlockedLeg> parseBlockedLegs(const std::string& text, const std::string& name);

// How far (metres) a robot may stand from its route's polyline and still be on it, for a route held.
inline constexpr double kOnRouteTolerance = 0.25;

// A robot's own route to the mission's rendezvous by its time, visiting the super viewpoints of its
// library worth the most. `previous`: the last route, the warm start (its visits matched to the
// library's super viewpoints by position). Late (straight to the meeting) when the deadline cannot be
// met, unless the robot stands on `previous`, planned for the same meeting, and the rest of it still
// makes the meeting: then that rest (report->held). The pose graph joins the robot only to the
// polytopes that contain it, so its way on can be longer than the polyline it is driving, which runs
// through free space the library still holds (it only grows).
RouteFile planLonelyRoute(const frontier::EnvironmentLibrary& lib, const formats::SfiRecords& sfi, const MissionFile& mission,
                          const LonelyRequest& request, const RouteFile* previous, const std::string& name, PlanReport* report = nullptr);

// A problem given as a cost matrix (mmm-plan matrix; formats/PLANNING.md, instance.json).
struct MatrixProblem {
  bool lonely = false;
  MeetingInstance meeting;               // problem "meeting"
  LonelyInstance lone;                   // problem "lonely"
  std::vector<std::uint32_t> robot_ids;  // meeting: the robots' ids, in matrix order
  std::vector<std::uint32_t> node_ids;   // the nodes' ids, in matrix order
  std::vector<std::uint32_t> warm;       // lonely: the warm start, as node indices
};
MatrixProblem parseMatrixInstance(const std::string& json, const std::string& file);

}  // namespace mmm::plan
