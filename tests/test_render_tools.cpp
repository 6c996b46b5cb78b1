// mmm-render on libraries, polytopes, missions and routes (issue 10), on the README round's outputs:
// the PNG decodes (libpng) at the size the scale asks for, from above and from the side, and shows
// each robot's free space, the frontiers, the routes, the super viewpoints and the rendezvous; the
// SVG is well-formed XML (Python's parser) with one polygon a facet, one polyline a route and one
// circle a marker. Bad input is refused with the documented codes and nothing written.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <map>
#include <set>
#include <sstream>

#include "core/file_io.hpp"
#include "png_reader.hpp"
#include "render/canvas.hpp"
#include "support.hpp"

namespace mmm {
namespace {
using test::roundFile;
using test::run;
using test::toolPath;

using Rgb = std::array<std::uint8_t, 3>;

// The extent of what a picture of `args` draws, from mmm-export's PLY of the same (a second path
// to the same geometry): used vertices and markers, in metres.
struct Extent {
  double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300, z0 = 1e300, z1 = -1e300;
};
Extent extentOf(const std::string& args, const test::fs::path& dir) {
  const std::string ply = (dir / "extent.ply").string();
  EXPECT_EQ(run(toolPath("mmm-export") + " " + args + " -o " + ply).code, 0);
  const auto d = test::readPlyData(ply);
  Extent e;
  auto take = [&](double x, double y, double z) {
    e.x0 = std::min(e.x0, x), e.x1 = std::max(e.x1, x), e.y0 = std::min(e.y0, y), e.y1 = std::max(e.y1, y);
    e.z0 = std::min(e.z0, z), e.z1 = std::max(e.z1, z);
  };
  for (const auto& [name, el] : d.elements)
    for (std::size_t i = 0; i < el.count; ++i)
      if (el.values.count("x")) take(el.values.at("x")[i], el.values.at("y")[i], el.values.at("z")[i]);
  return e;
}

Rgb tint(Rgb c, double keep) {
  Rgb out;
  for (int k = 0; k < 3; ++k) out[std::size_t(k)] = std::uint8_t(std::lround(255 - (255 - c[std::size_t(k)]) * keep));
  return out;
}
// mmm-export's robot colours (robot id modulo 8), which library pictures use too.
const Rgb kRobot1{90, 170, 90}, kRobot2{160, 100, 190}, kSuperViewpoint{250, 220, 40};

std::map<std::string, std::size_t> svgCounts(const std::string& svg) {
  const auto r = run("python3 -c \"import sys, xml.dom.minidom as m; d = m.parse(sys.argv[1]); "
                     "print(*[len(d.getElementsByTagName(t)) for t in ('polygon', 'polyline', 'circle')])\" " + svg);
  EXPECT_EQ(r.code, 0) << r.err;
  std::istringstream in(r.out);
  std::map<std::string, std::size_t> c;
  in >> c["polygon"] >> c["polyline"] >> c["circle"];
  return c;
}

// The PNG font: every letter, digit and mark the captions and legends use draws something (before
// 2026-12-24 lowercase letters but s and m drew blanks: "mmm, 3 robots" came out as "mmm, 3     s").
TEST(RasterCanvas, EveryLetterDigitAndCaptionMarkHasAGlyph) {
  const std::string chars = "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789%.:,-/()+=^_'";
  render::RasterCanvas canvas(int(6 * chars.size()) + 2, 10);
  canvas.text(1, 1, chars, 8, {0, 0, 0});  // one pixel a dot: glyph k in columns 1 + 6k .. 5 + 6k
  test::TempDir dir;
  const Bytes png = canvas.finish("glyphs");
  writeOutput(dir / "glyphs.png", png);
  const auto d = test::decodePng(dir / "glyphs.png");
  ASSERT_EQ(d.width, int(6 * chars.size()) + 2);
  std::set<std::vector<bool>> shapes;
  for (std::size_t k = 0; k < chars.size(); ++k) {
    std::vector<bool> shape;
    for (int y = 1; y < 8; ++y)
      for (int x = 1 + 6 * int(k); x < 6 + 6 * int(k); ++x) shape.push_back(d.px[std::size_t(y * d.width + x)][0] < 128);
    EXPECT_TRUE(std::count(shape.begin(), shape.end(), true) > 0) << "'" << chars[k] << "' draws nothing";
    shapes.insert(shape);
  }
  // No two characters look the same but the few that do in any 5x7 font: 0/O and l/1/I stay apart here.
  EXPECT_EQ(shapes.size(), chars.size());
}

TEST(MmmRender, LibraryWithMissionFromAboveAndTheSideAtTheRequestedSizeShowingWhatItHolds) {
  test::TempDir d;
  const std::string args = roundFile("host.mmm") + " --mission " + roundFile("mission.mmm");
  const Extent e = extentOf(args, d.path);
  const auto info = nlohmann::json::parse(run(toolPath("mmm-info") + " --json " + roundFile("host.mmm")).out)["counts"];
  const auto mission = nlohmann::json::parse(run(toolPath("mmm-info") + " --json " + roundFile("mission.mmm")).out);
  std::map<std::string, test::Decoded> pictures;
  for (const std::string view : {"top", "side"}) {
    const std::string png = d / (view + ".png");
    const auto r = run(toolPath("mmm-render") + " " + args + " --view " + view + " --pixels-per-metre 10 -o " + png);
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_TRUE(r.out.empty()) << r.out;
    pictures[view] = test::decodePng(png);
  }
  const test::Decoded& top = pictures["top"];
  const test::Decoded& side = pictures["side"];
  // 10 pixels a metre over what is drawn plus a metre each side, 24-pixel margins, the legend below.
  const int width = int(std::ceil(std::max((e.x1 - e.x0 + 2) * 10, 600.0) + 48));
  EXPECT_NEAR(top.width, width, 1);  // float coordinates in the PLY against doubles in the picture
  EXPECT_EQ(side.width, top.width);
  const double plan = (e.y1 - e.y0 + 2) * 10 + 48, elevation = (e.z1 - e.z0 + 2) * 10 + 48;
  EXPECT_GT(top.height, plan);
  EXPECT_LT(top.height, plan + 160);
  EXPECT_GT(side.height, elevation);
  EXPECT_LT(side.height, elevation + 160);
  ASSERT_EQ(top.px.size(), std::size_t(top.width) * std::size_t(top.height));
  // Not blank: both robots' free space (their colour, light; from the side mostly covered by the
  // outlines of floors and ceilings, darker) and routes (full colour), the super viewpoints.
  for (const auto* p : {&top, &side}) {
    std::map<Rgb, std::size_t> n;
    for (const auto& px : p->px) ++n[px];
    const std::size_t free = n[tint(kRobot1, 0.3)] + n[tint(kRobot2, 0.3)], outlines = n[tint(kRobot1, 0.9)] + n[tint(kRobot2, 0.9)];
    const double region = (e.x1 - e.x0) * (p == &top ? e.y1 - e.y0 : e.z1 - e.z0) * 100;  // pixels at 10 px/m
    EXPECT_GT(double(p == &top ? free : free + outlines), 0.05 * region) << "little free space drawn";
    EXPECT_GT(n[tint(kRobot1, 0.3)], 0u);
    EXPECT_GT(n[tint(kRobot2, 0.3)], 0u);
    EXPECT_GT(n[kRobot1], 20u) << "no route of robot 1";
    EXPECT_GT(n[kRobot2], 20u) << "no route of robot 2";
    EXPECT_GT(n[kSuperViewpoint], 10u);
    EXPECT_GT(n.size(), 20u);
  }
  // The SVG: a polygon a facet, a polyline a route, a circle a marker (viewpoints, super
  // viewpoints, the rendezvous) plus the legend's three discs; the rendezvous labelled with T_c.
  const std::string svg = d / "top.svg";
  ASSERT_EQ(run(toolPath("mmm-render") + " " + args + " -o " + svg).code, 0);
  const auto c = svgCounts(svg);
  // Every facet once, then again each frontier and each obstacle facet seen edge-on (outlined).
  const auto ply = test::readPlyData(d / "extent.ply");
  const auto& fo = ply.elements.at("face").values.at("scalar_obstacle");
  const std::size_t obstacle_facets = std::size_t(std::count(fo.begin(), fo.end(), 1.0));
  const std::size_t facets = info["facets"], frontiers = info["frontiers"];
  EXPECT_GE(c.at("polygon"), facets + frontiers);
  EXPECT_LE(c.at("polygon"), facets + frontiers + obstacle_facets);
  EXPECT_EQ(c.at("polyline"), mission["routes"].size());
  EXPECT_EQ(c.at("circle"), info["viewpoints"].get<std::size_t>() + info["super_viewpoints"].get<std::size_t>() + 1 + 3);
  char label[64];
  std::snprintf(label, sizeof label, ">M%d %lds<", mission["meeting"]["super_viewpoint"].get<int>(),
                std::lround(mission["meeting"]["time"].get<double>()));
  EXPECT_NE(test::slurp(svg).find(label), std::string::npos) << label;
}

TEST(MmmRender, PolytopesMissionsAndRoutesAloneAndBadInput) {
  test::TempDir d;
  // A stream of polytopes, a mission alone, a route alone: each a picture.
  for (const std::string in : {"polytopes.mmm", "mission.mmm", "route1.mmm"}) {
    const std::string png = d / (in + ".png");
    const auto r = run(toolPath("mmm-render") + " " + roundFile(in) + " -o " + png);
    ASSERT_EQ(r.code, 0) << in << ": " << r.err;
    const auto p = test::decodePng(png);
    EXPECT_GT(p.width, 400) << in;
    std::set<Rgb> colours(p.px.begin(), p.px.end());
    EXPECT_GE(colours.size(), 3u) << in;  // a route alone: white, ink and the robot's colour
    EXPECT_TRUE(colours.count(kRobot1)) << in << ": no route or polytope of robot 1";
  }
  // From the side: a polygon a facet, and again for each frontier or obstacle facet outlined; the
  // facets counted in mmm-export's PLY of the same polytopes.
  ASSERT_EQ(run(toolPath("mmm-render") + " " + roundFile("polytopes.mmm") + " --view side -o " + (d / "p.svg")).code, 0);
  ASSERT_EQ(run(toolPath("mmm-export") + " " + roundFile("polytopes.mmm") + " -o " + (d / "p.ply")).code, 0);
  const auto ply = test::readPlyData(d / "p.ply");
  const auto& face = ply.elements.at("face");
  const auto& fr = face.values.at("scalar_frontier");
  const auto& ob = face.values.at("scalar_obstacle");
  const std::size_t frontiers = std::size_t(std::count(fr.begin(), fr.end(), 1.0));
  std::size_t redrawn = 0;
  for (std::size_t i = 0; i < face.count; ++i) redrawn += fr[i] == 1.0 || ob[i] == 1.0;
  const std::size_t polygons = svgCounts(d / "p.svg").at("polygon");
  EXPECT_GE(polygons, face.count + frontiers);
  EXPECT_LE(polygons, face.count + redrawn);
  // Bad input: a truncated library (65, naming it), a run drawn from the side (64), a missing
  // mission (66); nothing written.
  const auto bytes = test::slurpBytes(roundFile("host.mmm"));
  test::spit(d / "cut.mmm", ByteSpan(bytes).subspan(0, bytes.size() / 2));
  const std::string out = d / "never.png";
  auto r = run(toolPath("mmm-render") + " " + (d / "cut.mmm") + " -o " + out);
  EXPECT_EQ(r.code, 65) << r.err;
  EXPECT_NE(r.err.find("cut.mmm"), std::string::npos) << r.err;
  test::spit(d / "run.json", ByteSpan(reinterpret_cast<const std::uint8_t*>("{}"), 2));
  EXPECT_EQ(run(toolPath("mmm-render") + " " + (d / "run.json") + " --view side -o " + out).code, 64);
  EXPECT_EQ(run(toolPath("mmm-render") + " " + roundFile("host.mmm") + " --mission " + (d / "absent.mmm") + " -o " + out).code, 66);
  EXPECT_FALSE(test::fs::exists(out));
}

}  // namespace
}  // namespace mmm
