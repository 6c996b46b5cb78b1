#pragma once
// Missions and lonely routes as lines in an export (mmm-export --mission, --route): each robot's
// polyline through free space in its robot's colour, and the rendezvous as a marker element
// `rendezvous` (float x y z nx ny nz pointing up, int id: the super viewpoint chosen).
#include "export/mesh_export.hpp"
#include "plan/mission.hpp"

namespace mmm::exporter {

// Every route of `mission` (its polyline, as edges with scalar_robot) and its rendezvous.
void addMission(ExportMesh& m, const plan::MissionFile& mission);

// One robot's lonely route (its polyline) and the meeting it heads for (a `rendezvous` marker with
// id -1: a route does not name the super viewpoint).
void addRoute(ExportMesh& m, const plan::RouteFile& route);

}  // namespace mmm::exporter
