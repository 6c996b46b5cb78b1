#pragma once
// The multi-robot simulator (mmm-sim; paper IV-A, DESIGN.md sections 4 "Protocol" and 5): robots
// that each hold only their own Environment Library, sense with mmm-star's code in the ground truth
// at fixed travel intervals, run their own stages (frontier, cluster, viewpoint, lonely plan) and
// move along their routes; they talk only within range and line of sight, by the packets of
// mmm-merge, and meet by missions planned by a host (mmm-plan meeting). Deterministic for a seed:
// every search runs for a number of passes, never by the clock.
//
// The protocol, as built here (README "mmm-sim"):
//   - t = 0: every robot senses at the start; the group (all of them) holds the first meeting.
//   - A meeting: the participants sense where they are; each sends the host (the lowest id) a packet
//     of what the host lacks; the host merges, plans the next mission (rendezvous P_c, time T_c, a
//     route each) for the participants, and sends each a packet of what it lacks plus the mission.
//   - Between meetings each robot senses every `sense_every` metres travelled and at each visited
//     super viewpoint, then replans its lonely route to the first mission it holds (warm start).
//   - When a group forms (robots come within range and sight), its members exchange packets by the
//     same host rule (robots share what they know whenever they can). If the group holds every
//     expected participant of a mission, that mission's meeting is held then (early or on time).
//   - The accidental-meeting rule: when some but not all expected participants of a mission meet,
//     the lowest id keeps the mission; the others leave it and get a new mission with the keeper,
//     which the keeper attends after the old one (T_c counts its last mission, as in the paper).
//   - A robot waiting at its mission's rendezvous past its time plus `meeting_timeout` presumes the
//     absent participants lost and holds the meeting with the robots present; the next plan routes
//     only the robots present, so the lost robots' super viewpoints return to the pool.
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/geometry.hpp"
#include "freespace/star_options.hpp"
#include "map/voxel_grid.hpp"
#include "plan/plan_library.hpp"
#include "plan/routing.hpp"

namespace mmm::sim {

struct RobotFailure {
  std::uint32_t robot = 0;  // 1-based id
  double time = 0;          // s: from then on the robot neither moves, senses nor talks
};

// A robot that stands still for a while (a stuck wheel, a wait for a door): it neither moves nor
// scans from `time` for `duration` s, and keeps its radio on. Longer than the meeting timeout, it
// misses its meeting and is presumed lost until someone meets it again.
struct RobotDelay {
  std::uint32_t robot = 0;  // 1-based id
  double time = 0, duration = 0;  // s
};

struct SimOptions {
  std::size_t robots = 2;
  Vec3 start = Vec3::Zero();    // robots start together around it
  double comm_range = 3.0;      // m, and line of sight in the ground truth
  double speed = 1.0;           // m/s
  std::string method = "mmm";
  std::uint64_t seed = 1;       // packet loss and the planners' move orders
  double time_limit = 3600;     // s of simulated time
  double packet_loss = 0;       // probability that one transmission is lost (it is sent again)
  std::vector<RobotFailure> failures;
  std::vector<RobotDelay> delays;
  // Faults of the radio beyond loss (formats/SIMULATION.md, "Faults"): a delivered packet arrives a
  // second time right after itself, with probability `duplicate`; or, with probability `reorder`, a
  // copy of it is overtaken and arrives only at its receiver's next exchange, after that exchange's
  // own packets (stale by then). Both cost their bytes.
  double duplicate = 0, reorder = 0;
  double dt = 0.5;              // s, the time step
  double sense_every = 2.0;     // m travelled between scans
  double extra_time = 10;       // T_e, s
  double meeting_timeout = 30;  // s past a mission's time after which the absent are presumed lost
  double target = 0.99;         // coverage at which a run has finished (above 1: never)
  std::size_t passes = 20;      // local-search passes of every plan (deterministic)
  plan::MeetingStrategy strategy = plan::MeetingStrategy::furthest;
  // Super viewpoints with less frontier area are targets, for every method, only once no usable
  // larger one is left (plan::largeEnough; mmm-plan --min-area).
  double min_area = plan::kDefaultMinFrontierArea;
  double discount = plan::kDefaultLonelyDiscount;  // s, MMM's lonely routes (mmm-plan lonely --discount)
  double urgency = plan::kDefaultLonelyUrgency;    // s, MMM's lonely routes (mmm-plan lonely --urgency)
  freespace::StarOptions star;  // the sensor (star.range is the sensor range)
  double coverage_cell = 0.5, clearance = 0.3;  // the coverage reference (sim/coverage.hpp)
  std::string record_dir;       // when set: libraries at each meeting, missions, scans, trajectories
  // At the end, each robot's library written, read back and its frontiers computed afresh
  // (`library_valid` in run.json, null without): a self-check costing a library build per robot.
  bool check_libraries = false;
  std::optional<std::size_t> stop_after_meetings;  // end the run after this many meetings (for round tests)
};

struct Progress {
  double time = 0, coverage = 0;
  std::size_t meetings = 0;
  double time_limit = 0;
};

// Wall-clock milliseconds by stage (never in run.json, which must not depend on the machine).
struct SimTimings {
  double scan = 0, library = 0, sfi = 0, coverage = 0, lonely = 0, exchange = 0, mission = 0;
};

// Where robots start in a map when no start is given: the free point nearest the map's centre, 1 m
// above its floor, with 0.5 m of free space around it (searched outward on the floor plan).
Vec3 defaultStart(const map::VoxelGrid& grid);

// Runs one exploration. `world` names the ground truth in messages. Returns run.json (README,
// "run.json"): deterministic, no wall-clock figures. Throws UsageError for options out of bounds
// and DataError when the start is not free in the world.
nlohmann::json simulate(const map::VoxelGrid& world, const std::string& world_name, const SimOptions& options,
                        const std::function<void(const Progress&)>& progress = {}, SimTimings* timings = nullptr);

}  // namespace mmm::sim
