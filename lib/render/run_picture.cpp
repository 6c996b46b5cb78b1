#include "render/run_picture.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <memory>
#include <vector>

#include "core/error.hpp"
#include "render/canvas.hpp"

namespace mmm::render {

namespace {

using json = nlohmann::json;

// What the picture shows, read from run.json.
struct Scene {
  int width = 0, height = 0;  // cells
  double cell = 0.5, x0 = 0, y0 = 0;
  std::vector<std::string> rows;
  struct Robot {
    int id = 0;
    double distance = 0;
    std::vector<std::array<double, 2>> path;
  };
  std::vector<Robot> robots;
  struct Meeting {
    int id = 0;
    double time = 0, x = 0, y = 0;
    std::string kind;
  };
  std::vector<Meeting> meetings;
  double start_x = 0, start_y = 0;
  std::string title;
};

int robotOfChar(char c) {
  static const char* k = "123456789abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ#$%";
  const char* p = std::strchr(k, c);
  return p && c ? int(p - k) + 1 : 0;
}

Scene readScene(const json& run, const std::string& name) {
  auto field = [&](const json& j, const char* key, const std::string& where) -> const json& {
    if (!j.is_object() || !j.contains(key)) throw DataError(name, where + ": no \"" + key + "\"");
    return j.at(key);
  };
  auto number = [&](const json& j, const std::string& where) {
    if (!j.is_number() || !std::isfinite(j.get<double>())) throw DataError(name, where + ": not a finite number");
    return j.get<double>();
  };
  Scene s;
  try {
    const json& fp = field(run, "floor_plan", "run.json");
    s.cell = number(field(fp, "cell", "floor_plan"), "floor_plan.cell");
    s.width = int(number(field(fp, "width", "floor_plan"), "floor_plan.width"));
    s.height = int(number(field(fp, "height", "floor_plan"), "floor_plan.height"));
    const json& origin = field(fp, "origin", "floor_plan");
    if (!origin.is_array() || origin.size() != 2) throw DataError(name, "floor_plan.origin: expected [x, y]");
    s.x0 = number(origin[0], "floor_plan.origin[0]"), s.y0 = number(origin[1], "floor_plan.origin[1]");
    if (!(s.cell > 0) || s.width < 1 || s.height < 1 || s.width > 100000 || s.height > 100000 || double(s.width) * s.height > 1e8)
      throw DataError(name, "floor_plan: cell, width or height out of bounds");
    const json& rows = field(fp, "rows", "floor_plan");
    if (!rows.is_array() || rows.size() != std::size_t(s.height)) throw DataError(name, "floor_plan.rows: expected " + std::to_string(s.height) + " rows");
    for (std::size_t j = 0; j < rows.size(); ++j) {
      if (!rows[j].is_string() || rows[j].get<std::string>().size() != std::size_t(s.width))
        throw DataError(name, "floor_plan.rows[" + std::to_string(j) + "]: expected a string of " + std::to_string(s.width) + " characters");
      s.rows.push_back(rows[j].get<std::string>());
    }
    const json& robots = field(run, "robots", "run.json");
    if (!robots.is_array()) throw DataError(name, "robots: expected an array");
    for (std::size_t k = 0; k < robots.size(); ++k) {
      const std::string at = "robots[" + std::to_string(k) + "]";
      Scene::Robot r;
      r.id = int(number(field(robots[k], "id", at), at + ".id"));
      r.distance = number(field(robots[k], "distance", at), at + ".distance");
      const json& tr = field(robots[k], "trajectory", at);
      if (!tr.is_array()) throw DataError(name, at + ".trajectory: expected an array");
      for (std::size_t i = 0; i < tr.size(); ++i) {
        if (!tr[i].is_array() || tr[i].size() < 3) throw DataError(name, at + ".trajectory[" + std::to_string(i) + "]: expected [t, x, y, z]");
        r.path.push_back({number(tr[i][1], at + ".trajectory"), number(tr[i][2], at + ".trajectory")});
      }
      s.robots.push_back(std::move(r));
    }
    const json& start = field(field(run, "options", "run.json"), "start", "options");
    if (!start.is_array() || start.size() < 2) throw DataError(name, "options.start: expected [x, y, z]");
    s.start_x = number(start[0], "options.start"), s.start_y = number(start[1], "options.start");
    const json& meetings = field(run, "meetings", "run.json");
    for (std::size_t k = 0; k < meetings.size(); ++k) {
      const json& m = meetings[k];
      const std::string at = "meetings[" + std::to_string(k) + "]";
      Scene::Meeting e;
      e.id = int(number(field(m, "id", at), at + ".id"));
      e.time = number(field(m, "time", at), at + ".time");
      e.kind = field(m, "kind", at).is_string() ? m.at("kind").get<std::string>() : "";
      // Where they met: the host's position.
      const json& pos = field(m, "positions", at);
      const std::string host = std::to_string(int(number(field(m, "host", at), at + ".host")));
      if (!pos.is_object() || !pos.contains(host) || !pos[host].is_array() || pos[host].size() < 2)
        throw DataError(name, at + ".positions: no position of the host " + host);
      e.x = number(pos[host][0], at + ".positions"), e.y = number(pos[host][1], at + ".positions");
      s.meetings.push_back(e);
    }
    char t[200];
    const json& et = field(run, "exploration_time", "run.json");
    const std::string done = et.contains("99") && et["99"].is_number() ? std::to_string(int(std::lround(et["99"].get<double>()))) + " s to 99%"
                                                                         : "not finished";
    std::snprintf(t, sizeof t, "%s, %zu robots: %.1f%% in %.0f s (%s)", field(run, "method", "run.json").get<std::string>().c_str(),
                  s.robots.size(), 100 * number(field(run, "coverage", "run.json"), "coverage"), number(field(run, "time", "run.json"), "time"),
                  done.c_str());
    s.title = t;
  } catch (const json::exception& e) {
    throw DataError(name, std::string("unexpected run.json content: ") + e.what());
  }
  return s;
}

struct Layout {
  double scale = 1;      // pixels per metre
  double margin = 20;    // pixels around the plan
  double legend = 0;     // pixels below the plan for the legend
  int width = 0, height = 0;
};

Layout layoutOf(const Scene& s, const PictureOptions& o) {
  Layout l;
  const double w = s.width * s.cell, h = s.height * s.cell;
  l.scale = o.pixels_per_metre > 0 ? o.pixels_per_metre : double(std::clamp(o.longest_side, 100, 20000)) / std::max(w, h);
  l.scale = std::clamp(l.scale, 0.5, 200.0);
  l.legend = 40 + 20.0 * ((double(s.robots.size()) + 3) / 4);
  l.width = int(std::ceil(w * l.scale + 2 * l.margin));
  l.height = int(std::ceil(h * l.scale + 2 * l.margin + l.legend));
  if (double(l.width) * l.height > 1e8) throw UsageError("the picture would be larger than 100 megapixels: lower --pixels-per-metre");
  return l;
}

void draw(const Scene& s, const Layout& l, Canvas& c, const PictureOptions& o) {
  const double top = l.margin + s.height * s.cell * l.scale;
  auto X = [&](double x) { return l.margin + (x - s.x0) * l.scale; };
  auto Y = [&](double y) { return top - (y - s.y0) * l.scale; };
  c.rect(0, 0, l.width, l.height, kWhite);
  // The floor plan, a run of equal cells at a time.
  const double px = s.cell * l.scale;
  for (int j = 0; j < s.height; ++j) {
    const std::string& row = s.rows[std::size_t(j)];
    for (int i = 0; i < s.width;) {
      int k = i;
      while (k < s.width && row[std::size_t(k)] == row[std::size_t(i)]) ++k;
      const char ch = row[std::size_t(i)];
      const Rgb fill = ch == ' ' ? kWall : ch == '.' ? kUnknown : tint(robotColour(robotOfChar(ch)), 0.45);
      c.rect(l.margin + i * px, top - (j + 1) * px, (k - i) * px + 0.01, px + 0.01, fill);
      i = k;
    }
  }
  for (const auto& r : s.robots) {
    std::vector<std::array<double, 2>> p;
    for (const auto& q : r.path) p.push_back({X(q[0]), Y(q[1])});
    c.polyline(p, robotColour(r.id), std::max(1.5, 0.15 * l.scale));
  }
  c.rect(X(s.start_x) - 5, Y(s.start_y) - 5, 10, 10, kInk);
  for (const auto& m : s.meetings) {
    c.disc(X(m.x), Y(m.y), 6, kWhite, kInk);
    char label[48];
    std::snprintf(label, sizeof label, "M%d %lds", m.id, std::lround(m.time));
    if (o.meeting_labels) c.text(X(m.x) + 8, Y(m.y) - 6, label, 12, kInk);
  }
  // The legend: title, robots, scale bar.
  double y = top + l.margin;
  c.text(l.margin, y, s.title, 14, kInk);
  y += 22;
  for (std::size_t k = 0; k < s.robots.size(); ++k) {
    const double x = l.margin + double(k % 4) * 170;
    const double yy = y + double(k / 4) * 20;
    c.rect(x, yy, 14, 14, robotColour(s.robots[k].id));
    char label[48];
    std::snprintf(label, sizeof label, "R%d %ld m", s.robots[k].id, std::lround(s.robots[k].distance));
    c.text(x + 20, yy, label, 12, kInk);
  }
  scaleBar(c, l.width - l.margin, top + l.margin + 4, s.width * s.cell / 5, l.scale);
}

}  // namespace

Bytes renderRunSvg(const json& run, const std::string& name, const PictureOptions& o) {
  const Scene s = readScene(run, name);
  const Layout l = layoutOf(s, o);
  SvgCanvas c(l.width, l.height);
  draw(s, l, c, o);
  return c.finish();
}

Bytes renderRunPng(const json& run, const std::string& name, const PictureOptions& o) {
  const Scene s = readScene(run, name);
  const Layout l = layoutOf(s, o);
  RasterCanvas c(l.width, l.height);
  draw(s, l, c, o);
  return c.finish(name);
}

}  // namespace mmm::render
