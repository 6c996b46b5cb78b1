// mmm-plan: the planners (paper IV-B to IV-D). `meeting`: the host's mission (rendezvous, its time,
// a route per robot) from a merged library; `lonely`: one robot's route to the rendezvous by its
// time; `matrix`: the same solvers on a cost matrix the user gives.
#include <chrono>
#include <cmath>
#include <iostream>
#include <nlohmann/json.hpp>

#include "core/error.hpp"
#include "core/file_io.hpp"
#include "core/parse.hpp"
#include "core/tool.hpp"
#include "formats/records.hpp"
#include "frontier/environment_library.hpp"
#include "plan/mission.hpp"
#include "plan/plan_library.hpp"
#include "plan/routing.hpp"

namespace {

std::string text(const std::string& path) {
  const mmm::Bytes b = mmm::readInput(path);
  return std::string(b.begin(), b.end());
}

mmm::plan::MeetingStrategy strategyOf(const std::string& s) {
  return s == "nearest" ? mmm::plan::MeetingStrategy::nearest
         : s == "shortest" ? mmm::plan::MeetingStrategy::shortest
                           : mmm::plan::MeetingStrategy::furthest;
}

}  // namespace

int main(int argc, char** argv) {
  mmm::Tool tool("mmm-plan", "Plan a meeting's mission, a robot's lonely route, or either on a given cost matrix (paper IV-B to IV-D).");
  auto& cli = tool.cli();
  cli.require_subcommand(1);
  cli.fallthrough();
  std::string library, robots_file, strategy = "furthest", output, mission_file, previous_file, instance_file, position_text, blocked_file;
  double budget_ms = -1, makespan_weight = 0, extra_time = 0, now = 0, penalty = 1.0, min_area = mmm::plan::kDefaultMinFrontierArea,
         discount = mmm::plan::kDefaultLonelyDiscount, urgency = mmm::plan::kDefaultLonelyUrgency;
  std::uint32_t robot = 0;
  std::size_t passes = 0;
  bool no_hold = false;
  auto* meeting = cli.add_subcommand("meeting", "The host's mission from a merged library: rendezvous, its time T_c, a route per robot");
  meeting->add_option("library", library, "The merged library, with super viewpoints (- for stdin)")->required();
  meeting->add_option("--robots", robots_file, "robots.json: ids, positions, speeds, last missions (formats/PLANNING.md)")->required();
  meeting->add_option("-o,--output", output, "Output mission file (- for stdout)")->required();
  auto* lonely = cli.add_subcommand("lonely", "One robot's route to the mission's rendezvous by its time, from its own library");
  lonely->add_option("library", library, "The robot's library, with super viewpoints (- for stdin)")->required();
  lonely->add_option("--robot", robot, "The robot's id (it must have a route in the mission)")->required();
  lonely->add_option("--mission", mission_file, "The mission file of the last meeting")->required();
  lonely->add_option("--previous", previous_file, "The robot's previous route file: the warm start, and the route held when a plan comes back late");
  lonely->add_option("--position", position_text, "The robot's position (default: the origin of its latest polytope in the library)")
      ->type_name("X,Y,Z");
  lonely->add_flag("--no-hold", no_hold, "The robot cannot drive on along --previous (it was blocked on it): a late plan stays late");
  lonely->add_option("--blocked", blocked_file,
                     "Legs the robot found blocked, one a line 'AX,AY,AZ BX,BY,BZ' (where it stood, where it headed): the route takes none of them (formats/PLANNING.md)");
  lonely->add_option("--penalty", penalty, "A super viewpoint on another robot's route is worth (1 - PENALTY) x its frontier area")
      ->capture_default_str();
  lonely->add_option("--discount", discount,
                     "A super viewpoint's value is discounted by exp(-T / DISCOUNT), T the robot's travel time to it, s (0: no discount)")
      ->capture_default_str();
  lonely->add_option("--urgency", urgency,
                     "The visits go in the order worth the most soonest, value x exp(-A / URGENCY), A the arrival time along the route, s (0: the quickest order)")
      ->capture_default_str();
  lonely->add_option("-o,--output", output, "Output route file (- for stdout)")->required();
  auto* matrix = cli.add_subcommand("matrix", "The same solvers on a cost matrix (instance.json, formats/PLANNING.md); the answer as JSON");
  matrix->add_option("instance", instance_file, "instance.json (- for stdin)")->required();
  matrix->add_option("-o,--output", output, "Where to write the answer (default: stdout)");
  for (auto* sub : {meeting, matrix}) {
    sub->add_option("--strategy", strategy, "Rendezvous: furthest, nearest or shortest (paper IV-C)")
        ->check(mmm::IsMember({"furthest", "nearest", "shortest"}))
        ->capture_default_str();
    sub->add_option("--makespan-weight", makespan_weight, "J = sum of route times + W x the longest (0: the paper's J)");
  }
  meeting->add_option("--extra-time", extra_time, "T_e: time added to the rendezvous time for exploring on the way, s")->capture_default_str();
  for (auto* sub : {meeting, lonely}) {
    sub->add_option("--now", now, "The current time T_cur, s")->capture_default_str();
    sub->add_option("--min-area", min_area,
                    "Super viewpoints with less frontier area (m^2) are planned only once no usable larger one is left (meeting: every robot reaches it; lonely: visited by the deadline)")
        ->capture_default_str();
  }
  for (auto* sub : {meeting, lonely, matrix}) {
    sub->add_option("--time-budget-ms", budget_ms, "Time for the local search (meeting 50, lonely 20; small instances are solved exactly)");
    sub->add_option("--passes", passes, "Stop the local search after N passes over its moves instead of by time: the same answer on any machine (mmm-sim's planning)")
        ->check(mmm::Range(std::size_t(1), std::size_t(1000000)));
  }
  return tool.run(
      argc, argv,
      [&] {
        for (auto [v, name] : {std::pair{makespan_weight, "--makespan-weight"}, {extra_time, "--extra-time"}, {now, "--now"}})
          if (!std::isfinite(v)) throw mmm::UsageError(std::string(name) + " must be finite");
        if (makespan_weight < 0 || makespan_weight > 1e6) throw mmm::UsageError("--makespan-weight must be in [0, 1e6]");
        if (extra_time < 0 || extra_time > 1e9) throw mmm::UsageError("--extra-time must be in [0, 1e9] s");
        if (std::abs(now) > 1e12) throw mmm::UsageError("--now must be within 1e12 s");
        if (budget_ms != -1 && !(budget_ms >= 0 && budget_ms <= 600000)) throw mmm::UsageError("--time-budget-ms must be in [0, 600000]");
        if (!std::isfinite(penalty) || penalty < 0 || penalty > 1e6) throw mmm::UsageError("--penalty must be in [0, 1e6]");
        if (!std::isfinite(min_area) || min_area < 0 || min_area > 1e6) throw mmm::UsageError("--min-area must be in [0, 1e6] m^2");
        if (!std::isfinite(discount) || discount < 0 || discount > 1e7) throw mmm::UsageError("--discount must be in [0, 1e7] s");
        if (!std::isfinite(urgency) || urgency < 0 || urgency > 1e7) throw mmm::UsageError("--urgency must be in [0, 1e7] s");
      },
      [&] {
        mmm::plan::SolveOptions solve;
        if (budget_ms >= 0) solve.time_budget_ms = budget_ms;
        else solve.time_budget_ms = lonely->parsed() ? 20 : 50;
        solve.pass_limit = passes;
        auto t0 = std::chrono::steady_clock::now();
        if (matrix->parsed()) {
          const std::string name = mmm::isStdio(instance_file) ? "<stdin>" : instance_file;
          tool.addInput(name);
          auto problem = mmm::plan::parseMatrixInstance(text(instance_file), name);
          nlohmann::json answer;
          if (problem.lonely) {
            const auto r = mmm::plan::planLonely(problem.lone, problem.warm, solve);
            nlohmann::json visits = nlohmann::json::array();
            for (auto v : r.visit) visits.push_back(problem.node_ids[v]);
            answer = {{"problem", "lonely"}, {"visits", visits}, {"time", r.time}, {"value", r.value}, {"score", r.score}, {"late", r.late}, {"exact", r.exact}};
            tool.setCount("visits", r.visit.size());
          } else {
            if (cli.get_subcommand("matrix")->count("--makespan-weight")) problem.meeting.makespan_weight = makespan_weight;
            mmm::plan::MeetingPlan p;
            try {
              p = mmm::plan::planMeeting(problem.meeting, strategyOf(strategy), solve);
            } catch (const mmm::DataError&) {
              throw;
            } catch (const mmm::Error& e) {
              throw mmm::DataError(name, e.what());
            }
            nlohmann::json routes = nlohmann::json::array(), unreachable = nlohmann::json::array();
            for (std::size_t k = 0; k < p.routes.size(); ++k) {
              nlohmann::json visits = nlohmann::json::array();
              for (auto v : p.routes[k]) visits.push_back(problem.node_ids[v]);
              routes.push_back({{"robot", problem.robot_ids[k]}, {"visits", visits}, {"time", p.route_time[k]}});
            }
            for (auto v : p.unreachable) unreachable.push_back(problem.node_ids[v]);
            answer = {{"problem", "meeting"}, {"strategy", strategy},   {"meeting", problem.node_ids[p.meeting]},
                      {"cost", p.cost},       {"total", p.total},       {"makespan", p.makespan},
                      {"exact", p.exact},     {"routes", routes},       {"unreachable", unreachable}};
            tool.setCount("unreachable", p.unreachable.size());
            tool.setCount("local_search_moves", p.iterations);
          }
          tool.setTiming("solve", mmm::msSince(t0));
          const std::string out = answer.dump(2) + "\n";
          if (output.empty() || mmm::isStdio(output)) std::cout << out;
          else mmm::writeOutput(output, mmm::Bytes(out.begin(), out.end()));
          return;
        }
        const std::string name = mmm::isStdio(library) ? "<stdin>" : library;
        mmm::formats::LibraryFile file = mmm::formats::loadLibraryFile(library);
        tool.addInput(name);
        const mmm::formats::SfiRecords sfi = file.sfi;
        const auto lib = mmm::frontier::EnvironmentLibrary::fromFile(std::move(file), name);
        tool.setTiming("library_load", mmm::msSince(t0));
        mmm::plan::PlanReport rep;
        if (meeting->parsed()) {
          const std::string robots_name = mmm::isStdio(robots_file) ? "<stdin>" : robots_file;
          const auto robots = mmm::plan::parseRobots(text(robots_file), robots_name);
          tool.addInput(robots_name);
          mmm::plan::MeetingRequest req;
          req.strategy = strategyOf(strategy);
          req.solve = solve;
          req.makespan_weight = makespan_weight;
          req.extra_time = extra_time;
          req.now = now;
          req.min_area = min_area;
          const auto m = mmm::plan::planMission(lib, sfi, robots, req, name, &rep);
          mmm::writeOutput(output, mmm::plan::writeMissionFile(m));
          tool.summary()["meeting"] = {{"super_viewpoint", m.meeting_id},
                                       {"position", {m.meeting_position.x(), m.meeting_position.y(), m.meeting_position.z()}},
                                       {"time", m.meeting_time}, {"cost", m.cost}, {"total", m.total}, {"makespan", m.makespan}};
          tool.setCount("robots", robots.size());
          std::size_t visits = 0;
          for (const auto& r : m.routes) visits += r.visits.size();
          tool.setCount("visits", visits);
        } else {
          if (!previous_file.empty()) tool.addInput(previous_file);
          const auto mission = mmm::plan::loadMissionFile(mission_file);
          tool.addInput(mission_file);
          std::optional<mmm::plan::RouteFile> previous;
          if (!previous_file.empty()) previous = mmm::plan::loadRouteFile(previous_file);
          mmm::plan::LonelyRequest req;
          req.robot = robot;
          req.now = now;
          req.penalty = penalty;
          req.min_area = min_area;
          req.discount = discount;
          req.urgency = urgency;
          req.hold = !no_hold;
          if (!blocked_file.empty()) {
            req.blocked = mmm::plan::parseBlockedLegs(text(blocked_file), mmm::isStdio(blocked_file) ? "<stdin>" : blocked_file);
            tool.addInput(blocked_file);
            tool.setCount("blocked_legs", req.blocked.size());
          }
          req.mission_name = mmm::isStdio(mission_file) ? "<stdin>" : mission_file;
          req.solve = solve;
          if (!position_text.empty()) {
            const auto v = mmm::parseNumbers(position_text, ',', 3, 3, "--position");
            req.position = mmm::Vec3(v[0], v[1], v[2]);
          }
          const auto r = mmm::plan::planLonelyRoute(lib, sfi, mission, req, previous ? &*previous : nullptr, name, &rep);
          mmm::writeOutput(output, mmm::plan::writeRouteFile(r));
          if (r.late)
            tool.warn("robot " + std::to_string(robot) + " cannot reach the meeting by its time (" + std::to_string(mission.meeting_time) +
                      " s): it goes straight there, arriving at " + std::to_string(now + r.time) + " s");
          tool.summary()["route"] = {{"time", r.time}, {"value", r.value}, {"late", r.late}, {"arrival", now + r.time}, {"deadline", r.deadline},
                                     {"held", rep.held}};
          tool.setCount("visits", r.visits.size());
        }
        tool.setTiming("pose_graph_and_matrix", rep.matrix_ms);
        tool.setTiming("solve", rep.solve_ms);
        tool.setCount("pose_graph_nodes", rep.pose_nodes);
        tool.setCount("pose_graph_edges", rep.pose_edges);
        tool.setCount("super_viewpoints", rep.super_viewpoints);
        tool.setCount("unreachable", rep.unreachable);
        tool.setCount("local_search_moves", rep.iterations);
        tool.summary()["exact"] = rep.exact;
      });
}
