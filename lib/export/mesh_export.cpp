#include "export/mesh_export.hpp"

#include <cmath>

#include "core/error.hpp"

namespace mmm::exporter {
namespace {
constexpr Rgb kFrontier{235, 130, 35}, kSurface{128, 128, 128}, kOther{110, 170, 225};
constexpr Rgb kObstacleVertex{200, 55, 55}, kFreeVertex{60, 180, 90};
// Robots' colours in a library export (robot id modulo 8); none is close to the frontier orange.
constexpr Rgb kRobot[8] = {{70, 120, 200}, {90, 170, 90}, {160, 100, 190}, {80, 170, 170},
                           {190, 80, 110}, {150, 150, 70}, {110, 110, 110}, {60, 90, 140}};
}  // namespace

ExportMesh polytopeMesh(const freespace::StarConvexPolytope& p, const frontier::FrontierRule& rule) {
  ExportMesh m;
  const auto used = p.usedVertices();
  std::vector<std::uint32_t> remap(p.vertices.size(), 0);
  std::vector<float> obstacle;
  for (std::uint32_t i = 0; i < used.size(); ++i) {
    remap[used[i]] = i;
    m.vertices.push_back(p.vertices[used[i]]);
    const bool obs = p.obstacle[used[i]] != 0;
    m.vertex_colour.push_back(obs ? kObstacleVertex : kFreeVertex);
    obstacle.push_back(obs ? 1.f : 0.f);
  }
  m.vertex_scalars.emplace_back("obstacle", std::move(obstacle));
  const auto kinds = frontier::classifyFacets(p, rule);
  std::vector<float> face_obstacle, face_frontier;
  for (std::size_t i = 0; i < p.facets.size(); ++i) {
    const auto& f = p.facets[i];
    m.faces.push_back({remap[f[0]], remap[f[1]], remap[f[2]]});
    const bool all_obs = p.obstacle[f[0]] && p.obstacle[f[1]] && p.obstacle[f[2]];
    const bool frontier = kinds[i] == frontier::FacetKind::frontier;
    face_obstacle.push_back(all_obs ? 1.f : 0.f);
    face_frontier.push_back(frontier ? 1.f : 0.f);
    m.face_colour.push_back(frontier ? kFrontier : kinds[i] == frontier::FacetKind::surface ? kSurface : kOther);
  }
  m.face_scalars.emplace_back("obstacle", std::move(face_obstacle));
  m.face_scalars.emplace_back("frontier", std::move(face_frontier));
  return m;
}

namespace {
// Appends `m` to `into`: vertices, colours, faces re-indexed, scalars by position (same names).
void append(ExportMesh& into, const ExportMesh& m) {
  const auto base = std::uint32_t(into.vertices.size());
  into.vertices.insert(into.vertices.end(), m.vertices.begin(), m.vertices.end());
  into.vertex_colour.insert(into.vertex_colour.end(), m.vertex_colour.begin(), m.vertex_colour.end());
  for (auto f : m.faces) into.faces.push_back({f[0] + base, f[1] + base, f[2] + base});
  into.face_colour.insert(into.face_colour.end(), m.face_colour.begin(), m.face_colour.end());
  auto join = [](auto& to, const auto& from) {
    if (to.empty())
      for (const auto& s : from) to.push_back({s.first, {}});
    for (std::size_t i = 0; i < from.size(); ++i) to[i].second.insert(to[i].second.end(), from[i].second.begin(), from[i].second.end());
  };
  join(into.vertex_scalars, m.vertex_scalars);
  join(into.face_scalars, m.face_scalars);
}

// Keeps the faces with keep[f] and the vertices they use (a polytope's mesh, before it has edges).
void keepFaces(ExportMesh& m, const std::vector<char>& keep) {
  std::vector<std::uint32_t> remap(m.vertices.size(), UINT32_MAX);
  std::size_t nf = 0, nv = 0;
  for (std::size_t f = 0; f < m.faces.size(); ++f) {
    if (!keep[f]) continue;
    m.faces[nf] = m.faces[f];
    m.face_colour[nf] = m.face_colour[f];
    for (auto& [name, v] : m.face_scalars) v[nf] = v[f];
    for (const auto i : m.faces[nf]) remap[i] = 0;  // used; numbered below, in vertex order
    ++nf;
  }
  for (std::size_t i = 0; i < m.vertices.size(); ++i) {
    if (remap[i] == UINT32_MAX) continue;
    remap[i] = std::uint32_t(nv);
    m.vertices[nv] = m.vertices[i];
    m.vertex_colour[nv] = m.vertex_colour[i];
    for (auto& [name, v] : m.vertex_scalars) v[nv] = v[i];
    ++nv;
  }
  m.faces.resize(nf);
  m.face_colour.resize(nf);
  for (auto& [name, v] : m.face_scalars) v.resize(nf);
  m.vertices.resize(nv);
  m.vertex_colour.resize(nv);
  for (auto& [name, v] : m.vertex_scalars) v.resize(nv);
  for (auto& f : m.faces)
    for (auto& i : f) i = remap[i];
}
}  // namespace

Rgb robotColour(std::uint32_t id) { return kRobot[id % 8]; }

ExportMesh polytopesMesh(const std::vector<formats::PolytopeRecord>& records, const frontier::FrontierRule& rule,
                         const std::string& file, const ExportContent& content, Colouring colouring) {
  if (colouring == Colouring::cluster) throw UsageError("polytopes have no clusters: colour them by kind or robot");
  ExportMesh all;
  std::vector<float> robot, polytope;
  for (std::size_t i = 0; i < records.size(); ++i) {
    ExportMesh m = polytopeMesh(freespace::buildPolytope(records[i], file), rule);
    const auto& frontier = m.face_scalars[1].second;
    std::vector<char> keep(m.faces.size());
    for (std::size_t f = 0; f < m.faces.size(); ++f) {
      keep[f] = frontier[f] != 0 ? content.frontiers : content.polytopes;
      if (colouring == Colouring::robot && frontier[f] == 0) m.face_colour[f] = robotColour(records[i].robot);
    }
    if (colouring == Colouring::robot) std::fill(m.vertex_colour.begin(), m.vertex_colour.end(), robotColour(records[i].robot));
    keepFaces(m, keep);
    append(all, m);
    robot.insert(robot.end(), m.faces.size(), float(records[i].robot));
    polytope.insert(polytope.end(), m.faces.size(), float(i));
  }
  all.face_scalars.emplace_back("robot", std::move(robot));
  all.face_scalars.emplace_back("polytope", std::move(polytope));
  return all;
}

Rgb clusterColour(std::uint32_t id) {
  // Hues spread by the golden ratio, skipping the orange band (20 to 45 degrees) of frontiers.
  double h = std::fmod(id * 0.6180339887498949, 1.0) * 335.0;
  if (h >= 20) h += 25;
  const double s = 0.75, v = 0.95, c = v * s, x = c * (1 - std::abs(std::fmod(h / 60.0, 2.0) - 1)), m = v - c;
  double r = 0, g = 0, b = 0;
  if (h < 60) r = c, g = x;
  else if (h < 120) r = x, g = c;
  else if (h < 180) g = c, b = x;
  else if (h < 240) g = x, b = c;
  else if (h < 300) r = x, b = c;
  else r = c, b = x;
  auto u8 = [&](double t) { return std::uint8_t(std::lround(255 * (t + m))); };
  return {u8(r), u8(g), u8(b)};
}

ExportMesh libraryMesh(const frontier::EnvironmentLibrary& lib, const formats::SfiRecords* sfi,
                       const ExportContent& content, Colouring colouring) {
  ExportMesh all;
  std::vector<float> robot, polytope, cluster;
  const bool clustered = sfi && sfi->has_clusters;
  if (clustered && sfi->cluster_of.size() != lib.frontierCount())
    throw Error(ExitCode::software, "library export: cluster assignments do not match the frontiers");
  const auto live = lib.frontiers();  // canonical order, as the polytopes below
  std::size_t next = 0, index = 0;
  for (const std::size_t i : lib.canonicalOrder()) {
    const auto& p = lib.polytope(i);
    ExportMesh m = polytopeMesh(p, lib.rule());
    const Rgb colour = robotColour(p.record.robot);
    if (colouring != Colouring::kind) std::fill(m.vertex_colour.begin(), m.vertex_colour.end(), colour);
    auto& face_frontier = m.face_scalars[1].second;  // "frontier": here the live ones after deletion
    std::vector<char> keep(m.faces.size());
    std::vector<float> face_cluster(m.faces.size());
    for (std::uint32_t f = 0; f < m.faces.size(); ++f) {
      const bool is_live = next < live.size() && live[next].robot == p.record.robot &&
                           live[next].sequence == p.record.sequence && live[next].facet == f;
      const std::uint32_t id = is_live && clustered ? sfi->cluster_of[next] : formats::kNoId;
      next += is_live;
      face_frontier[f] = is_live ? 1.f : 0.f;
      keep[f] = !is_live ? content.polytopes : content.frontiers || (content.clusters && id != formats::kNoId);
      if (is_live) m.face_colour[f] = colouring == Colouring::cluster && id != formats::kNoId ? clusterColour(id) : kFrontier;
      else if (colouring != Colouring::kind) m.face_colour[f] = colour;
      face_cluster[f] = id == formats::kNoId ? -1.f : float(id);
    }
    m.face_scalars.emplace_back("cluster", std::move(face_cluster));
    keepFaces(m, keep);
    append(all, m);
    robot.insert(robot.end(), m.faces.size(), float(p.record.robot));
    polytope.insert(polytope.end(), m.faces.size(), float(index++));
  }
  if (next != live.size()) throw Error(ExitCode::software, "library export: a live frontier names no facet");
  // Scalars in the documented order: obstacle, frontier, robot, polytope, cluster.
  std::vector<float> cluster_of_face;
  if (!all.face_scalars.empty()) {
    cluster_of_face = std::move(all.face_scalars.back().second);
    all.face_scalars.pop_back();
  } else {
    all.face_scalars = {{"obstacle", {}}, {"frontier", {}}};
  }
  all.face_scalars.emplace_back("robot", std::move(robot));
  all.face_scalars.emplace_back("polytope", std::move(polytope));
  all.face_scalars.emplace_back("cluster", std::move(cluster_of_face));
  if (all.vertex_scalars.empty()) all.vertex_scalars = {{"obstacle", {}}};
  if (sfi && sfi->has_viewpoints) {
    MarkerElement vp{"viewpoint", "cluster", {230, 40, 200}, {}}, svp{"super_viewpoint", "id", {250, 220, 40}, {}};
    auto dir = [](const std::array<float, 3>& d) { return Vec3(d[0], d[1], d[2]).normalized(); };
    if (content.viewpoints)
      for (const auto& v : sfi->viewpoints) vp.markers.push_back({v.position, dir(v.direction), std::int32_t(v.cluster)});
    if (content.super_viewpoints)
      for (const auto& v : sfi->super_viewpoints) svp.markers.push_back({v.position, dir(v.direction), std::int32_t(v.id)});
    if (content.viewpoints) all.elements.push_back(std::move(vp));
    if (content.super_viewpoints) all.elements.push_back(std::move(svp));
  }
  return all;
}

void addPolyline(ExportMesh& m, const std::vector<Vec3>& points, Rgb colour, std::uint32_t robot) {
  for (std::size_t k = 0; k < points.size(); ++k) {
    const auto v = std::uint32_t(m.vertices.size());
    m.vertices.push_back(points[k]);
    m.vertex_colour.push_back(colour);
    for (auto& [name, values] : m.vertex_scalars) values.push_back(0.f);
    if (k == 0) continue;
    m.edges.push_back({v - 1, v});
    m.edge_colour.push_back(colour);
    m.edge_robot.push_back(float(robot));
  }
}

ExportMesh withMarkerArrows(const ExportMesh& m) {
  ExportMesh out = m;
  for (const auto& e : m.elements)
    for (const auto& mk : e.markers) {
      const Vec3 d = mk.direction.normalized();
      const Vec3 u = (std::abs(d.z()) < 0.9 ? d.cross(Vec3::UnitZ()) : d.cross(Vec3::UnitX())).normalized();
      const Vec3 v = d.cross(u);
      const auto base = std::uint32_t(out.vertices.size());
      const double r = 0.12, len = 0.6;
      out.vertices.push_back(mk.position + len * d);
      for (int k = 0; k < 4; ++k) {
        const double a = k * 1.5707963267948966;
        out.vertices.push_back(mk.position + r * (std::cos(a) * u + std::sin(a) * v));
      }
      for (int k = 0; k < 5; ++k) out.vertex_colour.push_back(e.colour);
      for (auto& [name, values] : out.vertex_scalars) values.insert(values.end(), 5, 0.f);
      for (std::uint32_t k = 0; k < 4; ++k) out.faces.push_back({base, base + 1 + k, base + 1 + (k + 1) % 4});
      out.faces.push_back({base + 1, base + 4, base + 3});
      out.faces.push_back({base + 1, base + 3, base + 2});
      for (int k = 0; k < 6; ++k) out.face_colour.push_back(e.colour);
      for (auto& [name, values] : out.face_scalars) values.insert(values.end(), 6, name == "cluster" ? -1.f : 0.f);
    }
  out.elements.clear();
  return out;
}

Bytes writePly(const ExportMesh& m, const std::string& comment) {
  std::string h = "ply\nformat binary_little_endian 1.0\n";
  if (!comment.empty()) h += "comment " + comment + "\n";
  h += "element vertex " + std::to_string(m.vertices.size()) +
       "\nproperty float x\nproperty float y\nproperty float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n";
  for (const auto& [name, v] : m.vertex_scalars) h += "property float scalar_" + name + "\n";
  h += "element face " + std::to_string(m.faces.size()) +
       "\nproperty list uchar int vertex_indices\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n";
  for (const auto& [name, v] : m.face_scalars) h += "property float scalar_" + name + "\n";
  if (!m.edges.empty())
    h += "element edge " + std::to_string(m.edges.size()) +
         "\nproperty int vertex1\nproperty int vertex2\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n"
         "property float scalar_robot\n";
  for (const auto& e : m.elements)
    h += "element " + e.element + " " + std::to_string(e.markers.size()) +
         "\nproperty float x\nproperty float y\nproperty float z\nproperty float nx\nproperty float ny\nproperty float nz\n"
         "property int " + e.id_name + "\n";
  h += "end_header\n";
  Bytes out(h.begin(), h.end());
  ByteWriter w(out);
  for (std::size_t i = 0; i < m.vertices.size(); ++i) {
    for (int a = 0; a < 3; ++a) w.put(float(m.vertices[i][a]));
    for (auto c : m.vertex_colour[i]) w.put(c);
    for (const auto& [name, v] : m.vertex_scalars) w.put(v[i]);
  }
  for (std::size_t i = 0; i < m.faces.size(); ++i) {
    w.put<std::uint8_t>(3);
    for (auto v : m.faces[i]) w.put(std::int32_t(v));
    for (auto c : m.face_colour[i]) w.put(c);
    for (const auto& [name, v] : m.face_scalars) w.put(v[i]);
  }
  for (std::size_t i = 0; i < m.edges.size(); ++i) {
    for (auto v : m.edges[i]) w.put(std::int32_t(v));
    for (auto c : m.edge_colour[i]) w.put(c);
    w.put(m.edge_robot[i]);
  }
  for (const auto& e : m.elements)
    for (const auto& mk : e.markers) {
      for (int a = 0; a < 3; ++a) w.put(float(mk.position[a]));
      for (int a = 0; a < 3; ++a) w.put(float(mk.direction[a]));
      w.put(mk.id);
    }
  return out;
}

}  // namespace mmm::exporter
