#pragma once
// Mission and route files (formats/SPEC.md, "Missions and routes"): what a meeting's host sends
// back (the rendezvous, its time, a route per robot) and what a robot plans alone until then.
#include <cstdint>
#include <string>
#include <vector>

#include "core/bytes.hpp"
#include "core/geometry.hpp"
#include "formats/container.hpp"

namespace mmm::plan {

inline constexpr formats::ChunkType kMissionChunk = formats::chunkType("MHDR");
inline constexpr formats::ChunkType kMissionRouteChunk = formats::chunkType("MRTE");
inline constexpr formats::ChunkType kLonelyRouteChunk = formats::chunkType("ROUT");
inline constexpr std::uint32_t kMaxRouteItems = 1u << 24;  // visits, polyline points, robots

struct RouteVisit {
  std::uint32_t super_viewpoint = 0;  // its id in the library planned on
  Vec3 position = Vec3::Zero();
  double arrival = 0;                 // absolute time, s
  double value = 0;                   // (lonely routes) what it was worth
};

// One robot's part of a mission: its route from where it was to the rendezvous.
struct MissionRoute {
  std::uint32_t robot = 0;
  double speed = 1;                 // m/s
  double time = 0;                  // travel time to the rendezvous, s
  std::vector<RouteVisit> visits;   // in order
  std::vector<Vec3> polyline;       // start, through free space, to the rendezvous
};

struct MissionFile {
  double now = 0;                        // when it was planned, s
  double meeting_time = 0;               // T_c
  double extra_time = 0;                 // T_e
  Vec3 meeting_position = Vec3::Zero();  // P_c
  std::uint32_t meeting_id = 0;          // the super viewpoint chosen as rendezvous
  std::uint8_t strategy = 0;             // 0 furthest, 1 nearest, 2 shortest
  float makespan_weight = 0;
  double total = 0, makespan = 0, cost = 0;
  std::vector<MissionRoute> routes;      // one per participant, ascending robot id
};

struct RouteFile {
  std::uint32_t robot = 0;
  bool late = false;                    // the deadline cannot be met: straight to the meeting
  double now = 0, deadline = 0;         // s
  Vec3 position = Vec3::Zero(), meeting = Vec3::Zero();
  double time = 0, value = 0;           // travel time to the meeting; value of the visits
  std::vector<RouteVisit> visits;
  std::vector<Vec3> polyline;
};

Bytes writeMissionFile(const MissionFile& m);
MissionFile readMissionFile(const formats::Container& c, const std::string& file);
MissionFile loadMissionFile(const std::string& path);
Bytes writeRouteFile(const RouteFile& r);
RouteFile readRouteFile(const formats::Container& c, const std::string& file);
RouteFile loadRouteFile(const std::string& path);

}  // namespace mmm::plan
