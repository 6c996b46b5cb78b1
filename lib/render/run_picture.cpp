#include "render/run_picture.hpp"

#include <png.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <memory>
#include <vector>

#include "core/error.hpp"

namespace mmm::render {

namespace {

using json = nlohmann::json;

struct Rgb {
  std::uint8_t r = 0, g = 0, b = 0;
};

// Tableau 10: one colour a robot (repeating after ten).
Rgb robotColour(int id) {
  static const Rgb k[10] = {{31, 119, 180}, {255, 127, 14}, {44, 160, 44},  {214, 39, 40},  {148, 103, 189},
                            {140, 86, 75},  {227, 119, 194}, {127, 127, 127}, {188, 189, 34}, {23, 190, 207}};
  return k[(std::max(id, 1) - 1) % 10];
}
Rgb tint(Rgb c, double keep) {  // toward white: the explored area under the darker trajectories
  auto f = [&](std::uint8_t v) { return std::uint8_t(std::lround(255 - (255 - v) * keep)); };
  return {f(c.r), f(c.g), f(c.b)};
}
const Rgb kWall{70, 70, 70}, kUnknown{222, 222, 222}, kInk{20, 20, 20}, kWhite{255, 255, 255};

std::string hex(Rgb c) {
  char b[8];
  std::snprintf(b, sizeof b, "#%02x%02x%02x", c.r, c.g, c.b);
  return b;
}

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

// The drawing, in pixels (y down); the two outputs implement it.
class Canvas {
 public:
  virtual ~Canvas() = default;
  virtual void rect(double x, double y, double w, double h, Rgb fill) = 0;
  virtual void polyline(const std::vector<std::array<double, 2>>& p, Rgb colour, double width) = 0;
  virtual void disc(double x, double y, double r, Rgb fill, Rgb ring) = 0;
  virtual void text(double x, double y, const std::string& s, double size, Rgb colour) = 0;
};

class SvgCanvas : public Canvas {
 public:
  SvgCanvas(int w, int h) {
    out_ = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + std::to_string(w) +
           "\" height=\"" + std::to_string(h) + "\" viewBox=\"0 0 " + std::to_string(w) + " " + std::to_string(h) +
           "\" font-family=\"sans-serif\">\n";
  }
  void rect(double x, double y, double w, double h, Rgb fill) override {
    out_ += "<rect x=\"" + n(x) + "\" y=\"" + n(y) + "\" width=\"" + n(w) + "\" height=\"" + n(h) + "\" fill=\"" + hex(fill) + "\"/>\n";
  }
  void polyline(const std::vector<std::array<double, 2>>& p, Rgb colour, double width) override {
    if (p.size() < 2) return;
    out_ += "<polyline fill=\"none\" stroke=\"" + hex(colour) + "\" stroke-width=\"" + n(width) + "\" stroke-linejoin=\"round\" points=\"";
    for (const auto& q : p) out_ += n(q[0]) + "," + n(q[1]) + " ";
    out_ += "\"/>\n";
  }
  void disc(double x, double y, double r, Rgb fill, Rgb ring) override {
    out_ += "<circle cx=\"" + n(x) + "\" cy=\"" + n(y) + "\" r=\"" + n(r) + "\" fill=\"" + hex(fill) + "\" stroke=\"" + hex(ring) +
            "\" stroke-width=\"1.5\"/>\n";
  }
  void text(double x, double y, const std::string& s, double size, Rgb colour) override {
    std::string e;
    for (char c : s) e += c == '<' ? "&lt;" : c == '>' ? "&gt;" : c == '&' ? "&amp;" : std::string(1, c);
    out_ += "<text x=\"" + n(x) + "\" y=\"" + n(y + size * 0.8) + "\" font-size=\"" + n(size) + "\" fill=\"" + hex(colour) + "\">" + e + "</text>\n";
  }
  Bytes finish() {
    out_ += "</svg>\n";
    return Bytes(out_.begin(), out_.end());
  }

 private:
  static std::string n(double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%.2f", v);
    return b;
  }
  std::string out_;
};

// 5x7 glyphs (rows top down, bit 4 leftmost) for what the PNG's labels use; others draw as blanks.
const std::uint8_t* glyph(char c) {
  static const std::map<char, std::array<std::uint8_t, 7>> k = {
      {'0', {0x0E, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0E}}, {'1', {0x04, 0x0C, 0x04, 0x04, 0x04, 0x04, 0x0E}},
      {'2', {0x0E, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1F}}, {'3', {0x1F, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0E}},
      {'4', {0x02, 0x06, 0x0A, 0x12, 0x1F, 0x02, 0x02}}, {'5', {0x1F, 0x10, 0x1E, 0x01, 0x01, 0x11, 0x0E}},
      {'6', {0x06, 0x08, 0x10, 0x1E, 0x11, 0x11, 0x0E}}, {'7', {0x1F, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08}},
      {'8', {0x0E, 0x11, 0x11, 0x0E, 0x11, 0x11, 0x0E}}, {'9', {0x0E, 0x11, 0x11, 0x0F, 0x01, 0x02, 0x0C}},
      {'M', {0x11, 0x1B, 0x15, 0x15, 0x11, 0x11, 0x11}}, {'R', {0x1E, 0x11, 0x11, 0x1E, 0x14, 0x12, 0x11}},
      {'s', {0x00, 0x00, 0x0E, 0x10, 0x0E, 0x01, 0x1E}}, {'m', {0x00, 0x00, 0x1A, 0x15, 0x15, 0x11, 0x11}},
      {'%', {0x18, 0x19, 0x02, 0x04, 0x08, 0x13, 0x03}}, {'.', {0x00, 0x00, 0x00, 0x00, 0x00, 0x0C, 0x0C}},
      {':', {0x00, 0x0C, 0x0C, 0x00, 0x0C, 0x0C, 0x00}}, {',', {0x00, 0x00, 0x00, 0x00, 0x0C, 0x04, 0x08}},
      {'-', {0x00, 0x00, 0x00, 0x1F, 0x00, 0x00, 0x00}}};
  const auto it = k.find(c);
  return it == k.end() ? nullptr : it->second.data();
}

class RasterCanvas : public Canvas {
 public:
  RasterCanvas(int w, int h) : w_(w), h_(h), px_(std::size_t(w) * std::size_t(h), kWhite) {}
  void rect(double x, double y, double w, double h, Rgb fill) override {
    const int x0 = std::max(0, int(std::floor(x))), y0 = std::max(0, int(std::floor(y)));
    const int x1 = std::min(w_, int(std::ceil(x + w))), y1 = std::min(h_, int(std::ceil(y + h)));
    for (int j = y0; j < y1; ++j)
      for (int i = x0; i < x1; ++i) px_[std::size_t(j) * std::size_t(w_) + std::size_t(i)] = fill;
  }
  void polyline(const std::vector<std::array<double, 2>>& p, Rgb colour, double width) override {
    const double r = width / 2;
    for (std::size_t k = 1; k < p.size(); ++k) {
      const double ax = p[k - 1][0], ay = p[k - 1][1], bx = p[k][0], by = p[k][1];
      const int x0 = std::max(0, int(std::floor(std::min(ax, bx) - r))), x1 = std::min(w_ - 1, int(std::ceil(std::max(ax, bx) + r)));
      const int y0 = std::max(0, int(std::floor(std::min(ay, by) - r))), y1 = std::min(h_ - 1, int(std::ceil(std::max(ay, by) + r)));
      const double dx = bx - ax, dy = by - ay, len2 = dx * dx + dy * dy;
      for (int j = y0; j <= y1; ++j)
        for (int i = x0; i <= x1; ++i) {
          const double px = i + 0.5 - ax, py = j + 0.5 - ay;
          const double t = len2 > 0 ? std::clamp((px * dx + py * dy) / len2, 0.0, 1.0) : 0.0;
          const double ex = px - t * dx, ey = py - t * dy;
          if (ex * ex + ey * ey <= r * r) px_[std::size_t(j) * std::size_t(w_) + std::size_t(i)] = colour;
        }
    }
  }
  void disc(double x, double y, double r, Rgb fill, Rgb ring) override {
    for (int j = std::max(0, int(y - r - 2)); j <= std::min(h_ - 1, int(y + r + 2)); ++j)
      for (int i = std::max(0, int(x - r - 2)); i <= std::min(w_ - 1, int(x + r + 2)); ++i) {
        const double d = std::hypot(i + 0.5 - x, j + 0.5 - y);
        if (d <= r) px_[std::size_t(j) * std::size_t(w_) + std::size_t(i)] = d > r - 1.5 ? ring : fill;
      }
  }
  void text(double x, double y, const std::string& s, double size, Rgb colour) override {
    const int scale = std::max(1, int(std::lround(size / 8)));
    int cx = int(x);
    for (char c : s) {
      if (const std::uint8_t* g = glyph(c))
        for (int row = 0; row < 7; ++row)
          for (int col = 0; col < 5; ++col)
            if (g[row] & (0x10 >> col)) rect(cx + col * scale, int(y) + row * scale, scale, scale, colour);
      cx += 6 * scale;
    }
  }
  Bytes finish(const std::string& name) const {
    Bytes out;
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
    png_infop info = png ? png_create_info_struct(png) : nullptr;
    if (!png || !info) throw Error(ExitCode::software, name + ": libpng could not start");
    if (setjmp(png_jmpbuf(png))) {
      png_destroy_write_struct(&png, &info);
      throw Error(ExitCode::software, name + ": libpng failed to encode the picture");
    }
    png_set_write_fn(
        png, &out, [](png_structp p, png_bytep data, png_size_t n) {
          auto* o = static_cast<Bytes*>(png_get_io_ptr(p));
          o->insert(o->end(), data, data + n);
        },
        nullptr);
    png_set_IHDR(png, info, png_uint_32(w_), png_uint_32(h_), 8, PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
                 PNG_FILTER_TYPE_DEFAULT);
    png_write_info(png, info);
    std::vector<std::uint8_t> row(std::size_t(w_) * 3);
    for (int j = 0; j < h_; ++j) {
      for (int i = 0; i < w_; ++i) {
        const Rgb c = px_[std::size_t(j) * std::size_t(w_) + std::size_t(i)];
        row[std::size_t(i) * 3] = c.r, row[std::size_t(i) * 3 + 1] = c.g, row[std::size_t(i) * 3 + 2] = c.b;
      }
      png_write_row(png, row.data());
    }
    png_write_end(png, nullptr);
    png_destroy_write_struct(&png, &info);
    return out;
  }

 private:
  int w_, h_;
  std::vector<Rgb> px_;
};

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
  // A bar of a round length near a fifth of the plan's width.
  const double want = s.width * s.cell / 5;
  double bar = std::pow(10.0, std::floor(std::log10(std::max(want, 1e-3))));
  for (double f : {2.0, 5.0})
    if (bar * f <= want) bar = std::pow(10.0, std::floor(std::log10(std::max(want, 1e-3)))) * f;
  const double bx = l.width - l.margin - bar * l.scale;
  c.rect(bx, top + l.margin + 4, bar * l.scale, 4, kInk);
  char label[32];
  std::snprintf(label, sizeof label, "%g m", bar);
  c.text(bx, top + l.margin + 12, label, 12, kInk);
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
