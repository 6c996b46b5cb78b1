#include "render/mesh_picture.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>

#include "core/error.hpp"
#include "render/canvas.hpp"

namespace mmm::render {
namespace {

constexpr Rgb kViewpoint{230, 40, 200}, kSuperViewpoint{250, 220, 40};

// Robots in mmm-export's colours (none of them the frontier orange, unlike the run pictures' palette).
Rgb robotRgb(int id) {
  const auto c = exporter::robotColour(std::uint32_t(id));
  return {c[0], c[1], c[2]};
}

const std::vector<float>* scalars(const std::vector<std::pair<std::string, std::vector<float>>>& all, const char* name) {
  for (const auto& [n, v] : all)
    if (n == name) return &v;
  return nullptr;
}

// What the legend lists, laid out in rows across `width` pixels.
struct LegendEntry {
  Rgb fill;
  bool disc = false;
  std::string label;
  double x = 0;
  int row = 0;
};
std::vector<LegendEntry> legendOf(const exporter::ExportMesh& m, double width, double margin) {
  std::set<int> robots;
  if (const auto* r = scalars(m.face_scalars, "robot"))
    for (float v : *r) robots.insert(int(v));
  for (float v : m.edge_robot) robots.insert(int(v));
  std::vector<LegendEntry> out;
  for (int r : robots) {
    char label[24];
    std::snprintf(label, sizeof label, "R%d", r);
    out.push_back({robotRgb(r), false, label});
  }
  if (const auto* f = scalars(m.face_scalars, "frontier"); f && std::find(f->begin(), f->end(), 1.f) != f->end()) {
    bool by_cluster = false;  // mmm-export colours clustered frontiers by cluster
    for (std::size_t i = 0; i < f->size(); ++i) by_cluster |= (*f)[i] != 0 && m.face_colour[i] != exporter::Rgb{kFrontier.r, kFrontier.g, kFrontier.b};
    out.push_back({kFrontier, false, by_cluster ? "FRONTIER (A COLOUR A CLUSTER)" : "FRONTIER"});
  }
  std::set<std::string> kinds;
  for (const auto& e : m.elements)
    if (!e.markers.empty()) kinds.insert(e.element);
  if (kinds.count("viewpoint")) out.push_back({kViewpoint, true, "VIEWPOINT"});
  if (kinds.count("super_viewpoint")) out.push_back({kSuperViewpoint, true, "SUPER VIEWPOINT"});
  if (kinds.count("rendezvous")) out.push_back({kWhite, true, "RENDEZVOUS"});
  double x = margin;
  int row = 0;
  for (auto& e : out) {
    const double w = 36 + 12.0 * double(e.label.size());  // swatch, gap, 12 px a letter in the PNG font
    if (x > margin && x + w > width - margin) x = margin, ++row;
    e.x = x, e.row = row;
    x += w;
  }
  return out;
}

struct Frame {
  double x0 = 0, y0 = 0, x1 = 0, y1 = 0;  // metres, in the view's plane
  double scale = 1, margin = 24, legend = 0;
  int width = 0, height = 0;
  View view = View::top;
  Point2 project(const Vec3& p) const {  // pixels
    const double u = p.x(), v = view == View::top ? p.y() : p.z();
    return {margin + (u - x0) * scale, margin + (y1 - v) * scale};
  }
};

Frame frameOf(const exporter::ExportMesh& m, const std::string& name, const MeshPictureOptions& o) {
  Frame f;
  f.view = o.view;
  f.x0 = f.y0 = 1e300;
  f.x1 = f.y1 = -1e300;
  auto take = [&](const Vec3& p) {
    const double u = p.x(), v = o.view == View::top ? p.y() : p.z();
    if (!std::isfinite(u) || !std::isfinite(v)) return;
    f.x0 = std::min(f.x0, u), f.x1 = std::max(f.x1, u), f.y0 = std::min(f.y0, v), f.y1 = std::max(f.y1, v);
  };
  std::vector<char> used(m.vertices.size(), 0);
  for (const auto& t : m.faces)
    for (auto v : t) used[v] = 1;
  for (const auto& e : m.edges)
    for (auto v : e) used[v] = 1;
  for (std::size_t i = 0; i < m.vertices.size(); ++i)
    if (used[i]) take(m.vertices[i]);
  for (const auto& e : m.elements)
    for (const auto& mk : e.markers) take(mk.position);
  if (f.x0 > f.x1) throw DataError(name, "nothing to draw: no facets, routes or markers");
  const double pad = 1.0;  // metres around what is drawn
  f.x0 -= pad, f.y0 -= pad, f.x1 += pad, f.y1 += pad;
  const double w = f.x1 - f.x0, h = f.y1 - f.y0;
  f.scale = o.pixels_per_metre > 0 ? o.pixels_per_metre : double(std::clamp(o.longest_side, 100, 20000)) / std::max(w, h);
  f.scale = std::clamp(f.scale, 0.5, 200.0);
  f.width = int(std::ceil(std::max(w * f.scale, 600.0) + 2 * f.margin));
  const auto legend = legendOf(m, f.width, f.margin);
  // Title, view, the entries' rows, the scale bar.
  f.legend = 40 + 20.0 * double(legend.empty() ? 0 : legend.back().row + 1) + 30;
  f.height = int(std::ceil(h * f.scale + 2 * f.margin + f.legend));
  if (double(f.width) * f.height > 1e8) throw UsageError("the picture would be larger than 100 megapixels: lower --pixels-per-metre");
  return f;
}

void draw(const exporter::ExportMesh& m, const Frame& f, Canvas& c, const MeshPictureOptions& o) {
  c.rect(0, 0, f.width, f.height, kWhite);
  const auto* robot = scalars(m.face_scalars, "robot");
  const auto* frontier = scalars(m.face_scalars, "frontier");
  const auto* obstacle = scalars(m.face_scalars, "obstacle");
  const Vec3 towards = f.view == View::top ? Vec3::UnitZ() : Vec3::UnitY();
  auto robotOf = [&](std::size_t face) { return robot ? int((*robot)[face]) : 1; };
  // Layers, each over the one before: the free space every facet bounds; the obstacle surfaces
  // seen edge-on (walls from above, floors from the side: outlines, where a face-on floor would
  // hide everything under it); the live frontiers.
  for (int layer = 0; layer < 3; ++layer)
    for (std::size_t i = 0; i < m.faces.size(); ++i) {
      const auto& t = m.faces[i];
      const bool is_frontier = frontier && (*frontier)[i] != 0, is_obstacle = obstacle && (*obstacle)[i] != 0;
      if (layer == 1) {
        if (!is_obstacle || is_frontier) continue;
        const Vec3 n = (m.vertices[t[1]] - m.vertices[t[0]]).cross(m.vertices[t[2]] - m.vertices[t[0]]);
        if (!(std::abs(n.normalized().dot(towards)) < 0.5)) continue;
      }
      if (layer == 2 && !is_frontier) continue;
      const Rgb fill = layer == 2 ? Rgb{m.face_colour[i][0], m.face_colour[i][1], m.face_colour[i][2]}
                                  : tint(robotRgb(robotOf(i)), layer == 0 ? 0.3 : 0.9);
      c.triangle(f.project(m.vertices[t[0]]), f.project(m.vertices[t[1]]), f.project(m.vertices[t[2]]), fill, layer == 0 ? 0 : 1.5);
    }
  // Routes: consecutive edges of one robot joined into polylines.
  for (std::size_t k = 0; k < m.edges.size();) {
    const int r = int(m.edge_robot[k]);
    std::vector<Point2> line{f.project(m.vertices[m.edges[k][0]])};
    std::size_t j = k;
    while (j < m.edges.size() && int(m.edge_robot[j]) == r && (j == k || m.edges[j][0] == m.edges[j - 1][1])) {
      line.push_back(f.project(m.vertices[m.edges[j][1]]));
      ++j;
    }
    c.polyline(line, robotRgb(r), std::max(2.0, 0.12 * f.scale));
    k = j;
  }
  for (const auto& e : m.elements)
    for (const auto& mk : e.markers) {
      const Point2 p = f.project(mk.position);
      if (e.element == "viewpoint") {
        c.disc(p[0], p[1], 3, kViewpoint, kViewpoint);
      } else if (e.element == "super_viewpoint") {
        c.disc(p[0], p[1], 5, kSuperViewpoint, kInk);
      } else if (e.element == "rendezvous") {
        c.disc(p[0], p[1], 7, kWhite, kInk);
        char label[48];
        // M<super viewpoint> (a route does not name it: id -1) and the meeting's time when known.
        std::string id = mk.id >= 0 ? std::to_string(mk.id) : "";
        if (o.meeting_time >= 0) std::snprintf(label, sizeof label, "M%s %lds", id.c_str(), std::lround(o.meeting_time));
        else std::snprintf(label, sizeof label, "M%s", id.c_str());
        c.text(p[0] + 9, p[1] - 6, label, 12, kInk);
      }
    }
  // The legend: title, view, what the colours and marks mean, a scale bar.
  double y = f.margin + (f.y1 - f.y0) * f.scale + f.margin / 2;
  c.text(f.margin, y, o.title, 14, kInk);
  c.text(f.margin, y + 20, o.view == View::top ? "TOP VIEW (X-Y)" : "SIDE VIEW (X-Z)", 12, kInk);
  y += 40;
  const auto legend = legendOf(m, f.width, f.margin);
  for (const auto& e : legend) {
    const double yy = y + 20.0 * e.row;
    if (e.disc) c.disc(e.x + 7, yy + 7, 5, e.fill, kInk);
    else c.rect(e.x, yy, 14, 14, e.fill);
    c.text(e.x + 20, yy, e.label, 12, kInk);
  }
  y += 20.0 * double(legend.empty() ? 0 : legend.back().row + 1) + 4;
  scaleBar(c, f.margin + (f.x1 - f.x0) * f.scale / 5, y, (f.x1 - f.x0) / 5, f.scale);
}

}  // namespace

Bytes renderMeshSvg(const exporter::ExportMesh& m, const std::string& name, const MeshPictureOptions& o) {
  const Frame f = frameOf(m, name, o);
  SvgCanvas c(f.width, f.height);
  draw(m, f, c, o);
  return c.finish();
}

Bytes renderMeshPng(const exporter::ExportMesh& m, const std::string& name, const MeshPictureOptions& o) {
  const Frame f = frameOf(m, name, o);
  RasterCanvas c(f.width, f.height);
  draw(m, f, c, o);
  return c.finish(name);
}

}  // namespace mmm::render
