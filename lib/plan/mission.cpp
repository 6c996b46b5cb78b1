#include "plan/mission.hpp"

#include <cmath>

#include "core/error.hpp"
#include "core/file_io.hpp"

namespace mmm::plan {
namespace {

constexpr double kMaxCoordinate = 1e7, kMaxTime = 1e12;

void putVec(ByteWriter& w, const Vec3& v) {
  for (int a = 0; a < 3; ++a) w.put(v[a]);
}
Vec3 getVec(ByteReader& r, const char* what) {
  Vec3 v;
  for (int a = 0; a < 3; ++a) {
    const auto at = r.offset();
    v[a] = r.getFinite<double>(what);
    if (std::abs(v[a]) > kMaxCoordinate) r.fail(at, std::string(what) + " is beyond 1e7 m");
  }
  return v;
}
double getTime(ByteReader& r, const char* what) {
  const auto at = r.offset();
  const double t = r.getFinite<double>(what);
  if (t < -kMaxTime || t > kMaxTime) r.fail(at, std::string(what) + " is beyond 1e12 s");
  return t;
}
std::uint32_t getCount(ByteReader& r, const char* what, std::size_t each) {
  const auto at = r.offset();
  const auto n = r.get<std::uint32_t>(what);
  if (n > kMaxRouteItems) r.fail(at, std::string(what) + " " + std::to_string(n) + " is above the limit of 2^24");
  r.need(n, each, what);
  return n;
}

void putVisits(ByteWriter& w, const std::vector<RouteVisit>& v, bool with_value) {
  w.put<std::uint32_t>(std::uint32_t(v.size()));
  for (const auto& x : v) {
    w.put(x.super_viewpoint);
    putVec(w, x.position);
    w.put(x.arrival);
    if (with_value) w.put(x.value);
  }
}
std::vector<RouteVisit> getVisits(ByteReader& r, bool with_value) {
  const auto n = getCount(r, "visit count", with_value ? 44 : 36);
  std::vector<RouteVisit> v(n);
  for (auto& x : v) {
    x.super_viewpoint = r.get<std::uint32_t>("super viewpoint id");
    x.position = getVec(r, "visit position");
    x.arrival = getTime(r, "arrival time");
    if (with_value) x.value = r.getFinite<double>("visit value");
  }
  return v;
}
void putPolyline(ByteWriter& w, const std::vector<Vec3>& p) {
  w.put<std::uint32_t>(std::uint32_t(p.size()));
  for (const auto& x : p) putVec(w, x);
}
std::vector<Vec3> getPolyline(ByteReader& r) {
  const auto n = getCount(r, "polyline point count", 24);
  std::vector<Vec3> p(n);
  for (auto& x : p) x = getVec(r, "polyline point");
  return p;
}
void expectEnd(const ByteReader& r, const char* what) {
  if (r.remaining() != 0) r.fail(r.offset(), std::to_string(r.remaining()) + " unexpected bytes after the " + what);
}
}  // namespace

Bytes writeMissionFile(const MissionFile& m) {
  formats::ContainerWriter cw(formats::Kind::mission);
  Bytes h;
  h.reserve(128);
  ByteWriter w(h);
  w.put(m.now);
  w.put(m.meeting_time);
  w.put(m.extra_time);
  putVec(w, m.meeting_position);
  w.put(m.meeting_id);
  w.put(m.strategy);
  for (int i = 0; i < 3; ++i) w.put<std::uint8_t>(0);
  w.put(m.makespan_weight);
  w.put(m.total);
  w.put(m.makespan);
  w.put(m.cost);
  w.put<std::uint32_t>(std::uint32_t(m.routes.size()));
  cw.add(kMissionChunk, h);
  for (const auto& r : m.routes) {
    Bytes b;
    b.reserve(64 + 36 * r.visits.size() + 24 * r.polyline.size());
    ByteWriter rw(b);
    rw.put(r.robot);
    rw.put(r.speed);
    rw.put(r.time);
    putVisits(rw, r.visits, false);
    putPolyline(rw, r.polyline);
    cw.add(kMissionRouteChunk, b);
  }
  return cw.finish();
}

MissionFile readMissionFile(const formats::Container& c, const std::string& file) {
  if (c.kind != formats::Kind::mission)
    throw DataError(file, c.offset + 12, std::string("expected a mission, found a ") + formats::kindName(c.kind));
  MissionFile m;
  bool header = false;
  std::uint32_t declared = 0;
  for (const auto& ch : c.chunks) {
    ByteReader r(ch.payload, file, ch.payload_offset);
    if (ch.type == kMissionChunk) {
      if (header) throw DataError(file, ch.offset, "second MHDR chunk");
      header = true;
      m.now = getTime(r, "planning time");
      m.meeting_time = getTime(r, "meeting time");
      m.extra_time = getTime(r, "extra time");
      if (m.meeting_time < m.now) r.fail(ch.payload_offset + 8, "the meeting time is before the planning time");
      m.meeting_position = getVec(r, "meeting position");
      m.meeting_id = r.get<std::uint32_t>("meeting super viewpoint id");
      const auto at = r.offset();
      m.strategy = r.get<std::uint8_t>("strategy");
      if (m.strategy > 2) r.fail(at, "strategy must be 0 (furthest), 1 (nearest) or 2 (shortest)");
      for (int i = 0; i < 3; ++i)
        if (r.get<std::uint8_t>("reserved") != 0) r.fail(r.offset() - 1, "reserved byte is not zero");
      m.makespan_weight = r.getFinite<float>("makespan weight");
      m.total = r.getFinite<double>("total time");
      m.makespan = r.getFinite<double>("makespan");
      m.cost = r.getFinite<double>("cost");
      const auto count_at = r.offset();
      declared = r.get<std::uint32_t>("route count");
      if (declared > kMaxRouteItems) r.fail(count_at, "route count is above the limit of 2^24");
      expectEnd(r, "mission header");
    } else if (ch.type == kMissionRouteChunk) {
      if (!header) throw DataError(file, ch.offset, "MRTE chunk before the MHDR chunk");
      MissionRoute route;
      route.robot = r.get<std::uint32_t>("robot id");
      const auto at = r.offset();
      route.speed = r.getFinite<double>("speed");
      if (!(route.speed > 0) || route.speed > 1e3) r.fail(at, "speed must be in (0, 1000] m/s");
      route.time = getTime(r, "route time");
      route.visits = getVisits(r, false);
      route.polyline = getPolyline(r);
      expectEnd(r, "mission route");
      if (!m.routes.empty() && m.routes.back().robot >= route.robot)
        throw DataError(file, ch.offset, "mission routes are not in strictly increasing robot order");
      m.routes.push_back(std::move(route));
    }
  }
  if (!header) throw DataError(file, c.offset + c.size, "mission file has no MHDR chunk");
  if (declared != m.routes.size())
    throw DataError(file, c.offset + c.size, "the mission header declares " + std::to_string(declared) + " routes; the file holds " +
                                                 std::to_string(m.routes.size()));
  return m;
}

MissionFile loadMissionFile(const std::string& path) {
  Bytes bytes;
  const auto c = formats::loadSingleContainer(path, bytes, "mission");
  return readMissionFile(c, path == "-" ? "<stdin>" : path);
}

Bytes writeRouteFile(const RouteFile& r) {
  formats::ContainerWriter cw(formats::Kind::route);
  Bytes b;
  b.reserve(128 + 44 * r.visits.size() + 24 * r.polyline.size());
  ByteWriter w(b);
  w.put(r.robot);
  w.put<std::uint8_t>(r.late ? 1 : 0);
  for (int i = 0; i < 3; ++i) w.put<std::uint8_t>(0);
  w.put(r.now);
  w.put(r.deadline);
  putVec(w, r.position);
  putVec(w, r.meeting);
  w.put(r.time);
  w.put(r.value);
  putVisits(w, r.visits, true);
  putPolyline(w, r.polyline);
  cw.add(kLonelyRouteChunk, b);
  return cw.finish();
}

RouteFile readRouteFile(const formats::Container& c, const std::string& file) {
  if (c.kind != formats::Kind::route)
    throw DataError(file, c.offset + 12, std::string("expected a route, found a ") + formats::kindName(c.kind));
  RouteFile out;
  bool seen = false;
  for (const auto& ch : c.chunks) {
    if (ch.type != kLonelyRouteChunk) continue;
    if (seen) throw DataError(file, ch.offset, "second ROUT chunk");
    seen = true;
    ByteReader r(ch.payload, file, ch.payload_offset);
    out.robot = r.get<std::uint32_t>("robot id");
    const auto at = r.offset();
    const auto late = r.get<std::uint8_t>("late flag");
    if (late > 1) r.fail(at, "late flag must be 0 or 1");
    out.late = late == 1;
    for (int i = 0; i < 3; ++i)
      if (r.get<std::uint8_t>("reserved") != 0) r.fail(r.offset() - 1, "reserved byte is not zero");
    out.now = getTime(r, "planning time");
    out.deadline = getTime(r, "deadline");
    out.position = getVec(r, "robot position");
    out.meeting = getVec(r, "meeting position");
    out.time = getTime(r, "route time");
    out.value = r.getFinite<double>("route value");
    out.visits = getVisits(r, true);
    out.polyline = getPolyline(r);
    expectEnd(r, "route");
  }
  if (!seen) throw DataError(file, c.offset + c.size, "route file has no ROUT chunk");
  return out;
}

RouteFile loadRouteFile(const std::string& path) {
  Bytes bytes;
  const auto c = formats::loadSingleContainer(path, bytes, "route");
  return readRouteFile(c, path == "-" ? "<stdin>" : path);
}

}  // namespace mmm::plan
