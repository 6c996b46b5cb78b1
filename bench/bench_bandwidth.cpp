// The bandwidth benchmark (issue 6; paper V-A-1, Fig. 7): bytes per meeting of our packets against
// what other systems send for the same frames.
//
// Two robots leave the same start and explore greedily (bench/exploration.hpp), one polytope a
// frame; they meet every `kFramesPerMeeting` frames each, and each sends the other a packet
// (mmm-merge --packet --map: the polytopes the peer lacks, packed with the map's voxel grid, ZPVC;
// the column "ZPVX (1.5)" is the same packet as format 1.5 packed it, "ZPLY (no grid)" the same
// without the grid). Against, for the same frames:
//   - a GMM of each frame's raw cloud with J = |Z| / 160 components of 10 float32 (Corah 2019);
//     |Z| = the returns of a simulated 16-beam lidar (elevations -15..15 degrees every 2, 1,800
//     azimuths every 0.2 degrees: 28,800 beams a frame) within the sensor range in the ground truth,
//     and, as the example counts it, the whole frame (|Z| = 28,800: 7,200 bytes a frame);
//   - the OctoMap .bt of the space those lidar frames explored (free along each beam, occupied at
//     each return; the map's resolution), as the robot would send its new map;
//   - the .bt of what the polytopes know (free along their rays, occupied at obstacle ends), stricter;
//   - that space as voxel chunks of 5 bytes a voxel (RACER's message);
//   - the polytopes' facets sent naively, 52 bytes each (centre, normal, area as FRNT records);
//   - for reference: the polytopes as plain POLY chunks, and their centimetre ranges after zlib -9.
// Scenarios: seeded 50 x 50 x 3 m worlds (2,500 m^2) over obstacle densities and sensor ranges, and
// the maps in ../shared/data. Prints a Markdown table; --csv and --svg write the data and a plot.
//
// --select F measures issue 6's other lever, which mmm does not use yet: a robot keeps (and sends) a
// frame's polytope only when at least F of its volume (1,000 samples) lies outside the polytopes it
// holds; every frame still counts for the GMM and the .bt. Each scenario then reports on stderr how
// many polytopes were kept and how much of every frame's polytope (300 samples each) the kept ones
// hold at the end.
//
// Usage: bench_bandwidth [--quick] [--select F] [--csv FILE] [--svg FILE]
#include <octomap/OcTree.h>
#include <zlib.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "exploration.hpp"
#include "formats/packet.hpp"
#include "formats/records.hpp"
#include "frontier/environment_library.hpp"
#include "map/map_io.hpp"
#include "merge/library_merge.hpp"
#include "world/world.hpp"

namespace {

using namespace mmm;
constexpr std::size_t kRobots = 2;
constexpr double kPi = 3.14159265358979323846;

struct Scenario {
  std::string name;
  world::World world;
  double range = 10;
  double density = 0;  // obstacle share of the floor plan at robot height, %
  bool seeded = true;
  freespace::StarOptions sensing;  // mmm-star's defaults but the range, unless a lever is measured
  std::string lever;               // what differs from the defaults
};

struct Totals {
  std::size_t meetings = 0, frames = 0, polytopes = 0, rays = 0, returns = 0;
  double packet = 0, packet_zpvx = 0, packet_zply = 0, plain = 0, zlib_ranges = 0, gmm = 0, gmm_frame = 0, bt = 0, voxels = 0, facets = 0, bt_polytopes = 0;
};

// The simulated lidar: returns within `range`, and the explored space into `tree`.
std::size_t lidarFrame(const map::VoxelGrid& g, const Vec3& at, double range, octomap::KeySet& free_keys,
                       octomap::KeySet& occupied_keys, const octomap::OcTree& tree) {
  std::size_t returns = 0;
  octomap::KeyRay ray;
  const octomap::point3d origin(float(at.x()), float(at.y()), float(at.z()));
  for (int e = 0; e < 16; ++e) {
    const double el = (-15.0 + 2.0 * e) * kPi / 180;
    for (int a = 0; a < 1800; ++a) {
      const double az = a * 0.2 * kPi / 180;
      const Vec3 d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
      const map::RayHit h = g.castRay(at, d, range);
      const Vec3 end = at + d * h.distance;
      const octomap::point3d e3(float(end.x()), float(end.y()), float(end.z()));
      if (tree.computeRayKeys(origin, e3, ray)) free_keys.insert(ray.begin(), ray.end());
      if (h.stop == map::Occupancy::occupied) {
        ++returns;
        octomap::OcTreeKey k;
        if (tree.coordToKeyChecked(e3, k)) occupied_keys.insert(k);
      }
    }
  }
  return returns;
}

// Bytes of the .bt, and the known voxels, of the space the frames at `poses` explored.
std::pair<std::size_t, std::size_t> octomapOf(const map::VoxelGrid& g, const std::vector<Vec3>& poses, double range,
                                              std::size_t& returns) {
  octomap::OcTree tree(g.resolution());
  octomap::KeySet free_keys, occupied_keys;
  for (const auto& p : poses) returns += lidarFrame(g, p, range, free_keys, occupied_keys, tree);
  for (const auto& k : free_keys)
    if (!occupied_keys.count(k)) tree.updateNode(k, false, true);
  for (const auto& k : occupied_keys) tree.updateNode(k, true, true);
  tree.updateInnerOccupancy();
  std::size_t voxels = 0;
  const double unit = g.resolution();
  for (auto it = tree.begin_leafs(); it != tree.end_leafs(); ++it) {
    const double side = it.getSize() / unit;
    voxels += std::size_t(std::llround(side * side * side));
  }
  std::ostringstream bt;
  tree.writeBinary(bt);
  return {bt.str().size(), voxels};
}

// Bytes of the .bt of what the polytopes themselves know: free along every ray, occupied at obstacle ends.
std::size_t octomapOfPolytopes(double resolution, const std::vector<formats::PolytopeRecord>& polys) {
  octomap::OcTree tree(resolution);
  octomap::KeySet free_keys, occupied_keys;
  octomap::KeyRay ray;
  for (const auto& p : polys) {
    const auto ends = formats::rayEndPoints(p, formats::sampleOffsets(p));
    const octomap::point3d origin(float(p.origin.x()), float(p.origin.y()), float(p.origin.z()));
    for (std::size_t i = 0; i < ends.size(); ++i) {
      const octomap::point3d e3(float(ends[i].x()), float(ends[i].y()), float(ends[i].z()));
      if (tree.computeRayKeys(origin, e3, ray)) free_keys.insert(ray.begin(), ray.end());
      octomap::OcTreeKey k;
      if (tree.coordToKeyChecked(e3, k)) (p.obstacle[i] ? occupied_keys : free_keys).insert(k);
    }
  }
  for (const auto& k : free_keys)
    if (!occupied_keys.count(k)) tree.updateNode(k, false, true);
  for (const auto& k : occupied_keys) tree.updateNode(k, true, true);
  tree.updateInnerOccupancy();
  std::ostringstream bt;
  tree.writeBinary(bt);
  return bt.str().size();
}

std::size_t zlibRanges(const std::vector<formats::PolytopeRecord>& polys) {
  std::vector<std::uint8_t> raw;
  for (const auto& p : polys)
    for (auto r : p.range) raw.push_back(std::uint8_t(r)), raw.push_back(std::uint8_t(r >> 8));
  uLongf n = compressBound(uLong(raw.size()));
  std::vector<std::uint8_t> out(n);
  compress2(out.data(), &n, raw.data(), uLong(raw.size()), 9);
  return n;
}

Totals run(const Scenario& sc, std::size_t frames_per_meeting, std::size_t meetings, double select) {
  freespace::StarOptions sensing = sc.sensing;
  sensing.range = sc.range;
  std::vector<std::vector<freespace::StarConvexPolytope>> robots;
  const std::size_t frames = frames_per_meeting * meetings;
  for (std::uint32_t r = 0; r < kRobots; ++r)
    robots.push_back(bench::greedyExploration(sc.world, r, frames, 11 + r, r == 0 ? 6 : 0, sensing));
  Totals t;
  std::vector<formats::LibraryFile> libs(kRobots);
  // --select: what each robot holds, for the share of a frame's polytope that is new.
  std::vector<frontier::EnvironmentLibrary> known;
  for (std::uint32_t r = 0; r < kRobots; ++r) known.emplace_back(r);
  std::size_t skipped = 0, kept_n = 0;
  std::mt19937_64 prng(5);
  for (std::size_t m = 0; m < meetings; ++m) {
    // Each robot's frames since the last meeting.
    std::vector<formats::VersionVector> before;
    for (const auto& l : libs) before.push_back(l.versions);
    for (std::size_t r = 0; r < kRobots; ++r) {
      std::vector<formats::PolytopeRecord> fresh;
      std::vector<Vec3> poses;
      std::size_t facets = 0;
      for (std::size_t k = m * frames_per_meeting; k < std::min(robots[r].size(), (m + 1) * frames_per_meeting); ++k) {
        poses.push_back(robots[r][k].origin);
        if (select >= 0 && known[r].size() > 0) {
          std::size_t outside = 0;
          const auto xs = robots[r][k].sampleInside(prng, 1000);
          for (const auto& x : xs) outside += !known[r].contains(x);
          if (double(outside) / double(xs.size()) < select) {
            ++skipped;
            continue;
          }
        }
        ++kept_n;
        if (select >= 0) known[r].add(robots[r][k]);  // the polytope as built, not rebuilt from its record
        fresh.push_back(robots[r][k].record);
        facets += robots[r][k].facets.size();
        libs[r].polytopes.push_back(robots[r][k].record);
        libs[r].versions = formats::maxVersions(libs[r].versions, {{std::uint32_t(r), robots[r][k].record.sequence + 1}});
      }
      t.frames += poses.size();
      t.polytopes += fresh.size();
      for (const auto& p : fresh) {
        t.rays += p.rayCount();
        t.plain += double(formats::encodePolytope(p).size() + formats::kChunkOverhead);
      }
      t.zlib_ranges += double(zlibRanges(fresh));
      t.bt_polytopes += double(octomapOfPolytopes(sc.world.grid.resolution(), fresh));
      t.facets += 52.0 * double(facets);
      std::size_t returns = 0;
      const auto [bt, voxels] = octomapOf(sc.world.grid, poses, sc.range, returns);
      t.returns += returns;
      t.gmm += double(returns) / 160.0 * 10 * 4;
      t.gmm_frame += double(poses.size()) * 28800.0 / 160.0 * 10 * 4;
      t.bt += double(bt);
      t.voxels += 5.0 * double(voxels);
    }
    // The meeting: each sends the other what it lacks, and both then hold everything.
    for (std::size_t r = 0; r < kRobots; ++r)
      for (std::size_t q = 0; q < kRobots; ++q)
        if (q != r) {
          auto p = merge::makePacket(libs[r], libs[q].versions);
          p.voxels.reset();
          t.packet_zply += double(formats::writePacketFile(p).size());
          p.voxels = freespace::voxelFacesOf(sc.world.grid, sensing.margin);
          t.packet += double(formats::writePacketFile(p).size());
          p.layout = formats::kPackedVoxelPolytopesChunk;  // the same packet as 1.5 wrote it
          t.packet_zpvx += double(formats::writePacketFile(p).size());
        }
    formats::LibraryFile all;
    for (const auto& l : libs) {
      all.versions = formats::maxVersions(all.versions, l.versions);
      for (const auto& p : l.polytopes) {
        const bool held = std::any_of(all.polytopes.begin(), all.polytopes.end(),
                                      [&](const auto& x) { return x.robot == p.robot && x.sequence == p.sequence; });
        if (!held) all.polytopes.push_back(p);
      }
    }
    for (auto& l : libs) l = all;
    if (select >= 0)  // the peer's kept polytopes (add ignores those already held)
      for (auto& k : known)
        for (const auto& p : all.polytopes) k.add(p);
    ++t.meetings;
  }
  if (select >= 0) {
    // How much of every frame's polytope the kept polytopes hold (both robots hold them all by now).
    std::size_t in = 0, all_n = 0;
    for (std::size_t r = 0; r < kRobots; ++r)
      for (const auto& p : robots[r])
        for (const auto& x : p.sampleInside(prng, 300)) ++all_n, in += known[0].contains(x);
    std::fprintf(stderr, "bench_bandwidth: %s, %.0f m, --select %.2f: %zu polytopes kept, %zu not; the kept hold %.2f%% of every frame's polytope\n",
                 sc.name.c_str(), sc.range, select, kept_n, skipped, 100.0 * double(in) / double(all_n));
  }
  return t;
}

double obstacleShare(const map::VoxelGrid& g, double z) {
  std::size_t occ = 0, all = 0;
  const auto dims = g.dims();
  const int k = g.indexOf(Vec3(g.origin().x(), g.origin().y(), z)).z();
  for (int j = 1; j < dims.y() - 1; ++j)
    for (int i = 1; i < dims.x() - 1; ++i) {
      ++all;
      occ += g.at({i, j, k}) == map::Occupancy::occupied;
    }
  return 100.0 * double(occ) / double(std::max<std::size_t>(all, 1));
}

// A free start with 0.5 m clear around it, nearest the map's centre at height z.
Vec3 startIn(const map::VoxelGrid& g, double z) {
  const Box3 b = g.bounds();
  const Vec3 c = 0.5 * (b.min + b.max);
  Vec3 best = c;
  double best_d = 1e18;
  for (double y = b.min.y() + 1; y < b.max.y() - 1; y += 0.25)
    for (double x = b.min.x() + 1; x < b.max.x() - 1; x += 0.25) {
      const Vec3 p(x, y, z);
      bool clear = true;
      for (double dx : {-0.5, 0.0, 0.5})
        for (double dy : {-0.5, 0.0, 0.5})
          for (double dz : {-0.3, 0.0, 0.3}) clear = clear && g.state(p + Vec3(dx, dy, dz)) == map::Occupancy::free;
      const double d = (p - c).squaredNorm();
      if (clear && d < best_d) best_d = d, best = p;
    }
  return best;
}

struct Row {
  Scenario sc;
  Totals t;
};

std::string fmtBytes(double b) {
  char s[32];
  if (b >= 1e6) std::snprintf(s, sizeof s, "%.2f MB", b / 1e6);
  else if (b >= 1e3) std::snprintf(s, sizeof s, "%.1f KB", b / 1e3);
  else std::snprintf(s, sizeof s, "%.0f B", b);
  return s;
}

// Two panels, log-scale bytes per meeting: against obstacle density (10 m range) and against sensor range.
void writeSvg(const std::string& path, const std::vector<Row>& rows) {
  struct Series {
    const char* name;
    const char* colour;
    double Totals::*field;
  };
  const std::vector<Series> series = {{"mmm packets", "#d62728", &Totals::packet},  {"GMM, |Z| = lidar returns", "#1f77b4", &Totals::gmm},
                                      {"OctoMap .bt", "#2ca02c", &Totals::bt},      {"voxels, 5 B", "#9467bd", &Totals::voxels},
                                      {"facets, 52 B", "#8c564b", &Totals::facets}, {"POLY, plain", "#7f7f7f", &Totals::plain},
                                      {"GMM, |Z| = 28,800", "#9ecae1", &Totals::gmm_frame}};
  std::ostringstream s;
  const int W = 900, H = 450, top = 40, bottom = 350, left0 = 70, pw = 340, gap = 110;
  s << "<svg xmlns='http://www.w3.org/2000/svg' width='" << W << "' height='" << H << "' font-family='sans-serif' font-size='12'>\n";
  s << "<rect width='100%' height='100%' fill='white'/>\n";
  const double lo = 2, hi = 8;  // log10 bytes
  auto yOf = [&](double v) { return bottom - (std::log10(std::max(v, 100.0)) - lo) / (hi - lo) * (bottom - top); };
  for (int panel = 0; panel < 2; ++panel) {
    std::vector<const Row*> pts;
    for (const auto& r : rows)
      if (r.sc.seeded && (panel == 0 ? r.sc.range == 10 : r.sc.name.find("medium") != std::string::npos)) pts.push_back(&r);
    if (pts.empty()) continue;
    const int left = left0 + panel * (pw + gap);
    auto xval = [&](const Row* r) { return panel == 0 ? r->sc.density : r->sc.range; };
    double xmin = 1e9, xmax = -1e9;
    for (auto* r : pts) xmin = std::min(xmin, xval(r)), xmax = std::max(xmax, xval(r));
    if (xmax <= xmin) xmax = xmin + 1;
    auto xOf = [&](double v) { return left + (v - xmin) / (xmax - xmin) * pw; };
    s << "<rect x='" << left << "' y='" << top << "' width='" << pw << "' height='" << bottom - top << "' fill='none' stroke='black'/>\n";
    for (int e = int(lo); e <= int(hi); ++e) {
      const double y = yOf(std::pow(10.0, e));
      s << "<line x1='" << left << "' x2='" << left + pw << "' y1='" << y << "' y2='" << y << "' stroke='#ddd'/>"
        << "<text x='" << left - 6 << "' y='" << y + 4 << "' text-anchor='end'>1e" << e << "</text>\n";
    }
    for (auto* r : pts) {
      char lbl[32];
      std::snprintf(lbl, sizeof lbl, panel == 0 ? "%.1f" : "%.0f", xval(r));
      s << "<text x='" << xOf(xval(r)) << "' y='" << bottom + 16 << "' text-anchor='middle'>" << lbl << "</text>\n";
    }
    s << "<text x='" << left + pw / 2 << "' y='" << bottom + 34 << "' text-anchor='middle'>"
      << (panel == 0 ? "obstacle density, % of the floor plan (10 m sensor range)" : "sensor range, m (medium density)") << "</text>\n";
    s << "<text x='" << left << "' y='" << top - 10 << "'>bytes per meeting (log scale)</text>\n";
    for (const auto& se : series) {
      s << "<polyline fill='none' stroke='" << se.colour << "' stroke-width='2' points='";
      for (auto* r : pts) s << xOf(xval(r)) << ',' << yOf(r->t.*se.field / double(r->t.meetings)) << ' ';
      s << "'/>\n";
      for (auto* r : pts)
        s << "<circle cx='" << xOf(xval(r)) << "' cy='" << yOf(r->t.*se.field / double(r->t.meetings)) << "' r='3' fill='" << se.colour << "'/>\n";
    }
  }
  // The legend in two rows under the panels.
  for (std::size_t i = 0; i < series.size(); ++i) {
    const int lx = 20 + int(i % 4) * 220, ly = H - 36 + int(i / 4) * 18;
    s << "<rect x='" << lx << "' y='" << ly - 6 << "' width='14' height='4' fill='" << series[i].colour << "'/><text x='" << lx + 20
      << "' y='" << ly << "'>" << series[i].name << "</text>\n";
  }
  s << "</svg>\n";
  std::ofstream(path) << s.str();
}

}  // namespace

int main(int argc, char** argv) {
  bool quick = false;
  double select = -1;  // no selection
  std::string csv, svg;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--quick") quick = true;
    else if (a == "--csv" && i + 1 < argc) csv = argv[++i];
    else if (a == "--select" && i + 1 < argc) {
      char* end = nullptr;
      const char* text = argv[++i];
      select = std::strtod(text, &end);
      if (end == text || *end != '\0' || !(select >= 0 && select <= 1)) {
        std::fprintf(stderr, "bench_bandwidth: --select %s: a share in [0, 1]\n", text);
        return 64;
      }
    }
    else if (a == "--svg" && i + 1 < argc) svg = argv[++i];
    else {
      std::fprintf(stderr, "usage: bench_bandwidth [--quick] [--select F] [--csv FILE] [--svg FILE]\n");
      return 64;
    }
  }
  const std::size_t per_meeting = quick ? 4 : 10, meetings = quick ? 2 : 3;
  std::vector<Scenario> scenarios;
  const std::vector<std::pair<const char*, int>> densities = {{"sparse", 15}, {"medium", 45}, {"dense", 90}, {"very dense", 150}};
  for (double range : {5.0, 10.0, 15.0})
    for (const auto& [label, obstacles] : densities) {
      if (quick && range != 10.0 && std::string(label) != "medium") continue;
      world::WorldSpec spec;
      spec.size = Vec3(50, 50, 3);
      spec.obstacles = obstacles;
      spec.seed = 3;
      Scenario sc;
      sc.world = world::generateWorld(spec);
      sc.name = std::string("world, ") + label;
      sc.range = range;
      sc.density = obstacleShare(sc.world.grid, sc.world.start.z());
      scenarios.push_back(std::move(sc));
    }
  // The levers on the medium world at 10 m: a coarser range quantum, fewer rays (the library tests'
  // 48 x 5 a ring), both.
  for (int lever = 1; lever <= 3; ++lever) {
    Scenario sc = scenarios[quick ? 2 : 5];  // world, medium, 10 m
    if (lever & 1) sc.sensing.quantum = 0.05;
    if (lever & 2) sc.sensing.rays_h = 48, sc.sensing.rays_v = 5;
    sc.lever = lever == 1 ? "quantum 5 cm" : lever == 2 ? "48 x 5 rays a ring" : "both";
    sc.seeded = false;  // not on the plot's axes
    scenarios.push_back(std::move(sc));
  }
  const std::filesystem::path data = std::filesystem::path(MMM_SOURCE_DIR) / ".." / "shared" / "data";
  for (const auto& [file, z, range] : std::vector<std::tuple<const char*, double, double>>{
           {"fr_078_tidyup.bt", 1.0, 5.0}, {"office_surface.pcd", 1.0, 8.0}, {"pillar.pcd", 1.0, 8.0}}) {
    if (!std::filesystem::exists(data / file)) {
      std::fprintf(stderr, "bench_bandwidth: %s not found in %s: skipped\n", file, data.string().c_str());
      continue;
    }
    Scenario sc;
    sc.world.grid = map::loadMap((data / file).string());
    sc.world.start = startIn(sc.world.grid, z);
    sc.name = file;
    sc.range = range;
    sc.seeded = false;
    sc.density = obstacleShare(sc.world.grid, z);
    scenarios.push_back(std::move(sc));
  }

  std::vector<Row> rows;
  std::printf("| scenario | range | density | frames | rays/frame | lidar returns/frame | mmm packets | ZPVX (1.5) | ZPLY (no grid) | GMM | GMM, 28,800 | .bt | .bt of the polytopes | voxels 5 B | facets 52 B | POLY plain | zlib ranges | GMM / mmm | GMM 28,800 / mmm | .bt / mmm | voxels / mmm |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (const auto& sc : scenarios) {
    const auto t0 = std::chrono::steady_clock::now();
    const Totals t = run(sc, per_meeting, meetings, select);
    const double m = double(t.meetings);
    const std::string name = sc.lever.empty() ? sc.name : sc.name + " (" + sc.lever + ")";
    std::printf("| %s | %.0f m | %.1f%% | %zu | %.0f | %.0f | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %.1f | %.1f | %.1f | %.0f |\n", name.c_str(), sc.range,
                sc.density, t.frames, double(t.rays) / double(t.polytopes), double(t.returns) / double(t.frames),
                fmtBytes(t.packet / m).c_str(), fmtBytes(t.packet_zpvx / m).c_str(), fmtBytes(t.packet_zply / m).c_str(), fmtBytes(t.gmm / m).c_str(), fmtBytes(t.gmm_frame / m).c_str(), fmtBytes(t.bt / m).c_str(), fmtBytes(t.bt_polytopes / m).c_str(), fmtBytes(t.voxels / m).c_str(),
                fmtBytes(t.facets / m).c_str(), fmtBytes(t.plain / m).c_str(), fmtBytes(t.zlib_ranges / m).c_str(), t.gmm / t.packet,
                t.gmm_frame / t.packet, t.bt / t.packet, t.voxels / t.packet);
    std::fflush(stdout);
    std::fprintf(stderr, "bench_bandwidth: %s, %.0f m: %.1f s\n", sc.name.c_str(), sc.range,
                 std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    rows.push_back({sc, t});
  }
  if (!csv.empty()) {
    std::ofstream out(csv);
    out << "scenario,range_m,density_pct,meetings,frames,rays,lidar_returns,packet_B,packet_zpvx_B,packet_zply_B,gmm_B,gmm_frame_B,bt_B,bt_polytopes_B,voxels_B,facets_B,poly_plain_B,zlib_ranges_B\n";
    for (const auto& r : rows)
      out << '"' << r.sc.name << (r.sc.lever.empty() ? "" : " (" + r.sc.lever + ")") << "\"," << r.sc.range << ',' << r.sc.density << ',' << r.t.meetings << ',' << r.t.frames << ',' << r.t.rays << ','
          << r.t.returns << ',' << r.t.packet << ',' << r.t.packet_zpvx << ',' << r.t.packet_zply << ',' << r.t.gmm << ',' << r.t.gmm_frame << ',' << r.t.bt << ',' << r.t.bt_polytopes << ',' << r.t.voxels << ',' << r.t.facets << ',' << r.t.plain
          << ',' << r.t.zlib_ranges << '\n';
  }
  if (!svg.empty()) writeSvg(svg, rows);
  return 0;
}
