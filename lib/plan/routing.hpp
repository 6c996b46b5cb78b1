#pragma once
// The planners of a meeting and of lonely exploration (paper IV-B to IV-D), on cost matrices. The
// pose graph (plan/pose_graph.hpp) makes the matrices from a library; `mmm-plan matrix` takes them
// from the user.
//
// Centralized (the host, in a meeting): robots start at their positions, every super viewpoint is
// visited by exactly one robot, and every robot ends at the rendezvous, one super viewpoint chosen
// by a strategy (Furthest, Nearest: by the sum of the robots' travel times to it; Shortest: the one
// whose routing is cheapest). The cost J is the sum of the robots' travel times, plus an optional
// weight times the longest (the makespan). Small instances are solved exactly (dynamic programming
// over subsets); larger ones by cheapest-arc construction and guided local search under a time budget.
//
// Decentralized (each robot between meetings): an orienteering problem with a hard deadline: from
// the robot's position to the meeting position by the meeting time, visiting the super viewpoints
// that bring the most value (frontier area; those on other robots' routes count less), warm-started
// from the previous route.
#include <cstdint>
#include <limits>
#include <vector>

namespace mmm::plan {

inline constexpr double kUnreachable = std::numeric_limits<double>::infinity();

// Terminals 0..robots-1 are the robots' start positions, robots..robots+nodes-1 the super viewpoints
// ("nodes", numbered 0..nodes-1 in routes). `length` is (robots + nodes)^2, row-major, in metres
// (kUnreachable when there is no path); robot k travels at speed[k] m/s.
struct MeetingInstance {
  std::size_t robots = 0, nodes = 0;
  std::vector<double> length;
  std::vector<double> speed;
  double makespan_weight = 0;  // J = sum of route times + weight x the longest

  std::size_t terminals() const { return robots + nodes; }
  double lengthBetween(std::size_t a, std::size_t b) const { return length[a * terminals() + b]; }
  // Travel time of robot k between terminals a and b.
  double time(std::size_t k, std::size_t a, std::size_t b) const { return lengthBetween(a, b) / speed[k]; }
};

enum class MeetingStrategy { furthest, nearest, shortest };

struct SolveOptions {
  double time_budget_ms = 50;   // for the local search (the exact solver ignores it)
  // When nonzero, each local search stops after this many passes over its moves instead of by the
  // clock (time_budget_ms is then ignored): the same input gives the same answer on any machine.
  std::size_t pass_limit = 0;
  std::size_t exact_limit = 12; // nodes to route (beside the meeting) up to which the solution is exact
  std::uint64_t seed = 1;       // for the local search's move order
};

struct MeetingPlan {
  std::uint32_t meeting = 0;                   // the rendezvous node
  std::vector<std::vector<std::uint32_t>> routes;  // per robot: nodes visited in order, the meeting excluded
  std::vector<double> route_time;              // per robot, seconds, start to meeting
  std::vector<std::uint32_t> unreachable;      // nodes no robot can reach and come back from: left out
  double total = 0, makespan = 0, cost = 0;    // cost = total + makespan_weight x makespan
  bool exact = false;                          // proven optimal (dynamic programming)
  std::size_t iterations = 0;                  // local search moves applied
};

// The rendezvous by Furthest or Nearest: the reachable node with the largest / smallest sum of the
// robots' travel times to it (ties: the lowest index). Throws Error (exit 65) when no node is reachable
// by every robot.
std::uint32_t chooseMeeting(const MeetingInstance& inst, MeetingStrategy strategy);

// The routes to a fixed rendezvous.
MeetingPlan planRoutes(const MeetingInstance& inst, std::uint32_t meeting, const SolveOptions& o = {});
// Strategy and routes together (Shortest: every candidate routed, the cheapest kept).
MeetingPlan planMeeting(const MeetingInstance& inst, MeetingStrategy strategy, const SolveOptions& o = {});
// The cost of given routes (for checks): sets route_time, total, makespan, cost.
void evaluate(const MeetingInstance& inst, MeetingPlan& plan);

// Terminal 0 is the robot, 1 the meeting position, 2..nodes+1 the super viewpoints (nodes 0..).
// `time` is (nodes + 2)^2 seconds, kUnreachable when there is no path.
struct LonelyInstance {
  std::size_t nodes = 0;
  std::vector<double> time;
  std::vector<double> value;  // per node: its prize (frontier area) less its penalty; <= 0 is never worth a detour
  double budget = 0;          // seconds until the meeting (its time minus now)
  // Seconds; above 0, the visits go in the order worth the most soonest: the largest sum of value x
  // exp(-arrival / urgency), arrival the seconds from now along the route (0: the quickest order).
  double urgency = 0;
  double at(std::size_t a, std::size_t b) const { return time[a * (nodes + 2) + b]; }
};

struct LonelyRoute {
  std::vector<std::uint32_t> visit;  // nodes in order, between the robot and the meeting
  double time = 0;                   // robot -> visits -> meeting, seconds
  double value = 0;                  // sum of the visited nodes' values
  double score = 0;                  // sum of value x exp(-arrival / urgency); urgency 0: the value
  bool late = false;                 // even the direct way misses the deadline (then visit is empty)
  bool exact = false;
  std::size_t iterations = 0;
};

// The route's time and value (kUnreachable time when a leg has no path).
void evaluate(const LonelyInstance& inst, LonelyRoute& route);
// Best route by the deadline. `warm`: the previous route (nodes that no longer exist, are worth
// nothing now or are unreachable are dropped; while it is too long, the node whose removal saves the
// most time per unit of value goes). With an urgency, the chosen visits are then ordered by it
// (or-opt and 2-opt moves that raise the score within the deadline). The result is the repaired warm
// start unless better (worth more, or as much and scoring higher by the urgency, or without one
// quicker: a tie keeps the robot's way), never late when the direct way is on time, and never visits
// a node without a path or worth nothing.
LonelyRoute planLonely(const LonelyInstance& inst, const std::vector<std::uint32_t>& warm = {}, const SolveOptions& o = {});

}  // namespace mmm::plan
