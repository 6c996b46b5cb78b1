// mmm-sim: robots exploring a world by the Meeting-Merging-Mission protocol (paper IV-A), each with
// only its own library, talking only within range and sight. Writes run.json (the metrics of
// DESIGN.md section 5) and, with --record, what each robot held at each meeting.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <unistd.h>

#include "core/huge_page_malloc.hpp"
#include "core/error.hpp"
#include "core/file_io.hpp"
#include "core/parse.hpp"
#include "core/tool.hpp"
#include "map/map_io.hpp"
#include "sim/simulator.hpp"
#include "world/world.hpp"


int main(int argc, char** argv) {
  mmm::useHugePageMalloc(argv);  // its libraries grow: see core/huge_page_malloc.hpp
  mmm::Tool tool("mmm-sim", "Simulate robots exploring a world by the Meeting-Merging-Mission protocol (paper IV-A).", false);
  auto& cli = tool.cli();
  mmm::sim::SimOptions o;
  std::string world, start, json_path, strategy = "furthest";
  std::vector<std::string> failures, delays;
  std::uint64_t world_seed = 0;
  double resolution = 0.1;
  std::size_t stop_after = 0;
  cli.add_option("--world", world, "A map file (.bt, .ot, .pcd, .ply) or a generated world: small, medium or large (mmm-world's presets)")
      ->required();
  cli.add_option("--world-seed", world_seed, "Seed of a generated world (default: --seed)");
  cli.add_option("--resolution", resolution, "Voxel size for point-cloud worlds, metres")->capture_default_str();
  cli.add_option("--robots", o.robots, "Number of robots")->capture_default_str();
  cli.add_option("--start", start, "Where the robots start, together (default: a generated world's start; else a clear point near the map's centre)")
      ->type_name("X,Y,Z");
  cli.add_option("--sensor-range", o.star.range, "Sensor range R (mmm-star --range), metres")->capture_default_str();
  cli.add_option("--comm-range", o.comm_range, "Communication range, metres (and line of sight)")->capture_default_str();
  cli.add_option("--speed", o.speed, "Robot speed, m/s")->capture_default_str();
  cli.add_option("--method", o.method, "Exploration method: mmm (ours), burgard, rooker or global (README, \"The baselines\")")
      ->check(mmm::IsMember({"mmm", "burgard", "rooker", "global"}))
      ->capture_default_str();
  cli.add_option("--seed", o.seed, "Random seed (packet loss; a generated world's layout)")->capture_default_str();
  cli.add_option("--time-limit", o.time_limit, "Simulated seconds after which the run stops unfinished")->capture_default_str();
  cli.add_option("--packet-loss", o.packet_loss, "Probability that one transmission is lost (it is sent again), [0, 0.9]")->capture_default_str();
  cli.add_option("--fail-robot", failures, "Robot K stops for good at time T (repeatable)")->type_name("K@T");
  cli.add_option("--delay-robot", delays, "Robot K stands still for D seconds from time T, radio on (repeatable): late to its meeting")
      ->type_name("K@T+D");
  cli.add_option("--duplicate", o.duplicate, "Probability that a packet that got through arrives a second time, [0, 0.9]")
      ->capture_default_str();
  cli.add_option("--reorder", o.reorder, "Probability that a copy of a packet is overtaken and arrives at its receiver's next exchange, [0, 0.9]")
      ->capture_default_str();
  cli.add_option("--json", json_path, "Write run.json (metrics, meetings, trajectories) to PATH (- for stdout)");
  cli.add_option("--record", o.record_dir, "Keep each robot's library and the mission at each meeting, the robots.json the host used, every lonely route, and events.txt");
  cli.add_option("--dt", o.dt, "Time step, s")->capture_default_str();
  cli.add_option("--sense-every", o.sense_every, "Metres travelled between scans")->capture_default_str();
  cli.add_option("--extra-time", o.extra_time, "T_e of each mission, s")->capture_default_str();
  cli.add_option("--meeting-timeout", o.meeting_timeout, "Seconds past a mission's time after which absent participants are presumed lost")
      ->capture_default_str();
  cli.add_option("--strategy", strategy, "Rendezvous strategy of each meeting: furthest, nearest or shortest")
      ->check(mmm::IsMember({"furthest", "nearest", "shortest"}))
      ->capture_default_str();
  cli.add_option("--min-area", o.min_area,
                 "Super viewpoints with less frontier area (m^2) are targets, for every method, only once no usable larger one is left (mmm-plan --min-area)")
      ->capture_default_str();
  cli.add_option("--discount", o.discount,
                 "MMM's lonely routes: a super viewpoint's value is discounted by exp(-T / DISCOUNT), T the robot's travel time to it, s (0: none; mmm-plan lonely --discount)")
      ->capture_default_str();
  cli.add_option("--urgency", o.urgency,
                 "MMM's lonely routes: the visits go in the order worth the most soonest, value x exp(-A / URGENCY), A the arrival time along the route, s (0: the quickest order; mmm-plan lonely --urgency)")
      ->capture_default_str();
  cli.add_flag("--check-libraries", o.check_libraries,
               "At the end, write each robot's library, read it back and compute its frontiers afresh (library_valid in run.json; costs a library build per robot)");
  cli.add_option("--passes", o.passes, "Local-search passes of every plan (mmm-plan --passes)")->capture_default_str();
  cli.add_option("--target", o.target, "Coverage of the reachable free space at which the run has finished (above 1: never; the run goes on until nothing is left to do)")->capture_default_str();
  cli.add_option("--stop-after-meetings", stop_after, "End the run after this many meetings (0: never)")->capture_default_str();
  return tool.run(
      argc, argv,
      [&] {
        if (!std::isfinite(resolution) || resolution < 0.01 || resolution > 10) throw mmm::UsageError("--resolution must be in [0.01, 10] metres");
        if (o.passes < 1 || o.passes > 100000) throw mmm::UsageError("--passes must be in [1, 100000]");
        for (const auto& f : failures) {
          const auto at = f.find('@');
          if (at == std::string::npos) throw mmm::UsageError("--fail-robot " + f + ": expected K@T");
          mmm::sim::RobotFailure rf;
          rf.robot = std::uint32_t(mmm::parseNumbers(f.substr(0, at), ',', 1, 1, "--fail-robot")[0]);
          rf.time = mmm::parseNumbers(f.substr(at + 1), ',', 1, 1, "--fail-robot")[0];
          o.failures.push_back(rf);
        }
        for (const auto& d : delays) {
          const auto at = d.find('@'), plus = d.find('+', at == std::string::npos ? 0 : at);
          if (at == std::string::npos || plus == std::string::npos) throw mmm::UsageError("--delay-robot " + d + ": expected K@T+D");
          mmm::sim::RobotDelay rd;
          rd.robot = std::uint32_t(mmm::parseNumbers(d.substr(0, at), ',', 1, 1, "--delay-robot")[0]);
          rd.time = mmm::parseNumbers(d.substr(at + 1, plus - at - 1), ',', 1, 1, "--delay-robot")[0];
          rd.duration = mmm::parseNumbers(d.substr(plus + 1), ',', 1, 1, "--delay-robot")[0];
          o.delays.push_back(rd);
        }
        o.strategy = strategy == "nearest" ? mmm::plan::MeetingStrategy::nearest
                     : strategy == "shortest" ? mmm::plan::MeetingStrategy::shortest
                                              : mmm::plan::MeetingStrategy::furthest;
        if (stop_after) o.stop_after_meetings = stop_after;
      },
      [&] {
        auto t0 = std::chrono::steady_clock::now();
        mmm::map::VoxelGrid grid;
        std::optional<mmm::Vec3> world_start;
        std::string name = world;
        if (world == "small" || world == "medium" || world == "large") {
          auto spec = mmm::world::presetSpec(world);
          spec.seed = cli.count("--world-seed") ? world_seed : o.seed;
          auto w = mmm::world::generateWorld(spec);
          grid = std::move(w.grid);
          world_start = w.start;
          name = world + " world, seed " + std::to_string(spec.seed);
        } else {
          mmm::map::MapLoadOptions lo;
          lo.resolution = resolution;
          grid = mmm::map::loadMap(world, lo);
          tool.addInput(world);
        }
        if (!start.empty()) {
          const auto v = mmm::parseNumbers(start, ',', 3, 3, "--start");
          o.start = mmm::Vec3(v[0], v[1], v[2]);
        } else {
          o.start = world_start ? *world_start : mmm::sim::defaultStart(grid);
        }
        const double load_ms = mmm::msSince(t0);
        t0 = std::chrono::steady_clock::now();
        const bool bar = isatty(2);
        double last_bar = -1e9;
        auto progress = [&](const mmm::sim::Progress& p) {
          if (!bar || p.time - last_bar < 5) return;
          last_bar = p.time;
          const int width = 30, done = int(std::lround(width * std::min(1.0, p.coverage)));
          std::fprintf(stderr, "\rmmm-sim: [%s%s] t %6.0f s  coverage %5.1f%%  meetings %zu ", std::string(std::size_t(done), '#').c_str(),
                       std::string(std::size_t(width - done), '.').c_str(), p.time, 100 * p.coverage, p.meetings);
          std::fflush(stderr);
        };
        mmm::sim::SimTimings tm;
        nlohmann::json run = mmm::sim::simulate(grid, name, o, progress, &tm);
        if (bar) std::fprintf(stderr, "\n");
        const double sim_ms = mmm::msSince(t0);
        if (!json_path.empty()) {
          const std::string text = run.dump(1) + "\n";
          mmm::writeOutput(json_path, mmm::Bytes(text.begin(), text.end()));
        }
        auto& out = mmm::isStdio(json_path) ? std::cerr : std::cout;
        const auto& et = run["exploration_time"];
        auto when = [](const nlohmann::json& v) { return v.is_null() ? std::string("-") : std::to_string(int(std::lround(v.get<double>()))) + " s"; };
        std::string state = "finished";
        if (!run["finished"].get<bool>()) {
          state = "not finished (";
          state += run["end"].get<std::string>();
          state += ")";
        }
        out << name << ", " << o.robots << " robots: " << state
            << " at " << run["time"].get<double>() << " s, coverage " << 100 * run["coverage"].get<double>() << "%\n"
            << "  exploration time 90% " << when(et["90"]) << ", 95% " << when(et["95"]) << ", 99% " << when(et["99"]) << "\n"
            << "  repeated " << run["repeated_percent"].get<double>() << "% (re-explored "
            << run["reexplored_percent"].get<double>() << "%), independent " << run["independent_percent"].get<double>()
            << "%, trajectory " << run["trajectory_length"]["mean"].get<double>() << " m a robot\n"
            << "  meetings " << run["meetings"].size() << ", exchanges " << run["exchanges"].size() << ", bytes sent "
            << run["bytes"]["total"].get<std::uint64_t>() << "\n"
            << "  wall time " << std::lround(sim_ms) << " ms (world " << std::lround(load_ms) << " ms; scans " << std::lround(tm.scan)
            << ", library " << std::lround(tm.library) << ", SFI " << std::lround(tm.sfi) << ", lonely plans " << std::lround(tm.lonely)
            << ", merges " << std::lround(tm.exchange) << ", missions " << std::lround(tm.mission) << ", coverage " << std::lround(tm.coverage)
            << ")\n";
      });
}
