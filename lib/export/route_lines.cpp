#include "export/route_lines.hpp"

namespace mmm::exporter {
namespace {
constexpr Rgb kRendezvous{20, 20, 20};

void addRendezvous(ExportMesh& m, const Vec3& at, std::int32_t id) {
  for (auto& e : m.elements)
    if (e.element == "rendezvous") {
      e.markers.push_back({at, Vec3::UnitZ(), id});
      return;
    }
  m.elements.push_back({"rendezvous", "id", kRendezvous, {{at, Vec3::UnitZ(), id}}});
}
}  // namespace

void addMission(ExportMesh& m, const plan::MissionFile& mission) {
  for (const auto& r : mission.routes) addPolyline(m, r.polyline, robotColour(r.robot), r.robot);
  addRendezvous(m, mission.meeting_position, std::int32_t(mission.meeting_id));
}

void addRoute(ExportMesh& m, const plan::RouteFile& route) {
  addPolyline(m, route.polyline, robotColour(route.robot), route.robot);
  addRendezvous(m, route.meeting, -1);
}

}  // namespace mmm::exporter
