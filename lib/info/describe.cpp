#include "info/describe.hpp"

#include <algorithm>
#include <optional>
#include <sstream>

#include "core/error.hpp"
#include "formats/container.hpp"
#include "formats/packet.hpp"
#include "formats/records.hpp"
#include "plan/mission.hpp"
#include "freespace/star_convex_polytope.hpp"
#include "map/map_io.hpp"

namespace mmm::info {
namespace {

using nlohmann::json;
namespace fmt = mmm::formats;

json vec(const Vec3& v) { return json::array({v.x(), v.y(), v.z()}); }
json bounds(const Box3& b) {
  if (b.empty()) return nullptr;
  return {{"min", vec(b.min)}, {"max", vec(b.max)}};
}

json polytopeJson(const fmt::PolytopeRecord& p, bool full, Box3& box, std::size_t& obstacle_rays,
                  const std::string& name) {
  // The mesh every reader rebuilds: its counts are what an export holds.
  const auto mesh = freespace::buildPolytope(p, name);
  const auto offsets = fmt::sampleOffsets(p);
  const auto ends = fmt::rayEndPoints(p, offsets);
  box.extend(p.origin);
  for (const auto& e : ends) box.extend(e);
  std::size_t obstacles = 0;
  for (auto o : p.obstacle) obstacles += o;
  obstacle_rays += obstacles;
  json j = {{"robot", p.robot}, {"sequence", p.sequence}, {"stamp", p.stamp}, {"origin", vec(p.origin)},
            {"rays", p.rayCount()}, {"obstacle_rays", obstacles}, {"refinement_rays", p.extra.size()},
            {"vertices", mesh.usedVertices().size()}, {"facets", mesh.facets.size()}, {"volume", mesh.volume()}};
  if (full) {
    const auto& s = p.pattern;
    j["pattern"] = {{"range", s.range}, {"yaw", s.yaw}, {"fov_h", s.fov_h}, {"fov_v", s.fov_v},
                    {"band", {s.z_min, s.z_max}}, {"rings", s.rings}, {"rays_h", s.rays_h},
                    {"rays_v", s.rays_v}, {"refine_distance", s.refine_distance},
                    {"refine_angle", s.refine_angle}};
    j["quantum"] = p.quantum;
    j["refinement_parents"] = p.extra;
    j["range_units"] = p.range;
    j["obstacle"] = p.obstacle;
  }
  return j;
}

json containerJson(const fmt::Container& c, const std::string& name, bool full) {
  json j = {{"kind", fmt::kindName(c.kind)},
            {"version", std::to_string(c.major) + "." + std::to_string(c.minor)},
            {"bytes", c.size}};
  json chunks = json::array();
  for (const auto& ch : c.chunks)
    chunks.push_back({{"type", fmt::typeName(ch.type)}, {"offset", ch.offset}, {"bytes", ch.payload.size() + fmt::kChunkOverhead}});
  j["chunks"] = chunks;
  Box3 box;
  std::size_t rays = 0, obstacle_rays = 0;
  std::optional<std::size_t> frontiers;
  double frontier_area = 0;
  fmt::SfiRecords sfi;
  json polys = json::array();
  json skipped = json::array();
  // VGRD's, ZPVC's or ZPVX's voxel grid (the map's the rays were cast in), or null.
  const auto voxelGrid = [](const std::optional<fmt::VoxelFaces>& v) {
    return v ? json{{"origin", {v->origin.x(), v->origin.y(), v->origin.z()}}, {"resolution", v->resolution}, {"margin", v->margin}}
             : json(nullptr);
  };
  if (c.kind == fmt::Kind::polytope) {
    const auto f = fmt::readPolytopeFile(c, name);
    polys.push_back(polytopeJson(f.polytope, full, box, obstacle_rays, name));
    rays += f.polytope.rayCount();
    j["voxel_grid"] = voxelGrid(f.voxels);
    skipped = f.skipped;
  } else if (c.kind == fmt::Kind::library) {
    const auto f = fmt::readLibraryFile(c, name);
    for (const auto& p : f.polytopes) {
      polys.push_back(polytopeJson(p, full, box, obstacle_rays, name));
      rays += p.rayCount();
    }
    j["owner"] = f.header.owner;
    j["region"] = f.header.bounded ? bounds(f.header.region) : json(nullptr);
    json vv = json::array();
    for (const auto& e : f.versions) vv.push_back({{"robot", e.robot}, {"next_sequence", e.next_sequence}});
    j["version_vector"] = vv;
    j["voxel_grid"] = voxelGrid(f.voxels);
    if (f.has_frontiers) {
      frontiers = f.frontiers.size();
      for (const auto& fr : f.frontiers) frontier_area += fr.area;
      if (full) {
        json list = json::array();
        for (const auto& fr : f.frontiers)
          list.push_back({{"robot", fr.robot}, {"sequence", fr.sequence}, {"facet", fr.facet},
                          {"centre", {fr.centre.x(), fr.centre.y(), fr.centre.z()}},
                          {"normal", {fr.normal[0], fr.normal[1], fr.normal[2]}}, {"area", fr.area}});
        j["frontiers"] = list;
      }
    }
    sfi = f.sfi;
    if (full && f.sfi.has_clusters) {
      const auto& cp = f.sfi.cluster_parameters;
      j["cluster_parameters"] = {{"k", cp.k}, {"sigma", cp.sigma}, {"w_tangential", cp.w_tangential},
                                 {"w_normal", cp.w_normal}, {"w_normal_diff", cp.w_normal_diff},
                                 {"max_extent", cp.max_extent}, {"max_normal_spread", cp.max_normal_spread}};
      json list = json::array();
      for (const auto& cl : f.sfi.clusters)
        list.push_back({{"id", cl.id}, {"frontiers", cl.frontiers}, {"centre", {cl.centre.x(), cl.centre.y(), cl.centre.z()}},
                        {"normal", {cl.normal[0], cl.normal[1], cl.normal[2]}}, {"area", cl.area}, {"extent", cl.extent},
                        {"normal_spread", cl.normal_spread}});
      j["clusters"] = list;
    }
    if (full && f.sfi.has_viewpoints) {
      const auto& vp = f.sfi.viewpoint_parameters;
      j["viewpoint_parameters"] = {{"r_min", vp.r_min}, {"r_max", vp.r_max}, {"r_opt", vp.r_opt}, {"w_theta", vp.w_theta},
                                   {"w_r", vp.w_r}, {"clearance", vp.clearance}, {"svp_radius", vp.svp_radius},
                                   {"map_checked", vp.map_checked != 0}};
      json list = json::array();
      for (const auto& v : f.sfi.viewpoints)
        list.push_back({{"cluster", v.cluster}, {"super_viewpoint", v.super_viewpoint},
                        {"position", {v.position.x(), v.position.y(), v.position.z()}},
                        {"direction", {v.direction[0], v.direction[1], v.direction[2]}},
                        {"angle_error", v.angle_error}, {"distance", v.distance}});
      j["viewpoints"] = list;
      json svps = json::array();
      for (const auto& v : f.sfi.super_viewpoints)
        svps.push_back({{"id", v.id}, {"clusters", v.clusters}, {"position", {v.position.x(), v.position.y(), v.position.z()}},
                        {"direction", {v.direction[0], v.direction[1], v.direction[2]}}, {"area", v.area}});
      j["super_viewpoints"] = svps;
    }
    skipped = f.skipped;
  } else if (c.kind == fmt::Kind::packet) {
    const auto f = fmt::readPacketFile(c, name);
    for (const auto& p : f.polytopes) {
      polys.push_back(polytopeJson(p, full, box, obstacle_rays, name));
      rays += p.rayCount();
    }
    const auto vv = [](const fmt::VersionVector& v) {
      json out = json::array();
      for (const auto& e : v) out.push_back({{"robot", e.robot}, {"next_sequence", e.next_sequence}});
      return out;
    };
    j["sender"] = f.sender.owner;
    j["recipient"] = f.recipient == fmt::kNoId ? json(nullptr) : json(f.recipient);
    j["region"] = f.sender.bounded ? bounds(f.sender.region) : json(nullptr);
    j["version_vector"] = vv(f.head);
    j["base_version_vector"] = vv(f.base);
    j["voxel_grid"] = voxelGrid(f.voxels);  // null for ZPLY and ZPOL
    skipped = f.skipped;
  } else if (c.kind == fmt::Kind::mission) {
    const auto m = plan::readMissionFile(c, name);
    static const char* strategies[] = {"furthest", "nearest", "shortest"};
    j["meeting"] = {{"super_viewpoint", m.meeting_id},
                    {"position", {m.meeting_position.x(), m.meeting_position.y(), m.meeting_position.z()}},
                    {"time", m.meeting_time}, {"planned_at", m.now}, {"extra_time", m.extra_time},
                    {"strategy", strategies[m.strategy]}, {"makespan_weight", m.makespan_weight},
                    {"total", m.total}, {"makespan", m.makespan}, {"cost", m.cost}};
    json routes = json::array();
    for (const auto& r : m.routes) {
      json visits = json::array();
      for (const auto& v : r.visits) visits.push_back(v.super_viewpoint);
      json route = {{"robot", r.robot}, {"speed", r.speed}, {"time", r.time}, {"visits", visits}, {"polyline_points", r.polyline.size()}};
      if (full) {
        json line = json::array();
        for (const auto& p : r.polyline) line.push_back({p.x(), p.y(), p.z()});
        route["polyline"] = line;
      }
      routes.push_back(route);
    }
    j["routes"] = routes;
  } else if (c.kind == fmt::Kind::route) {
    const auto r = plan::readRouteFile(c, name);
    json visits = json::array();
    for (const auto& v : r.visits) visits.push_back({{"super_viewpoint", v.super_viewpoint}, {"arrival", v.arrival}, {"value", v.value}});
    j["route"] = {{"robot", r.robot}, {"late", r.late}, {"planned_at", r.now}, {"deadline", r.deadline},
                  {"position", {r.position.x(), r.position.y(), r.position.z()}},
                  {"meeting", {r.meeting.x(), r.meeting.y(), r.meeting.z()}}, {"time", r.time}, {"value", r.value},
                  {"visits", visits}, {"polyline_points", r.polyline.size()}};
  } else {
    // Kinds whose records later versions define: framing is checked, every chunk listed as skipped.
    for (const auto& ch : c.chunks) skipped.push_back(fmt::typeName(ch.type));
  }
  std::size_t vertices = 0, facets = 0;
  for (const auto& p : polys) {
    vertices += p["vertices"].get<std::size_t>();
    facets += p["facets"].get<std::size_t>();
  }
  j["counts"] = {{"polytopes", polys.size()}, {"rays", rays}, {"obstacle_rays", obstacle_rays},
                 {"vertices", vertices}, {"facets", facets}};
  if (c.kind == fmt::Kind::library) {
    // null for a library without a FRNT chunk (format 1.0, or written by mmm-star): not computed
    j["counts"]["frontiers"] = frontiers ? json(*frontiers) : json(nullptr);
    j["counts"]["frontier_area"] = frontiers ? json(frontier_area) : json(nullptr);
    // null when not computed (no CLST / VIEW chunk: mmm-cluster, mmm-viewpoint)
    const json none(nullptr);
    j["counts"]["clusters"] = sfi.has_clusters ? json(sfi.clusters.size()) : none;
    j["counts"]["unclustered"] = sfi.has_clusters ? json(std::count(sfi.cluster_of.begin(), sfi.cluster_of.end(), fmt::kNoId)) : none;
    j["counts"]["viewpoints"] = sfi.has_viewpoints ? json(sfi.viewpoints.size()) : none;
    j["counts"]["clusters_without_viewpoint"] = sfi.has_viewpoints ? json(sfi.clusters.size() - sfi.viewpoints.size()) : none;
    j["counts"]["super_viewpoints"] = sfi.has_viewpoints ? json(sfi.super_viewpoints.size()) : none;
  }
  j["bounds"] = bounds(box);
  if (full) j["polytopes"] = polys;
  j["skipped_chunks"] = skipped;
  return j;
}

}  // namespace

json describeFile(ByteSpan bytes, const std::string& name, const DescribeOptions& o) {
  json j = {{"file", name}, {"bytes", bytes.size()}};
  if (bytes.empty()) throw DataError(name, 0, "empty file");
  if (fmt::hasMagic(bytes) || (bytes[0] == 0x89 && bytes.size() < fmt::kMagic.size())) {
    const auto containers = fmt::parseStream(bytes, name);
    j["format"] = "mmm";
    if (containers.size() == 1) {
      j.update(containerJson(containers[0], name, o.full));
      j["bytes"] = bytes.size();
    } else {
      j["kind"] = "stream";
      json list = json::array();
      std::size_t polys = 0;
      for (const auto& c : containers) {
        list.push_back(containerJson(c, name, o.full));
        polys += list.back()["counts"]["polytopes"].get<std::size_t>();
      }
      j["counts"] = {{"containers", containers.size()}, {"polytopes", polys}};
      j["containers"] = list;
    }
    return j;
  }
  map::MapLoadOptions mo;
  mo.resolution = o.resolution;
  const map::MapInfo m = map::describeMap(bytes, name, mo);
  j["format"] = map::formatName(m.format);
  j["encoding"] = m.encoding;
  j["resolution"] = m.resolution;
  j["bounds"] = bounds(m.bounds);
  if (m.format == map::MapFormat::pcd || m.format == map::MapFormat::ply) {
    j["fields"] = m.fields;
    j["counts"] = {{"points", m.points}, {"non_finite_points", m.nan_points},
                   {"voxels_occupied", m.voxels_occupied}, {"voxels_free", m.voxels_free}};
  } else {
    j["counts"] = {{"nodes", m.nodes}, {"occupied_leaves", m.occupied_leaves}, {"free_leaves", m.free_leaves},
                   {"voxels_occupied", m.voxels_occupied}, {"voxels_free", m.voxels_free}};
  }
  return j;
}

std::string formatText(const json& d) {
  std::ostringstream s;
  auto box = [&](const json& b) {
    if (b.is_null()) return std::string("none");
    std::ostringstream t;
    t << "min " << b["min"].dump() << " max " << b["max"].dump();
    return t.str();
  };
  s << d["file"].get<std::string>() << ": " << d["format"].get<std::string>();
  if (d["format"] == "mmm") {
    s << ' ' << d["kind"].get<std::string>();
    if (d.contains("version")) s << ' ' << d["version"].get<std::string>();
    s << ", " << d["bytes"] << " bytes\n";
    auto one = [&](const json& c, const std::string& indent) {
      for (const auto& ch : c["chunks"]) s << indent << "chunk " << ch["type"].get<std::string>() << " at byte " << ch["offset"] << ", " << ch["bytes"] << " bytes\n";
      s << indent << "polytopes " << c["counts"]["polytopes"] << ", rays " << c["counts"]["rays"] << " (" << c["counts"]["obstacle_rays"] << " at obstacles), mesh " << c["counts"]["vertices"] << " vertices, " << c["counts"]["facets"] << " facets\n";
      if (c.contains("sender"))
        s << indent << "packet from robot " << c["sender"] << " for " << (c["recipient"].is_null() ? std::string("a version vector") : "robot " + c["recipient"].dump())
          << ", region " << box(c["region"]) << ", carries " << c["version_vector"].dump() << " above " << c["base_version_vector"].dump() << '\n';
      if (c.contains("voxel_grid") && c["voxel_grid"].is_object())
        s << indent << "voxel grid of the map the rays were cast in: voxel " << c["voxel_grid"]["resolution"].get<double>() << " m from "
          << c["voxel_grid"]["origin"].dump() << ", margin " << c["voxel_grid"]["margin"].get<double>() << " m\n";
      if (c.contains("meeting"))
        s << indent << "rendezvous at super viewpoint " << c["meeting"]["super_viewpoint"] << " " << c["meeting"]["position"].dump() << " at "
          << c["meeting"]["time"].get<double>() << " s (" << c["meeting"]["strategy"].get<std::string>() << "), " << c["routes"].size()
          << " routes, cost " << c["meeting"]["cost"].get<double>() << " s\n";
      if (c.contains("route"))
        s << indent << "route of robot " << c["route"]["robot"] << ": " << c["route"]["visits"].size() << " visits, "
          << c["route"]["time"].get<double>() << " s to the meeting, deadline " << c["route"]["deadline"].get<double>() << " s"
          << (c["route"]["late"].get<bool>() ? " (late)" : "") << '\n';
      if (c.contains("owner")) s << indent << "owner robot " << c["owner"] << ", region " << box(c["region"]) << ", version vector " << c["version_vector"].dump() << '\n';
      if (c["counts"].contains("frontiers")) {
        if (c["counts"]["frontiers"].is_null()) s << indent << "frontiers not computed (no FRNT chunk)\n";
        else s << indent << "frontiers " << c["counts"]["frontiers"] << ", " << c["counts"]["frontier_area"].get<double>() << " m^2\n";
      }
      if (c["counts"].contains("clusters")) {
        if (c["counts"]["clusters"].is_null()) s << indent << "clusters not computed (no CLST chunk)\n";
        else s << indent << "clusters " << c["counts"]["clusters"] << " (" << c["counts"]["unclustered"] << " frontiers unclustered)\n";
        if (!c["counts"]["viewpoints"].is_null())
          s << indent << "viewpoints " << c["counts"]["viewpoints"] << " (" << c["counts"]["clusters_without_viewpoint"]
            << " clusters without one), super viewpoints " << c["counts"]["super_viewpoints"] << '\n';
      }
      s << indent << "bounds " << box(c["bounds"]) << '\n';
      if (!c["skipped_chunks"].empty()) s << indent << "skipped unknown chunks " << c["skipped_chunks"].dump() << '\n';
      if (c.contains("polytopes"))
        for (const auto& p : c["polytopes"])
          s << indent << "polytope robot " << p["robot"] << " seq " << p["sequence"] << " stamp " << p["stamp"] << " origin " << p["origin"].dump() << " rays " << p["rays"] << '\n';
    };
    if (d["kind"] == "stream") {
      s << "  " << d["counts"]["containers"] << " containers\n";
      for (const auto& c : d["containers"]) {
        s << "  " << c["kind"].get<std::string>() << ' ' << c["version"].get<std::string>() << ", " << c["bytes"] << " bytes\n";
        one(c, "    ");
      }
    } else {
      one(d, "  ");
    }
  } else {
    s << " (" << d["encoding"].get<std::string>() << "), " << d["bytes"] << " bytes\n";
    s << "  resolution " << d["resolution"] << " m\n";
    for (const auto& [k, v] : d["counts"].items()) s << "  " << k << ' ' << v << '\n';
    if (d.contains("fields")) s << "  fields " << d["fields"].dump() << '\n';
    s << "  bounds " << box(d["bounds"]) << '\n';
  }
  return s.str();
}

}  // namespace mmm::info
