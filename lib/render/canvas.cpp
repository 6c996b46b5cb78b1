#include "render/canvas.hpp"

#include <png.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

#include "core/error.hpp"

namespace mmm::render {

Rgb robotColour(int id) {
  static const Rgb k[10] = {{31, 119, 180}, {255, 127, 14}, {44, 160, 44},  {214, 39, 40},  {148, 103, 189},
                            {140, 86, 75},  {227, 119, 194}, {127, 127, 127}, {188, 189, 34}, {23, 190, 207}};
  return k[(std::max(id, 1) - 1) % 10];
}

Rgb tint(Rgb c, double keep) {
  auto f = [&](std::uint8_t v) { return std::uint8_t(std::lround(255 - (255 - v) * keep)); };
  return {f(c.r), f(c.g), f(c.b)};
}

std::string hex(Rgb c) {
  char b[8];
  std::snprintf(b, sizeof b, "#%02x%02x%02x", c.r, c.g, c.b);
  return b;
}

namespace {
std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.2f", v);
  return b;
}

// 5x7 glyphs (rows top down, bit 4 leftmost; the HD44780's shapes); characters without one draw as
// blanks.
const std::uint8_t* glyph(char c) {
  static const std::map<char, std::array<std::uint8_t, 7>> k = {
      {'0', {0x0E, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0E}}, {'1', {0x04, 0x0C, 0x04, 0x04, 0x04, 0x04, 0x0E}},
      {'2', {0x0E, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1F}}, {'3', {0x1F, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0E}},
      {'4', {0x02, 0x06, 0x0A, 0x12, 0x1F, 0x02, 0x02}}, {'5', {0x1F, 0x10, 0x1E, 0x01, 0x01, 0x11, 0x0E}},
      {'6', {0x06, 0x08, 0x10, 0x1E, 0x11, 0x11, 0x0E}}, {'7', {0x1F, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08}},
      {'8', {0x0E, 0x11, 0x11, 0x0E, 0x11, 0x11, 0x0E}}, {'9', {0x0E, 0x11, 0x11, 0x0F, 0x01, 0x02, 0x0C}},
      {'A', {0x0E, 0x11, 0x11, 0x1F, 0x11, 0x11, 0x11}}, {'B', {0x1E, 0x11, 0x11, 0x1E, 0x11, 0x11, 0x1E}},
      {'C', {0x0E, 0x11, 0x10, 0x10, 0x10, 0x11, 0x0E}}, {'D', {0x1C, 0x12, 0x11, 0x11, 0x11, 0x12, 0x1C}},
      {'E', {0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x1F}}, {'F', {0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x10}},
      {'G', {0x0E, 0x11, 0x10, 0x17, 0x11, 0x11, 0x0F}}, {'H', {0x11, 0x11, 0x11, 0x1F, 0x11, 0x11, 0x11}},
      {'I', {0x0E, 0x04, 0x04, 0x04, 0x04, 0x04, 0x0E}}, {'J', {0x07, 0x02, 0x02, 0x02, 0x02, 0x12, 0x0C}},
      {'K', {0x11, 0x12, 0x14, 0x18, 0x14, 0x12, 0x11}}, {'L', {0x10, 0x10, 0x10, 0x10, 0x10, 0x10, 0x1F}},
      {'M', {0x11, 0x1B, 0x15, 0x15, 0x11, 0x11, 0x11}}, {'N', {0x11, 0x11, 0x19, 0x15, 0x13, 0x11, 0x11}},
      {'O', {0x0E, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E}}, {'P', {0x1E, 0x11, 0x11, 0x1E, 0x10, 0x10, 0x10}},
      {'Q', {0x0E, 0x11, 0x11, 0x11, 0x15, 0x12, 0x0D}}, {'R', {0x1E, 0x11, 0x11, 0x1E, 0x14, 0x12, 0x11}},
      {'S', {0x0F, 0x10, 0x10, 0x0E, 0x01, 0x01, 0x1E}}, {'T', {0x1F, 0x04, 0x04, 0x04, 0x04, 0x04, 0x04}},
      {'U', {0x11, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E}}, {'V', {0x11, 0x11, 0x11, 0x11, 0x11, 0x0A, 0x04}},
      {'W', {0x11, 0x11, 0x11, 0x15, 0x15, 0x15, 0x0A}}, {'X', {0x11, 0x11, 0x0A, 0x04, 0x0A, 0x11, 0x11}},
      {'Y', {0x11, 0x11, 0x11, 0x0A, 0x04, 0x04, 0x04}}, {'Z', {0x1F, 0x01, 0x02, 0x04, 0x08, 0x10, 0x1F}},
      {'a', {0x00, 0x00, 0x0E, 0x01, 0x0F, 0x11, 0x0F}}, {'b', {0x10, 0x10, 0x16, 0x19, 0x11, 0x11, 0x1E}},
      {'c', {0x00, 0x00, 0x0E, 0x10, 0x10, 0x11, 0x0E}}, {'d', {0x01, 0x01, 0x0D, 0x13, 0x11, 0x11, 0x0F}},
      {'e', {0x00, 0x00, 0x0E, 0x11, 0x1F, 0x10, 0x0E}}, {'f', {0x06, 0x09, 0x08, 0x1C, 0x08, 0x08, 0x08}},
      {'g', {0x00, 0x0F, 0x11, 0x11, 0x0F, 0x01, 0x0E}}, {'h', {0x10, 0x10, 0x16, 0x19, 0x11, 0x11, 0x11}},
      {'i', {0x04, 0x00, 0x0C, 0x04, 0x04, 0x04, 0x0E}}, {'j', {0x02, 0x00, 0x06, 0x02, 0x02, 0x12, 0x0C}},
      {'k', {0x10, 0x10, 0x12, 0x14, 0x18, 0x14, 0x12}}, {'l', {0x0C, 0x04, 0x04, 0x04, 0x04, 0x04, 0x0E}},
      {'m', {0x00, 0x00, 0x1A, 0x15, 0x15, 0x11, 0x11}}, {'n', {0x00, 0x00, 0x16, 0x19, 0x11, 0x11, 0x11}},
      {'o', {0x00, 0x00, 0x0E, 0x11, 0x11, 0x11, 0x0E}}, {'p', {0x00, 0x00, 0x1E, 0x11, 0x1E, 0x10, 0x10}},
      {'q', {0x00, 0x00, 0x0D, 0x13, 0x0F, 0x01, 0x01}}, {'r', {0x00, 0x00, 0x16, 0x19, 0x10, 0x10, 0x10}},
      {'s', {0x00, 0x00, 0x0E, 0x10, 0x0E, 0x01, 0x1E}}, {'t', {0x08, 0x08, 0x1C, 0x08, 0x08, 0x09, 0x06}},
      {'u', {0x00, 0x00, 0x11, 0x11, 0x11, 0x13, 0x0D}}, {'v', {0x00, 0x00, 0x11, 0x11, 0x11, 0x0A, 0x04}},
      {'w', {0x00, 0x00, 0x11, 0x11, 0x15, 0x15, 0x0A}}, {'x', {0x00, 0x00, 0x11, 0x0A, 0x04, 0x0A, 0x11}},
      {'y', {0x00, 0x00, 0x11, 0x11, 0x0F, 0x01, 0x0E}}, {'z', {0x00, 0x00, 0x1F, 0x02, 0x04, 0x08, 0x1F}},
      {'+', {0x00, 0x04, 0x04, 0x1F, 0x04, 0x04, 0x00}}, {'=', {0x00, 0x00, 0x1F, 0x00, 0x1F, 0x00, 0x00}},
      {'^', {0x04, 0x0A, 0x11, 0x00, 0x00, 0x00, 0x00}}, {'_', {0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x1F}},
      {'\'', {0x0C, 0x04, 0x08, 0x00, 0x00, 0x00, 0x00}},
      {'%', {0x18, 0x19, 0x02, 0x04, 0x08, 0x13, 0x03}}, {'.', {0x00, 0x00, 0x00, 0x00, 0x00, 0x0C, 0x0C}},
      {':', {0x00, 0x0C, 0x0C, 0x00, 0x0C, 0x0C, 0x00}}, {',', {0x00, 0x00, 0x00, 0x00, 0x0C, 0x04, 0x08}},
      {'-', {0x00, 0x00, 0x00, 0x1F, 0x00, 0x00, 0x00}}, {'/', {0x01, 0x01, 0x02, 0x04, 0x08, 0x10, 0x10}},
      {'(', {0x02, 0x04, 0x08, 0x08, 0x08, 0x04, 0x02}}, {')', {0x08, 0x04, 0x02, 0x02, 0x02, 0x04, 0x08}}};
  const auto it = k.find(c);
  return it == k.end() ? nullptr : it->second.data();
}
}  // namespace

SvgCanvas::SvgCanvas(int w, int h) {
  out_ = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + std::to_string(w) +
         "\" height=\"" + std::to_string(h) + "\" viewBox=\"0 0 " + std::to_string(w) + " " + std::to_string(h) +
         "\" font-family=\"sans-serif\">\n";
}
void SvgCanvas::rect(double x, double y, double w, double h, Rgb fill) {
  out_ += "<rect x=\"" + num(x) + "\" y=\"" + num(y) + "\" width=\"" + num(w) + "\" height=\"" + num(h) + "\" fill=\"" + hex(fill) + "\"/>\n";
}
void SvgCanvas::triangle(const Point2& a, const Point2& b, const Point2& c, Rgb fill, double outline) {
  out_ += "<polygon points=\"" + num(a[0]) + "," + num(a[1]) + " " + num(b[0]) + "," + num(b[1]) + " " + num(c[0]) + "," + num(c[1]) +
          "\" fill=\"" + hex(fill) + "\"";
  if (outline > 0) out_ += " stroke=\"" + hex(fill) + "\" stroke-width=\"" + num(outline) + "\" stroke-linejoin=\"round\"";
  out_ += "/>\n";
}
void SvgCanvas::polyline(const std::vector<Point2>& p, Rgb colour, double width) {
  if (p.size() < 2) return;
  out_ += "<polyline fill=\"none\" stroke=\"" + hex(colour) + "\" stroke-width=\"" + num(width) + "\" stroke-linejoin=\"round\" points=\"";
  for (const auto& q : p) out_ += num(q[0]) + "," + num(q[1]) + " ";
  out_ += "\"/>\n";
}
void SvgCanvas::disc(double x, double y, double r, Rgb fill, Rgb ring) {
  out_ += "<circle cx=\"" + num(x) + "\" cy=\"" + num(y) + "\" r=\"" + num(r) + "\" fill=\"" + hex(fill) + "\" stroke=\"" + hex(ring) +
          "\" stroke-width=\"1.5\"/>\n";
}
void SvgCanvas::text(double x, double y, const std::string& s, double size, Rgb colour) {
  std::string e;
  for (char c : s) e += c == '<' ? "&lt;" : c == '>' ? "&gt;" : c == '&' ? "&amp;" : std::string(1, c);
  out_ += "<text x=\"" + num(x) + "\" y=\"" + num(y + size * 0.8) + "\" font-size=\"" + num(size) + "\" fill=\"" + hex(colour) + "\">" + e +
          "</text>\n";
}
Bytes SvgCanvas::finish() {
  out_ += "</svg>\n";
  return Bytes(out_.begin(), out_.end());
}

RasterCanvas::RasterCanvas(int w, int h) : w_(w), h_(h), px_(std::size_t(w) * std::size_t(h), kWhite) {}
void RasterCanvas::rect(double x, double y, double w, double h, Rgb fill) {
  const int x0 = std::max(0, int(std::floor(x))), y0 = std::max(0, int(std::floor(y)));
  const int x1 = std::min(w_, int(std::ceil(x + w))), y1 = std::min(h_, int(std::ceil(y + h)));
  for (int j = y0; j < y1; ++j)
    for (int i = x0; i < x1; ++i) px_[std::size_t(j) * std::size_t(w_) + std::size_t(i)] = fill;
}
void RasterCanvas::triangle(const Point2& a, const Point2& b, const Point2& c, Rgb fill, double outline) {
  if (outline > 0) polyline({a, b, c, a}, fill, outline);
  // Pixel centres inside the triangle (either winding), by edge functions over its bounding box.
  const double area = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
  if (!std::isfinite(area)) return;
  const int x0 = std::max(0, int(std::floor(std::min({a[0], b[0], c[0]})))), x1 = std::min(w_ - 1, int(std::ceil(std::max({a[0], b[0], c[0]}))));
  const int y0 = std::max(0, int(std::floor(std::min({a[1], b[1], c[1]})))), y1 = std::min(h_ - 1, int(std::ceil(std::max({a[1], b[1], c[1]}))));
  const double sgn = area < 0 ? -1 : 1;
  auto edge = [&](const Point2& p, const Point2& q, double x, double y) { return sgn * ((q[0] - p[0]) * (y - p[1]) - (q[1] - p[1]) * (x - p[0])); };
  for (int j = y0; j <= y1; ++j)
    for (int i = x0; i <= x1; ++i) {
      const double x = i + 0.5, y = j + 0.5;
      if (edge(a, b, x, y) >= 0 && edge(b, c, x, y) >= 0 && edge(c, a, x, y) >= 0)
        px_[std::size_t(j) * std::size_t(w_) + std::size_t(i)] = fill;
    }
}
void RasterCanvas::polyline(const std::vector<Point2>& p, Rgb colour, double width) {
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
void RasterCanvas::disc(double x, double y, double r, Rgb fill, Rgb ring) {
  for (int j = std::max(0, int(y - r - 2)); j <= std::min(h_ - 1, int(y + r + 2)); ++j)
    for (int i = std::max(0, int(x - r - 2)); i <= std::min(w_ - 1, int(x + r + 2)); ++i) {
      const double d = std::hypot(i + 0.5 - x, j + 0.5 - y);
      if (d <= r) px_[std::size_t(j) * std::size_t(w_) + std::size_t(i)] = d > r - 1.5 ? ring : fill;
    }
}
void RasterCanvas::text(double x, double y, const std::string& s, double size, Rgb colour) {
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
Bytes RasterCanvas::finish(const std::string& name) const {
  Bytes out;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!png || !info) throw Error(ExitCode::software, name + ": libpng could not start");
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    throw Error(ExitCode::software, name + ": libpng failed to encode the picture");
  }
  png_set_write_fn(
      png, &out,
      [](png_structp p, png_bytep data, png_size_t n) {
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

void scaleBar(Canvas& c, double right, double y, double want_metres, double scale) {
  const double decade = std::pow(10.0, std::floor(std::log10(std::max(want_metres, 1e-3))));
  double bar = decade;
  for (double f : {2.0, 5.0})
    if (decade * f <= want_metres) bar = decade * f;
  const double x = right - bar * scale;
  c.rect(x, y, bar * scale, 4, kInk);
  char label[32];
  std::snprintf(label, sizeof label, "%g m", bar);
  c.text(x, y + 8, label, 12, kInk);
}

}  // namespace mmm::render
