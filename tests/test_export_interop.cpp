// mmm-export's files read back by the readers our users have: assimp's command line (`assimp info`,
// Debian assimp-utils), PCL's PLY reader and Open3D (Debian python3-open3d), each with the vertex
// and face counts mmm-export reports and the coordinates of our own PLY; and --include, --colour,
// --mission and --route choosing what goes in. Inputs: the README round's outputs (a merged library
// with its SFI, a mission, a lonely route, a stream of polytopes), a ctest fixture. And the atomic
// output every tool shares (core/file_io.cpp), with mmm-export killed at random moments.
// GCC 12 warns (-Wmaybe-uninitialized) inside std::function as std::regex builds its automaton, a
// known false positive; the warning is off for this file (whose headers the warning points into).
#if !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#include <gtest/gtest.h>
#include <pcl/PolygonMesh.h>
#include <pcl/conversions.h>
#include <pcl/io/ply_io.h>
#include <pcl/point_types.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <csignal>
#include <chrono>
#include <random>
#include <thread>
#include <sys/wait.h>
#include <unistd.h>

#include "support.hpp"

namespace mmm {
namespace {
using test::roundFile;
using test::run;
using test::toolPath;


nlohmann::json exportTo(const std::string& args, const std::string& out, const test::fs::path& dir) {
  const std::string summary = (dir / "summary.json").string();
  const auto r = run(toolPath("mmm-export") + " " + args + " -o " + out + " --json " + summary);
  EXPECT_EQ(r.code, 0) << args << ": " << r.err;
  return nlohmann::json::parse(test::slurp(summary))["counts"];
}

// What `assimp info` prints of a file. PLY is read raw (`-r`: the vertex element as it is, coinciding
// vertices included); OBJ and glb with assimp's default post-processing, which joins identical
// positions within a mesh, as OBJ's per-corner import needs (and as mmm-export already wrote them).
struct AssimpInfo {
  std::size_t vertices = 0, faces = 0, meshes = 0;
  std::array<double, 3> min{}, max{};
};
AssimpInfo assimpInfo(const std::string& path) {
  const bool raw = path.size() > 4 && path.substr(path.size() - 4) == ".ply";
  std::string cmd = "assimp info ";
  cmd += path;
  if (raw) cmd += " -r";
  const auto r = run(cmd);
  EXPECT_EQ(r.code, 0) << r.err;
  AssimpInfo a;
  std::smatch m;
  auto number = [&](const char* key) -> double {
    const std::regex re(std::string(key) + R"(:\s+([0-9.e+-]+))");
    return std::regex_search(r.out, m, re) ? std::stod(m[1]) : -1;
  };
  a.vertices = std::size_t(number("Vertices"));
  a.faces = std::size_t(number("Faces"));
  a.meshes = std::size_t(number("Meshes"));
  auto point = [&](const char* key, std::array<double, 3>& p) {
    const std::regex re(std::string(key) + R"(\s+\(([0-9.e+-]+) ([0-9.e+-]+) ([0-9.e+-]+)\))");
    EXPECT_TRUE(std::regex_search(r.out, m, re)) << key << " in " << r.out;
    for (int i = 0; i < 3; ++i) p[std::size_t(i)] = std::stod(m[std::size_t(i) + 1]);
  };
  point("Minimum point", a.min);
  point("Maximum point", a.max);
  return a;
}

using Point = std::array<long, 3>;  // coordinates in units of 1e-4 m, to compare sets of vertices
Point key(double x, double y, double z) { return {std::lround(x * 1e4), std::lround(y * 1e4), std::lround(z * 1e4)}; }

struct OurPly {
  std::vector<std::array<double, 3>> xyz;
  std::set<Point> points;
  std::array<double, 3> min{1e300, 1e300, 1e300}, max{-1e300, -1e300, -1e300};
  test::PlyData data;
};
OurPly ourPly(const std::string& path) {
  OurPly p;
  p.data = test::readPlyData(path);
  EXPECT_TRUE(p.data.complete) << path;
  const auto& v = p.data.elements["vertex"].values;
  for (std::size_t i = 0; i < p.data.elements["vertex"].count; ++i) {
    const std::array<double, 3> q{v.at("x")[i], v.at("y")[i], v.at("z")[i]};
    p.xyz.push_back(q);
    p.points.insert(key(q[0], q[1], q[2]));
    for (std::size_t a = 0; a < 3; ++a) p.min[a] = std::min(p.min[a], q[a]), p.max[a] = std::max(p.max[a], q[a]);
  }
  return p;
}

// Every format, every reader, for one input: counts as mmm-export reports them, coordinates as our PLY.
void checkReaders(const test::fs::path& dir, const nlohmann::json& open3d, const std::string& tag) {
  const std::string ply = (dir / (tag + ".ply")).string(), obj = (dir / (tag + ".obj")).string(), glb = (dir / (tag + ".glb")).string();
  const OurPly ours = ourPly(ply);
  const auto ply_counts = nlohmann::json::parse(test::slurp(dir / (tag + ".ply.json")))["counts"];
  ASSERT_GT(ours.xyz.size(), 100u) << tag;
  EXPECT_EQ(ours.xyz.size(), ply_counts["vertices"].get<std::size_t>());
  // PCL's PLY reader: the same vertices, bit for bit, and the same faces.
  pcl::PolygonMesh mesh;
  ASSERT_EQ(pcl::io::loadPLYFile(ply, mesh), 0) << tag;
  pcl::PointCloud<pcl::PointXYZ> cloud;
  pcl::fromPCLPointCloud2(mesh.cloud, cloud);
  ASSERT_EQ(cloud.size(), ours.xyz.size()) << tag;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    EXPECT_EQ(cloud[i].x, float(ours.xyz[i][0]));
    EXPECT_EQ(cloud[i].y, float(ours.xyz[i][1]));
    EXPECT_EQ(cloud[i].z, float(ours.xyz[i][2]));
  }
  EXPECT_EQ(mesh.polygons.size(), ply_counts["faces"].get<std::size_t>()) << tag;
  for (const auto& f : mesh.polygons) EXPECT_EQ(f.vertices.size(), 3u);
  for (const std::string& file : {ply, obj, glb}) {
    const auto counts = nlohmann::json::parse(test::slurp(file + ".json"))["counts"];
    const std::size_t vertices = counts["vertices"], faces = counts["faces"];
    // assimp's command line.
    const AssimpInfo a = assimpInfo(file);
    EXPECT_EQ(a.vertices, vertices) << file;
    EXPECT_EQ(a.faces, faces) << file;
    for (std::size_t k = 0; k < 3; ++k) {
      EXPECT_NEAR(a.min[k], ours.min[k], 1e-5) << file;
      EXPECT_NEAR(a.max[k], ours.max[k], 1e-5) << file;
    }
    // Open3D: the counts, and exactly our PLY's set of vertices.
    const auto& o = open3d.at(file);
    EXPECT_EQ(o["vertices"].get<std::size_t>(), vertices) << file;
    EXPECT_EQ(o["triangles"].get<std::size_t>(), faces) << file;
    std::set<Point> seen;
    for (const auto& q : o["xyz"]) seen.insert(key(q[0], q[1], q[2]));
    EXPECT_TRUE(seen == ours.points) << file << ": " << seen.size() << " distinct vertices, ours " << ours.points.size();
  }
}

TEST(ExportInterop, PlyObjGlbReadBackByAssimpPclAndOpen3dWithOurCountsAndCoordinates) {
  test::TempDir d;
  // Meshes only (viewpoint arrows would add vertices our PLY keeps as elements): a library with its
  // SFI, and a stream of polytopes.
  const std::vector<std::pair<std::string, std::string>> inputs = {{"library", roundFile("host.mmm") + " --include polytopes,frontiers"},
                                                                   {"stream", roundFile("polytopes.mmm")}};
  std::vector<std::string> files;
  for (const auto& [tag, args] : inputs)
    for (const char* ext : {"ply", "obj", "glb"}) {
      const std::string out = d / (tag + "." + ext);
      const auto r = run(toolPath("mmm-export") + " " + args + " -o " + out + " --json " + out + ".json");
      ASSERT_EQ(r.code, 0) << r.err;
      files.push_back(out);
    }
  EXPECT_TRUE(test::fs::exists(d / "library.mtl"));
  std::string cmd = std::string(MMM_OPEN3D_PYTHON) + " " + MMM_SOURCE_DIR + "/tests/interop/open3d_read.py";
  for (const auto& f : files) cmd += " " + f;
  const auto r = run(cmd);
  ASSERT_EQ(r.code, 0) << "Open3D (Debian python3-open3d, scripts/install-deps.sh) did not read the exports: " << r.err;
  const auto open3d = nlohmann::json::parse(r.out);
  for (const auto& in : inputs) checkReaders(d.path, open3d, in.first);
}

TEST(ExportInterop, IncludeColourMissionAndRouteChooseWhatGoesIn) {
  test::TempDir d;
  const std::string lib = roundFile("host.mmm"), out = d / "x.ply";
  const auto info = nlohmann::json::parse(run(toolPath("mmm-info") + " --json " + lib).out)["counts"];
  const std::size_t facets = info["facets"], frontiers = info["frontiers"];
  ASSERT_GT(frontiers, 10u);
  auto faces = [&](const nlohmann::json& c) { return c["faces"].get<std::size_t>(); };
  // Layers: the frontiers alone, the rest alone, the clustered frontiers.
  EXPECT_EQ(faces(exportTo(lib + " --include frontiers", out, d.path)), frontiers);
  auto ply = test::readPlyData(out);
  for (double f : ply.elements["face"].values["scalar_frontier"]) EXPECT_EQ(f, 1.0);
  EXPECT_EQ(ply.order, (std::vector<std::string>{"vertex", "face"}));
  EXPECT_EQ(faces(exportTo(lib + " --include polytopes", out, d.path)), facets - frontiers);
  ply = test::readPlyData(out);
  for (double f : ply.elements["face"].values["scalar_frontier"]) EXPECT_EQ(f, 0.0);
  std::size_t clustered = 0;
  {
    exportTo(lib, out, d.path);
    const auto all = test::readPlyData(out);
    for (double c : all.elements.at("face").values.at("scalar_cluster")) clustered += c >= 0;
  }
  EXPECT_EQ(faces(exportTo(lib + " --include clusters", out, d.path)), clustered);
  // Markers only: no faces, only the element asked for.
  const auto sv = exportTo(lib + " --include super-viewpoints", out, d.path);
  EXPECT_EQ(faces(sv), 0u);
  ply = test::readPlyData(out);
  EXPECT_EQ(ply.order, (std::vector<std::string>{"vertex", "face", "super_viewpoint"}));
  EXPECT_EQ(ply.elements["super_viewpoint"].count, info["super_viewpoints"].get<std::size_t>());
  // Colours: by robot, every facet that is not a live frontier has its robot's colour (one colour a
  // robot, distinct robots distinct colours) and live frontiers are orange; by cluster, the
  // frontiers of one cluster share one colour.
  exportTo(lib + " --colour robot", out, d.path);
  ply = test::readPlyData(out);
  const auto& f = ply.elements.at("face").values;
  std::map<double, std::set<std::array<double, 3>>> colour_of_robot;
  for (std::size_t i = 0; i < ply.elements["face"].count; ++i) {
    const std::array<double, 3> rgb{f.at("red")[i], f.at("green")[i], f.at("blue")[i]};
    if (f.at("scalar_frontier")[i] == 1) EXPECT_EQ(rgb, (std::array<double, 3>{235, 130, 35}));
    else colour_of_robot[f.at("scalar_robot")[i]].insert(rgb);
  }
  ASSERT_EQ(colour_of_robot.size(), 2u);  // the host merged two robots
  for (const auto& [robot, colours] : colour_of_robot) EXPECT_EQ(colours.size(), 1u) << robot;
  EXPECT_NE(*colour_of_robot.begin()->second.begin(), *colour_of_robot.rbegin()->second.begin());
  exportTo(lib + " --colour cluster --include clusters", out, d.path);
  ply = test::readPlyData(out);
  std::map<double, std::set<std::array<double, 3>>> colour_of_cluster;
  for (std::size_t i = 0; i < ply.elements["face"].count; ++i) {
    const auto& g = ply.elements["face"].values;
    colour_of_cluster[g.at("scalar_cluster")[i]].insert({g.at("red")[i], g.at("green")[i], g.at("blue")[i]});
  }
  EXPECT_EQ(colour_of_cluster.size(), info["clusters"].get<std::size_t>());
  for (const auto& [id, colours] : colour_of_cluster) EXPECT_EQ(colours.size(), 1u) << id;
  // A mission and a route: their polylines as edges with the robot's id, the rendezvous a marker
  // where mmm-info says it is.
  const auto mission = nlohmann::json::parse(run(toolPath("mmm-info") + " --json " + roundFile("mission.mmm")).out);
  const auto route = nlohmann::json::parse(run(toolPath("mmm-info") + " --json " + roundFile("route1.mmm")).out);
  std::size_t segments = 0;
  std::multiset<double> robots;
  for (const auto& r : mission["routes"]) {
    segments += r["polyline_points"].get<std::size_t>() - 1;
    for (std::size_t k = 1; k < r["polyline_points"].get<std::size_t>(); ++k) robots.insert(r["robot"].get<double>());
  }
  ASSERT_GT(segments, 2u);
  const auto lines = exportTo(lib + " --include mission --mission " + roundFile("mission.mmm"), out, d.path);
  EXPECT_EQ(lines["edges"].get<std::size_t>(), segments);
  ply = test::readPlyData(out);
  EXPECT_EQ(ply.order, (std::vector<std::string>{"vertex", "face", "edge", "rendezvous"}));
  const auto& e = ply.elements.at("edge").values.at("scalar_robot");
  EXPECT_EQ(std::multiset<double>(e.begin(), e.end()), robots);
  const auto& rv = ply.elements.at("rendezvous").values;
  for (std::size_t k = 0; k < 3; ++k)
    EXPECT_NEAR(rv.at(std::string(1, char('x' + k)))[0], mission["meeting"]["position"][k].get<double>(), 1e-4);
  EXPECT_EQ(rv.at("id")[0], mission["meeting"]["super_viewpoint"].get<double>());
  const auto with_route = exportTo(lib + " --include routes,polytopes --route " + roundFile("route1.mmm"), out, d.path);
  EXPECT_EQ(with_route["edges"].get<std::size_t>(), route["route"]["polyline_points"].get<std::size_t>() - 1);
  EXPECT_EQ(faces(with_route), facets - frontiers);
  // OBJ carries the lines too (assimp counts them as faces).
  const auto obj = exportTo(lib + " --include mission --mission " + roundFile("mission.mmm"), d / "m.obj", d.path);
  const AssimpInfo a = assimpInfo(d / "m.obj");
  EXPECT_EQ(a.faces, obj["faces"].get<std::size_t>() + obj["edges"].get<std::size_t>());
  // Bad requests: exit 64 (usage) or 65 (the input lacks it), and no output file.
  const std::string never = d / "never.ply";
  EXPECT_EQ(run(toolPath("mmm-export") + " " + lib + " --include routes -o " + never).code, 64);
  EXPECT_EQ(run(toolPath("mmm-export") + " " + roundFile("polytopes.mmm") + " --include viewpoints -o " + never).code, 64);
  EXPECT_EQ(run(toolPath("mmm-export") + " " + roundFile("polytopes.mmm") + " --colour cluster -o " + never).code, 64);
  EXPECT_EQ(run(toolPath("mmm-export") + " " + lib + " --include bogus -o " + never).code, 64);
  const auto bare = d / "bare.mmm";
  ASSERT_EQ(run(toolPath("mmm-frontier") + " --library " + bare + " " + roundFile("polytopes.mmm") + " -o " + bare).code, 0);
  const auto r = run(toolPath("mmm-export") + " " + bare + " --include viewpoints -o " + never);
  EXPECT_EQ(r.code, 65);
  EXPECT_NE(r.err.find("bare.mmm"), std::string::npos) << r.err;
  EXPECT_FALSE(test::fs::exists(never));
}

// SIGKILL at 100 random moments of an export that replaces an existing file: the file is always
// either the previous output, intact, or the new one, complete (issue 11's atomic outputs). The
// moments are spread over the whole run, writing included (a 1.3 MB PLY, written to a temporary
// file, fsync'ed and renamed into place); what a kill leaves is only that temporary file.
TEST(AtomicOutput, SigkillAtRandomMomentsLeavesThePreviousOutputOrTheNewOne) {
  test::TempDir d;
  const std::string out = d / "out.ply";
  const std::vector<std::string> args = {toolPath("mmm-export"), roundFile("host.mmm"), "-o", out};
  auto start = [&] { return test::spawn(args); };
  // The new output, and how long a whole run takes (the slowest of three).
  double whole = 0;
  for (int k = 0; k < 3; ++k) {
    const auto t0 = std::chrono::steady_clock::now();
    int status = 0;
    waitpid(start(), &status, 0);
    ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
    whole = std::max(whole, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  const std::string fresh = test::slurp(out);
  ASSERT_GT(fresh.size(), 1000000u);
  const std::string previous = "ply\nformat ascii 1.0\ncomment the previous output\nend_header\n";
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> when(0, 1.2 * whole);
  int kept = 0, replaced = 0;
  const int kills = test::scaled(100, 20);  // (20 in the sanitizer pass; the release pass kills 100 times)
  for (int k = 0; k < kills; ++k) {
    test::spit(out, ByteSpan(reinterpret_cast<const std::uint8_t*>(previous.data()), previous.size()));
    const pid_t pid = start();
    std::this_thread::sleep_for(std::chrono::duration<double>(when(rng)));
    kill(pid, SIGKILL);
    int status = 0;
    waitpid(pid, &status, 0);
    const std::string now = test::slurp(out);
    if (now == previous) ++kept;
    else if (now == fresh) ++replaced;
    else ADD_FAILURE() << "kill " << k << ": a partial output of " << now.size() << " bytes";
  }
  for (const auto& e : test::fs::directory_iterator(d.path)) {
    const std::string name = e.path().filename().string();
    EXPECT_TRUE(name == "out.ply" || name.rfind(".out.ply.tmp.", 0) == 0) << name;
  }
  RecordProperty("previous_kept", kept);
  RecordProperty("new_complete", replaced);
  std::printf("AtomicOutput: %d kills over %.0f ms runs: %d left the previous output, %d the new one\n", kills, whole * 1e3,
              kept, replaced);
  EXPECT_EQ(kept + replaced, kills);
}

}  // namespace
}  // namespace mmm
