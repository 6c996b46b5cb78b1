#pragma once
// The drawing surface of mmm-render's pictures (internal to lib/render): one drawing, two outputs,
// SVG (text, every label) and PNG (libpng; labels in a built-in 5x7 pixel font of digits, capitals
// and a few signs). Coordinates in pixels, y down.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/bytes.hpp"

namespace mmm::render {

struct Rgb {
  std::uint8_t r = 0, g = 0, b = 0;
};

// Tableau 10: one colour a robot (ids from 1, repeating after ten).
Rgb robotColour(int id);
// `c` toward white, keeping `keep` of its depth: areas under the darker lines drawn on them.
Rgb tint(Rgb c, double keep);
inline constexpr Rgb kWall{70, 70, 70}, kUnknown{222, 222, 222}, kInk{20, 20, 20}, kWhite{255, 255, 255};
inline constexpr Rgb kFrontier{235, 130, 35};  // as in mmm-export's meshes
std::string hex(Rgb c);


using Point2 = std::array<double, 2>;

class Canvas {
 public:
  virtual ~Canvas() = default;
  virtual void rect(double x, double y, double w, double h, Rgb fill) = 0;
  // Filled; with `outline` > 0 also its edges, that many pixels wide, in the same colour (so that a
  // triangle seen edge-on still shows as a line).
  virtual void triangle(const Point2& a, const Point2& b, const Point2& c, Rgb fill, double outline = 0) = 0;
  virtual void polyline(const std::vector<Point2>& p, Rgb colour, double width) = 0;
  virtual void disc(double x, double y, double r, Rgb fill, Rgb ring) = 0;
  virtual void text(double x, double y, const std::string& s, double size, Rgb colour) = 0;
};

// An SVG document of w x h pixels; finish() closes it.
class SvgCanvas : public Canvas {
 public:
  SvgCanvas(int w, int h);
  void rect(double x, double y, double w, double h, Rgb fill) override;
  void triangle(const Point2& a, const Point2& b, const Point2& c, Rgb fill, double outline = 0) override;
  void polyline(const std::vector<Point2>& p, Rgb colour, double width) override;
  void disc(double x, double y, double r, Rgb fill, Rgb ring) override;
  void text(double x, double y, const std::string& s, double size, Rgb colour) override;
  Bytes finish();

 private:
  std::string out_;
};

// An RGB raster of w x h pixels, white; finish() encodes it as PNG (`name` for messages).
class RasterCanvas : public Canvas {
 public:
  RasterCanvas(int w, int h);
  void rect(double x, double y, double w, double h, Rgb fill) override;
  void triangle(const Point2& a, const Point2& b, const Point2& c, Rgb fill, double outline = 0) override;
  void polyline(const std::vector<Point2>& p, Rgb colour, double width) override;
  void disc(double x, double y, double r, Rgb fill, Rgb ring) override;
  void text(double x, double y, const std::string& s, double size, Rgb colour) override;
  Bytes finish(const std::string& name) const;

 private:
  int w_, h_;
  std::vector<Rgb> px_;
};

// A scale bar of a round length (1, 2 or 5 times a power of ten) no longer than `want_metres`,
// ending at x = `right`, at height `y`, labelled in metres; `scale` in pixels per metre.
void scaleBar(Canvas& c, double right, double y, double want_metres, double scale);

}  // namespace mmm::render
