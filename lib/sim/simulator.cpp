#include "sim/simulator.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <fstream>
#include <random>
#include <set>
#include <sstream>

#include "core/crc32.hpp"
#include "core/error.hpp"
#include "core/file_io.hpp"
#include "formats/container.hpp"
#include "formats/packet.hpp"
#include "formats/records.hpp"
#include "freespace/cast_polytope.hpp"
#include "freespace/star_convex_polytope.hpp"
#include "frontier/environment_library.hpp"
#include "merge/library_merge.hpp"
#include "plan/mission.hpp"
#include "plan/plan_library.hpp"
#include "plan/pose_graph.hpp"
#include "sfi/super_frontier_information.hpp"
#include "sim/coverage.hpp"
#include "sim/frontier_assignment.hpp"

namespace mmm::sim {

namespace {

using json = nlohmann::json;
using formats::LibraryFile;

// Doubles written so that they read back exactly (the record is replayed by pipelines/explore-round.sh).
std::string exact(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}
std::string exact(const Vec3& p) { return exact(p.x()) + "," + exact(p.y()) + "," + exact(p.z()); }
json point(const Vec3& p) { return json::array({p.x(), p.y(), p.z()}); }

// Adds the time until it goes out of scope to a SimTimings field.
class Stopwatch {
 public:
  explicit Stopwatch(double& into) : into_(into), t0_(std::chrono::steady_clock::now()) {}
  ~Stopwatch() { into_ += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0_).count(); }
  Stopwatch(const Stopwatch&) = delete;
  Stopwatch& operator=(const Stopwatch&) = delete;

 private:
  double& into_;
  std::chrono::steady_clock::time_point t0_;
};

// A robot's copy of a mission: participants only ever shrink (released or presumed lost), so copies
// of the same mission are reconciled by intersection.
struct Mission {
  std::uint32_t id = 0;
  plan::MissionFile file;
  std::vector<std::uint32_t> participants;  // ascending
  Vec3 position() const { return file.meeting_position; }
  double time() const { return file.meeting_time; }
};

struct Robot {
  std::uint32_t id = 0;
  Vec3 position = Vec3::Zero();
  bool alive = true;
  frontier::EnvironmentLibrary lib;
  formats::SfiRecords sfi;
  std::deque<Mission> missions;         // in the order they are due
  std::optional<plan::RouteFile> route;
  std::optional<plan::RouteFile> previous;  // the last route planned: the next plan's warm start
  plan::PoseGraphCache graphs;          // the pose graph of `lib`, updated by each lonely plan
  // (MMM) The legs of its routes the ground truth stopped it on: its lonely plans never take them again.
  std::vector<plan::BlockedLeg> blocked_legs;
  std::size_t next = 1;                 // the next polyline vertex to head for
  std::optional<double> arrived;        // when it reached the end of its route (the rendezvous)
  double since_sense = 0;
  std::set<std::uint32_t> known_lost;
  std::vector<std::uint32_t> group;     // its communication group at the last step
  std::optional<formats::VersionVector> failed_plan_at;  // versions when a mission could not be planned
  std::vector<std::pair<double, Vec3>> trajectory;
  // The baselines (--method burgard|rooker|global; the target is the end of the route): (rooker)
  // how long the robot has waited for its team and whether it is closing up on the anchor.
  double waited = 0;
  bool closing_up = false;
  double close_to = 0;     // how near it closes up, metres
  bool contracting = false;  // closing up straight along its radio link (when the path there is blocked)
  // Where its last step was blocked, and the targets it gave up: blocked twice at one place, the way
  // found again is the same (its library cannot show what stops it), so the target is dropped.
  std::optional<Vec3> blocked_at;
  std::vector<Vec3> given_up;
  // Polytopes from peers since its SFI was last brought up to date: the frontiers then (the SFI is
  // updated when it is next needed, not on every packet).
  std::optional<std::vector<frontier::FrontierFacet>> stale_since;
  sfi::ViewpointFailures viewpoint_failures;  // its library only grows: failed searches are not run again for nothing
  double distance = 0, alone = 0, alive_time = 0;
  std::size_t scans = 0;
};

class Simulation {
 public:
  Simulation(const map::VoxelGrid& world, std::string name, const SimOptions& o) : world_(world), name_(std::move(name)), o_(o), rng_(o.seed), fault_rng_(o.seed ^ 0x9e3779b97f4a7c15ull) {
    validate();
    star_ = o.star;
    const double z = o.start.z();
    const double z0 = star_.band ? star_.band->first : z - 1, z1 = star_.band ? star_.band->second : z + 1;
    CoverageOptions co;
    co.cell = o.coverage_cell;
    co.clearance = o.clearance;
    co.z_min = z0, co.z_max = z1;
    coverage_.emplace(world, o.start, co);
    // The libraries' region is the world in plan and the counted band in height, and every scan
    // samples that band whatever the robot's height (DESIGN.md section 4: heights within the field of
    // view and the region's height band). With the world's whole height, robots went to clear
    // frontiers above the band that no coverage counts; with each scan's band following its robot,
    // the band's top could stay unseen with no frontier inside the region pointing at it.
    Box3 region = world.bounds();
    region.min.z() = std::max(region.min.z(), z0);
    region.max.z() = std::min(region.max.z(), z1);
    if (!(region.min.z() < region.max.z()))
      throw UsageError("the sensed height band " + std::to_string(z0) + ".." + std::to_string(z1) + " m does not meet the world");
    region_ = region;
    z_min_ = region.min.z(), z_max_ = region.max.z();
    if (!star_.band) star_.band = std::pair{z_min_, z_max_};
    for (std::size_t k = 0; k < o.robots; ++k) {
      Robot r;
      r.id = std::uint32_t(k + 1);
      r.position = startOf(k);
      r.lib = frontier::EnvironmentLibrary(r.id, region_);
      r.lib.setVoxels(voxels());
      r.trajectory.push_back({0.0, r.position});
      robots_.push_back(std::move(r));
    }
    if (!o.record_dir.empty()) {
      std::filesystem::create_directories(std::filesystem::path(o.record_dir) / "meetings");
      std::filesystem::create_directories(std::filesystem::path(o.record_dir) / "routes");
      events_.open(std::filesystem::path(o.record_dir) / "events.txt");
      if (!events_) throw Error(ExitCode::cant_create, o.record_dir + ": cannot write events.txt");
      events_ << "# mmm-sim record: world " << name_ << ", " << o.robots << " robots, seed " << o.seed << "\n"
              << "# what happened, in order, for pipelines/explore-round.sh to replay with the binaries\n"
              << "region " << exact(region_->min) << "," << exact(region_->max) << "\n"
              << "options sensor_range " << exact(o.star.range) << " passes " << o.passes << " extra_time " << exact(o.extra_time)
              << " strategy " << (o.strategy == plan::MeetingStrategy::nearest ? "nearest" : o.strategy == plan::MeetingStrategy::shortest ? "shortest" : "furthest")
              << " min_area " << exact(o.min_area) << " discount " << exact(o.discount) << " urgency " << exact(o.urgency) << "\n";
    }
  }

  json run(const std::function<void(const Progress&)>& progress) {
    double t = 0;
    std::string end = "time_limit";
    for (auto& r : robots_) sense(r, t);
    curve_.push_back({0.0, coverage_->coverage()});
    communicate(t);
    double next_sample = 10;
    while (true) {
      if (coverage_->coverage() >= o_.target) {
        end = "coverage";
        break;
      }
      if (o_.stop_after_meetings && meetings_.size() >= *o_.stop_after_meetings) {
        end = "meetings";
        break;
      }
      if (t >= o_.time_limit - 1e-9) break;
      if (std::none_of(robots_.begin(), robots_.end(), [](const Robot& r) { return r.alive && (r.route || !r.missions.empty()); })) {
        end = "stalled";
        break;
      }
      const double t1 = t + o_.dt;
      for (auto& r : robots_) {
        if (!r.alive) continue;
        for (const auto& f : o_.failures)
          if (f.robot == r.id && f.time <= t1 + 1e-12) r.alive = false;
        if (!r.alive) continue;
        if (standingStill(r, t)) {
          r.alive_time += o_.dt;
          continue;
        }
        if (o_.method == "rooker") {
          if (convoy_ && r.id != anchor()) r.contracting = true;
          moveKeepingTheTeam(r, t);
        }
        else move(r, t);
      }
      t = t1;
      communicate(t);
      if (o_.method == "rooker") watchProgress(t);
      for (double c = coverage_->coverage(); t >= next_sample - 1e-9; next_sample += 10) curve_.push_back({next_sample, c});
      for (auto c : {0.90, 0.95, 0.99})
        if (!reached_.count(c) && coverage_->coverage() >= c) reached_[c] = t;
      if (progress) progress(Progress{t, coverage_->coverage(), meetings_.size(), o_.time_limit});
    }
    if (progress) progress(Progress{t, coverage_->coverage(), meetings_.size(), o_.time_limit});
    for (auto c : {0.90, 0.95, 0.99})
      if (!reached_.count(c) && coverage_->coverage() >= c) reached_[c] = t;
    for (auto& r : robots_) ensureSfi(r);  // what each robot holds, as it would write it
    return report(t, end);
  }

 private:
  void validate() const {
    auto bad = [](const std::string& m) { throw UsageError(m); };
    if (o_.robots < 1 || o_.robots > 64) bad("--robots must be in [1, 64]");
    if (o_.method != "mmm" && o_.method != "burgard" && o_.method != "rooker" && o_.method != "global")
      bad("--method " + o_.method + ": one of mmm, burgard, rooker, global");
    for (auto [v, lo, hi, n] : {std::tuple{o_.comm_range, 0.0, 1e4, "--comm-range"}, {o_.speed, 1e-3, 100.0, "--speed"},
                                {o_.time_limit, 0.0, 1e7, "--time-limit"}, {o_.packet_loss, 0.0, 0.9, "--packet-loss"},
                                {o_.dt, 1e-3, 10.0, "--dt"}, {o_.sense_every, 0.1, 100.0, "--sense-every"},
                                {o_.extra_time, 0.0, 1e5, "--extra-time"}, {o_.meeting_timeout, 0.0, 1e5, "--meeting-timeout"},
                                {o_.target, 0.01, 2.0, "--target"}, {o_.min_area, 0.0, 1e6, "--min-area"},
                                {o_.discount, 0.0, 1e7, "--discount"}, {o_.urgency, 0.0, 1e7, "--urgency"}})
      if (!std::isfinite(v) || v < lo || v > hi) bad(std::string(n) + " must be in [" + exact(lo) + ", " + exact(hi) + "]");
    if (!o_.start.allFinite()) bad("--start must be finite");
    for (const auto& f : o_.failures)
      if (f.robot < 1 || f.robot > o_.robots || !std::isfinite(f.time) || f.time < 0)
        bad("--fail-robot: robot " + std::to_string(f.robot) + " at " + exact(f.time) + " s: no such robot or time");
    for (const auto& d : o_.delays)
      if (d.robot < 1 || d.robot > o_.robots || !std::isfinite(d.time) || d.time < 0 || !std::isfinite(d.duration) || d.duration <= 0)
        bad("--delay-robot: robot " + std::to_string(d.robot) + " at " + exact(d.time) + " s for " + exact(d.duration) +
            " s: no such robot, time or duration");
    for (auto [v, n] : {std::pair{o_.duplicate, "--duplicate"}, {o_.reorder, "--reorder"}})
      if (!std::isfinite(v) || v < 0 || v > 0.9) bad(std::string(n) + " must be in [0, 0.9]");
    freespace::validateOptions(o_.star);
    if (world_.state(o_.start) != map::Occupancy::free)
      throw DataError(name_, "the start " + exact(o_.start) + " is not free space in the world (" +
                                 map::occupancyName(world_.state(o_.start)) + ")");
  }

  // Robots start together: side by side along x, 0.5 m apart, where that is free and in sight of the start.
  Vec3 startOf(std::size_t k) const {
    const double off = (double(k) - double(o_.robots - 1) / 2) * 0.5;
    const Vec3 p = o_.start + Vec3(off, 0, 0);
    return segmentFree(o_.start, p) ? p : o_.start;
  }

  bool segmentFree(const Vec3& a, const Vec3& b) const {
    const Vec3 d = b - a;
    const double len = d.norm();
    if (len < 1e-12) return world_.state(a) == map::Occupancy::free;
    const auto hit = world_.castRay(a, d / len, len);
    return hit.stop == map::Occupancy::free;
  }

  // ---- a robot's own stages ----------------------------------------------------------------------

  // mmm-star, mmm-frontier, mmm-cluster, mmm-viewpoint, exactly as the tools chain them.
  void sense(Robot& r, double t) {
    freespace::StarConvexPolytope poly;
    const std::uint32_t seq = formats::nextSequence(r.lib.versions(), r.id);
    {
      Stopwatch w(timings_.scan);
      freespace::castPolytope(world_, name_, r.position, 0.0, star_, {r.id, seq, t}, nullptr, &poly);
    }
    if (events_.is_open()) events_ << "scan " << r.id << " " << seq << " " << exact(t) << " " << exact(r.position) << "\n";
    Box3 box;
    for (const auto& v : poly.vertices) box.extend(v);
    const auto before = r.stale_since ? std::move(*r.stale_since) : r.sfi.has_clusters ? r.lib.frontiers() : std::vector<frontier::FrontierFacet>{};
    r.stale_since.reset();
    std::optional<Stopwatch> w(timings_.library);
    const auto added = r.lib.add(std::move(poly), "robot " + std::to_string(r.id));
    w.reset();
    ++r.scans;
    r.since_sense = 0;
    if (!added.duplicate) {
      const std::size_t idx = r.lib.size() - 1;
      Stopwatch c(timings_.coverage);
      coverage_->markSeen(
          box, r.id - 1, [&](const Vec3& x) { return r.lib.polytopeContains(idx, x); },
          [&](const Vec3& x) { return r.lib.contains(x, std::pair{r.id, seq}); });
    }
    refreshSfi(r, before);
    if (!mmm() && !exchanging_ && !added.duplicate) share(r, t);
  }

  bool mmm() const { return o_.method == "mmm"; }

  // The voxel grid every robot's polytopes were cast in (the world's): each library names it (VGRD),
  // as mmm-star's files do, so that packets carry it (ZPVC) and their ranges are predicted from voxel
  // faces. The same polytopes arrive, in fewer bytes.
  std::optional<formats::VoxelFaces> voxels() const { return freespace::voxelFacesOf(world_, star_.margin); }

  void refreshSfi(Robot& r, const std::vector<frontier::FrontierFacet>& before) {
    Stopwatch w(timings_.sfi);
    const auto after = r.lib.frontiers();
    sfi::reconcile(r.sfi, before, after);
    sfi::updateClusters(r.sfi, after, sfi::ClusteringOptions{}, sfi::Eigensolver::automatic);
    const sfi::LibraryFreeSpace known(r.lib);
    sfi::updateViewpoints(r.sfi, known, sfi::ViewpointOptions{}, z_min_, z_max_, sfi::viewingElevationLimit(r.lib), &r.viewpoint_failures);
  }

  // The length of the rest of the robot's route, from where it stands.
  static double restOfRoute(const Robot& r) {
    if (!r.route || r.next >= r.route->polyline.size()) return 0;
    const auto& pl = r.route->polyline;
    double rest = (pl[r.next] - r.position).norm();
    for (std::size_t k = r.next + 1; k < pl.size(); ++k) rest += (pl[k] - pl[k - 1]).norm();
    return rest;
  }

  // mmm-plan lonely toward the first mission held (the baselines: a new target). `blocked`: the
  // route held ran into the ground truth here.
  void replan(Robot& r, double t, bool blocked = false, bool blocked_again = false) {
    if (!mmm()) {
      // A target is kept until it is reached or explored (Burgard 2005); the way there is found
      // again on the grown library. A baseline robot blocked twice where it stands gives it up (else
      // it scans and is blocked again every step, to the time limit, as a Rooker run was).
      const auto goal = goalOf(r);
      if (goal && blocked_again) r.given_up.push_back(*goal);
      if (goal && !blocked_again && !r.closing_up && (r.position - *goal).norm() > 1e-6 && stillATarget(r, *goal)) {
        const auto path = r.graphs.update(r.lib).pathsFrom(r.position, {*goal});
        if (path[0].length != plan::kUnreachable) {
          // The rest of the way held is still free in the library (it only grows), so a new way is
          // taken only when it is shorter: else a robot can turn back and forth forever between two
          // scans, each one's way to the target passing by the other's origin.
          if (!blocked && restOfRoute(r) <= path[0].length + 1e-9) return;
          setRoute(r, path[0], t, r.route ? r.route->visits.front().super_viewpoint : 0, r.route ? float(r.route->value) : 0.f);
          return;
        }
      }
      chooseTargets({r.id}, t);
      return;
    }
    r.route.reset();
    r.next = 1;
    r.arrived.reset();
    if (r.missions.empty()) return;
    const Mission& m = r.missions.front();
    plan::MissionFile mf = m.file;
    // Routes of robots presumed lost do not keep their super viewpoints from anyone.
    std::erase_if(mf.routes, [&](const plan::MissionRoute& mr) { return mr.robot != r.id && r.known_lost.count(mr.robot); });
    plan::LonelyRequest req;
    req.robot = r.id;
    req.position = r.position;
    req.now = t;
    req.solve.pass_limit = o_.passes;
    req.min_area = o_.min_area;
    req.discount = o_.discount;
    req.urgency = o_.urgency;
    req.graphs = &r.graphs;
    // The route held (r.previous) is driven on when the plan comes back late and its rest still makes
    // the meeting (plan::LonelyRequest::hold), unless it ran into the ground truth here.
    req.hold = !blocked;
    req.blocked = r.blocked_legs;
    req.mission_name = "mission " + std::to_string(m.id);
    const std::size_t plan_index = plans_recorded_;
    if (events_.is_open()) {
      ++plans_recorded_;
      events_ << "plan " << r.id << " " << exact(t) << " " << exact(r.position) << " " << m.id << (blocked ? " blocked" : "") << "\n";
    }
    try {
      Stopwatch w(timings_.lonely);
      r.route = plan::planLonelyRoute(r.lib, r.sfi, mf, req, r.previous ? &*r.previous : nullptr,
                                      "robot " + std::to_string(r.id) + "'s library");
    } catch (const DataError& e) {
      plan_errors_.push_back({{"time", t}, {"robot", r.id}, {"error", e.what()}});
      return;
    }
    r.previous = r.route;  // the warm start, as robot-step.sh keeps its route file
    if (!o_.record_dir.empty()) {
      char stem[48];
      std::snprintf(stem, sizeof stem, "%05zu-robot-%u.mmm", plan_index, r.id);
      writeOutput((std::filesystem::path(o_.record_dir) / "routes" / stem).string(), plan::writeRouteFile(*r.route));
    }
    if (r.next >= r.route->polyline.size()) r.arrived = t;  // already at the rendezvous
  }

  // Blocked again where it stands, a scan shows nothing new: none is made.
  void senseAndReplan(Robot& r, double t, bool blocked = false, bool blocked_again = false) {
    if (!blocked_again) sense(r, t);
    replan(r, t, blocked, blocked_again);
  }

  // Moves along the route for one step, checking every segment against the ground truth; scans
  // every `sense_every` metres and at each visited super viewpoint.
  // `max_step` (metres) shortens the step: Rooker's robot takes a part of it that keeps the team.
  void move(Robot& r, double t, double max_step = std::numeric_limits<double>::infinity()) {
    r.alive_time += o_.dt;
    const double budget = std::min(o_.speed * o_.dt, max_step);
    double left = budget;
    // Rooker checks the step's end before it is taken (stepAhead): the step ends at the first scan,
    // after which the way on was not checked. A robot with no team mate alive has no team to keep,
    // and drives the whole step as Burgard's does.
    const bool one_leg = o_.method == "rooker" && std::count_if(robots_.begin(), robots_.end(), [](const Robot& q) { return q.alive; }) > 1;
    const std::size_t scans_before = r.scans;
    while (left > 1e-12 && r.route && r.next < r.route->polyline.size() && !(one_leg && r.scans != scans_before)) {
      const auto& pl = r.route->polyline;
      const Vec3 target = pl[r.next];
      const Vec3 d = target - r.position;
      const double len = d.norm();
      const double now = t + (budget - left) / o_.speed;
      if (len < 1e-9) {
        arriveAt(r, now);
        continue;
      }
      const double step = std::min({left, len, std::max(o_.sense_every - r.since_sense, 1e-6)});
      const Vec3 to = step >= len ? target : Vec3(r.position + d / len * step);
      if (!segmentFree(r.position, to)) {
        // The polytopes' sampling clipped a corner: stop here, look again and replan from here.
        ++blocked_;
        const bool again = r.blocked_at && (*r.blocked_at - r.position).norm() < 1e-6;
        r.blocked_at = r.position;
        if (mmm()) {
          // The way planned again from here would be this one (the library holds it free): cut it
          // from the robot's pose graph for good. (The baselines give their target up instead.)
          const plan::BlockedLeg leg{r.position, target};
          if (!std::count(r.blocked_legs.begin(), r.blocked_legs.end(), leg)) {
            r.blocked_legs.push_back(leg);
            if (events_.is_open()) events_ << "blocked " << r.id << " " << exact(leg.at) << " " << exact(leg.toward) << "\n";
          }
        }
        senseAndReplan(r, now, true, again && !mmm());
        break;
      }
      r.position = to;
      left -= step;
      r.since_sense += step;
      r.distance += step;
      const double at = t + (budget - left) / o_.speed;
      if (step >= len) {
        r.trajectory.push_back({at, r.position});
        arriveAt(r, at);
      } else if (r.since_sense >= o_.sense_every - 1e-9) {
        r.trajectory.push_back({at, r.position});
        senseAndReplan(r, at);
      }
    }
    if (r.trajectory.back().second != r.position) r.trajectory.push_back({t + (budget - left) / o_.speed, r.position});
  }

  // Reached polyline vertex r.next at time `at`.
  void arriveAt(Robot& r, double at) {
    const auto& route = *r.route;
    const Vec3 p = route.polyline[r.next];
    ++r.next;
    if (r.next >= route.polyline.size()) {
      r.arrived = at;
      if (r.since_sense > 1e-9) sense(r, at);  // look around at the rendezvous (the target); the route is done
      if (!mmm()) replan(r, at);               // the baselines: the next target
      return;
    }
    // A super viewpoint reached: look from it (unless this is where the last scan was made).
    if (r.since_sense > 1e-6)
      for (const auto& v : route.visits)
        if ((v.position - p).norm() < 1e-6) {
          senseAndReplan(r, at);
          return;
        }
  }

  // ---- communication ---------------------------------------------------------------------------

  // The radio: within range and in sight in the ground truth.
  bool linked(const Vec3& a, const Vec3& b) const { return (a - b).norm() <= o_.comm_range && segmentFree(a, b); }

  std::vector<std::vector<std::uint32_t>> groups() const {
    const std::size_t n = robots_.size();
    if (o_.method == "global") {  // the reference: everyone hears everyone, everywhere
      std::vector<std::uint32_t> all;
      for (const auto& r : robots_)
        if (r.alive) all.push_back(r.id);
      return {all};
    }
    std::vector<std::size_t> parent(n);
    for (std::size_t i = 0; i < n; ++i) parent[i] = i;
    std::function<std::size_t(std::size_t)> find = [&](std::size_t i) { return parent[i] == i ? i : parent[i] = find(parent[i]); };
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t j = i + 1; j < n; ++j) {
        if (!robots_[i].alive || !robots_[j].alive) continue;
        if (linked(robots_[i].position, robots_[j].position)) parent[find(j)] = find(i);
      }
    std::map<std::size_t, std::vector<std::uint32_t>> by_root;
    for (std::size_t i = 0; i < n; ++i)
      if (robots_[i].alive) by_root[find(i)].push_back(robots_[i].id);
    std::vector<std::vector<std::uint32_t>> out;
    for (auto& [root, g] : by_root) out.push_back(std::move(g));
    std::sort(out.begin(), out.end());
    return out;
  }

  Robot& robot(std::uint32_t id) { return robots_[id - 1]; }
  const Robot& robot(std::uint32_t id) const { return robots_[id - 1]; }

  void communicate(double t) {
    for (const auto& g : groups()) {
      bool changed = false;
      for (auto id : g) changed |= robot(id).group != g;
      handleGroup(g, changed, t);
      for (auto id : g) {
        Robot& r = robot(id);
        r.group = g;
        if (g.size() == 1 && t > 0) r.alone += o_.dt;
      }
    }
  }

  // Expected participants of mission `id` as the group knows it: the intersection of the copies its
  // members hold, less the robots the group presumes lost.
  std::vector<std::uint32_t> expected(const std::vector<std::uint32_t>& g, std::uint32_t mission) {
    std::optional<std::vector<std::uint32_t>> parts;
    std::set<std::uint32_t> lost;
    for (auto id : g) {
      const Robot& r = robot(id);
      lost.insert(r.known_lost.begin(), r.known_lost.end());
      for (const auto& m : r.missions)
        if (m.id == mission) {
          if (!parts) parts = m.participants;
          else {
            std::vector<std::uint32_t> both;
            std::set_intersection(parts->begin(), parts->end(), m.participants.begin(), m.participants.end(), std::back_inserter(both));
            parts = both;
          }
        }
    }
    std::vector<std::uint32_t> out;
    for (auto p : parts.value_or(std::vector<std::uint32_t>{}))
      if (!lost.count(p) || std::count(g.begin(), g.end(), p)) out.push_back(p);
    return out;
  }

  static bool within(const std::vector<std::uint32_t>& a, const std::vector<std::uint32_t>& g) {
    return std::all_of(a.begin(), a.end(), [&](std::uint32_t x) { return std::count(g.begin(), g.end(), x) != 0; });
  }

  // Whether the robots `p` were apart at the last step (not all in one group): they came together now.
  bool cameTogether(const std::vector<std::uint32_t>& p) {
    return std::any_of(p.begin(), p.end(), [&](std::uint32_t id) { return !within(p, robot(id).group); });
  }

  void handleGroup(const std::vector<std::uint32_t>& g, bool changed, double t) {
    if (!mmm()) {
      // The baselines: robots that come within range share their maps and choose their targets
      // together (Burgard 2005, limited communication: coordination within the group in range).
      // Only when someone joins: a robot leaving the group changes nothing the others know.
      bool joined = false;
      for (auto id : g) joined |= !within(g, robot(id).group);
      if (!joined) return;
      if (g.size() >= 2) exchange(g, t, "contact");
      for (auto id : g) robot(id).group = g;
      chooseTargets(g, t);
      return;
    }
    // What is due: missions whose every expected participant is here and holds it first.
    bool exchanged = false;
    const std::size_t meetings_before = meetings_.size();
    auto exchangeOnce = [&](const char* why) {
      if (exchanged || g.size() < 2) return;
      exchange(g, t, why);
      exchanged = true;
    };
    // Robots without any mission (the start; a robot left alone with nothing planned) hold a first meeting.
    std::vector<std::uint32_t> free_robots;
    for (auto id : g) {
      const Robot& r = robot(id);
      if (r.missions.empty() && (!r.failed_plan_at || *r.failed_plan_at != r.lib.versions())) free_robots.push_back(id);
    }
    if (!free_robots.empty() && (changed || free_robots.size() == g.size())) {
      exchangeOnce("meeting");
      meet(g, free_robots, std::nullopt, t, "first");
    }
    std::set<std::uint32_t> done;
    for (auto id : g) {
      if (robot(id).missions.empty()) continue;
      const std::uint32_t mid = robot(id).missions.front().id;
      // A mission planned in this step is not due in it.
      if (robot(id).missions.front().file.now >= t - 1e-12 || !done.insert(mid).second) continue;
      const auto exp = expected(g, mid);
      std::vector<std::uint32_t> present;
      for (auto p : exp)
        if (std::count(g.begin(), g.end(), p) && !robot(p).missions.empty() && robot(p).missions.front().id == mid) present.push_back(p);
      if (present.empty()) continue;
      const Mission m = robot(present.front()).missions.front();
      const bool all = present.size() == exp.size();
      const bool at_rendezvous = std::all_of(present.begin(), present.end(), [&](std::uint32_t p) { return robot(p).arrived.has_value(); });
      if (all && (at_rendezvous || (exp.size() >= 2 && cameTogether(present)))) {
        exchangeOnce("meeting");
        meet(g, present, m, t, at_rendezvous ? "mission" : "early");
      } else if (!all && present.size() >= 2 && cameTogether(present)) {
        exchangeOnce("accidental");
        accidental(g, present, m, t);
      } else if (!all && at_rendezvous && t >= m.time() + o_.meeting_timeout - 1e-9) {
        // The absent are presumed lost: the meeting goes on with the robots here.
        for (auto p : exp)
          if (!std::count(present.begin(), present.end(), p))
            for (auto q : g) robot(q).known_lost.insert(p);
        exchangeOnce("meeting");
        meet(g, present, m, t, "timeout");
      }
    }
    if (changed && g.size() >= 2) exchangeOnce("contact");
    // Everyone whose library or missions changed plans its way again, once.
    if (exchanged || meetings_.size() != meetings_before)
      for (auto id : g) replan(robot(id), t);
  }

  // ---- meetings --------------------------------------------------------------------------------

  void countBytes(const Bytes& b, json& by_type) {
    std::uint64_t payload = 0;
    for (const auto& c : formats::parseStream(b, "<packet>"))
      for (const auto& ch : c.chunks) {
        const std::string k = formats::typeName(ch.type);
        by_type[k] = by_type.value(k, std::uint64_t(0)) + ch.payload.size();
        payload += ch.payload.size();
      }
    by_type["framing"] = by_type.value("framing", std::uint64_t(0)) + (b.size() - payload);
  }

  bool standingStill(const Robot& r, double t) const {
    return std::any_of(o_.delays.begin(), o_.delays.end(), [&](const RobotDelay& d) {
      return d.robot == r.id && t >= d.time - 1e-12 && t < d.time + d.duration - 1e-12;
    });
  }

  // The radio's duplicates and overtakings draw from their own generator, so that faults that change
  // nothing a robot knows leave the rest of the run (losses, the planners' orders) exactly as it was.
  bool coin(double p) { return p > 0 && std::uniform_real_distribution<double>(0, 1)(fault_rng_) < p; }

  // A packet that got through: into the receiver's inbox, and (the radio's faults) once more right
  // after itself, or as a copy held back for the receiver's next exchange. Copies count their bytes.
  void deliver(const Bytes& pb, std::uint32_t to, std::vector<merge::NamedPacket>& inbox, const std::string& name,
               json& by_type, std::uint64_t& bytes) {
    auto p = formats::readPacketFile(formats::parseContainer(pb, "<packet>"), "<packet>");
    const bool twice = coin(o_.duplicate), late = coin(o_.reorder);
    if (late) {
      late_[to].push_back({p, name + ", overtaken"});
      ++late_packets_;
      countBytes(pb, by_type);
      bytes += pb.size();
    }
    if (twice) {
      inbox.push_back({p, name + ", duplicate"});
      ++duplicated_packets_;
      countBytes(pb, by_type);
      bytes += pb.size();
    }
    inbox.insert(inbox.end() - (twice ? 1 : 0), {std::move(p), name});
  }

  // A polytope arrives as its rays and is rebuilt the same, bit for bit, by every reader: the one its
  // own robot built (in that robot's library), with its MeshTable, can be shared instead of built
  // once more.
  frontier::BuiltPolytope builtByItsRobot(const formats::PolytopeRecord& rec) const {
    if (rec.robot < 1 || rec.robot > robots_.size()) return {};
    return robot(rec.robot).lib.builtPolytope(rec.robot, rec.sequence);
  }

  // What `to` receives in an exchange: the packets of this exchange, then the overtaken copies meant
  // for it. A packet the library refuses (its base not reached) is counted and left out; the others
  // apply. Its SFI is left for the exchange to refresh.
  void receive(Robot& to, std::vector<merge::NamedPacket> inbox) {
    if (auto it = late_.find(to.id); it != late_.end()) {
      for (auto& p : it->second) inbox.push_back(std::move(p));
      late_.erase(it);
    }
    if (inbox.empty()) return;
    const std::string name = "robot " + std::to_string(to.id) + "'s library";
    const merge::BuiltPolytopes built = [&](const formats::PolytopeRecord& rec) { return builtByItsRobot(rec); };
    auto apply = [&](const std::vector<merge::NamedPacket>& ps) {
      const auto rep = merge::applyPackets(to.lib, to.sfi, ps, name, built, false);
      packets_ignored_ += rep.packets_ignored;
    };
    try {
      apply(inbox);
    } catch (const DataError&) {
      // One at a time, so that one bad packet does not keep the good ones out.
      for (const auto& p : inbox) {
        try {
          apply({p});
        } catch (const DataError& e) {
          ++packets_refused_;
          packet_errors_.push_back({{"robot", to.id}, {"packet", p.name}, {"error", e.what()}});
        }
      }
    }
  }

  // One transmission: lost with probability packet_loss and sent again (at most 64 tries). Every try counts.
  // `raw`: the record type of bytes that are not a container (the hello's version vector).
  bool transmit(const Bytes& b, json& by_type, std::uint64_t& bytes, const char* raw = nullptr) {
    for (int attempt = 0; attempt < 64; ++attempt) {
      if (raw) by_type[raw] = by_type.value(raw, std::uint64_t(0)) + b.size();
      else countBytes(b, by_type);
      bytes += b.size();
      if (o_.packet_loss <= 0 || std::uniform_real_distribution<double>(0, 1)(rng_) >= o_.packet_loss) return true;
      ++lost_packets_;
    }
    return false;
  }

  LibraryFile fileOf(const Robot& r) const {
    LibraryFile f = r.lib.toFile();
    f.sfi = r.sfi;
    return f;
  }

  // Everyone in `g` looks where it is, sends the host (the lowest id) what it lacks; the host merges
  // and sends each what it lacks. Mission copies and presumed losses are shared too.
  void exchange(const std::vector<std::uint32_t>& g, double t, const char* why) {
    exchanging_ = true;
    for (auto id : g)
      if (robot(id).since_sense > 1e-9) sense(robot(id), t);  // where it is now, unless it scanned here
    exchanging_ = false;
    for (auto id : g) ensureSfi(robot(id));
    Robot& host = robot(g.front());
    json by_type = json::object();
    std::uint64_t bytes = 0;
    std::vector<merge::NamedPacket> in;
    const formats::VersionVector host_v = host.lib.versions();
    for (std::size_t i = 1; i < g.size(); ++i) {
      Robot& m = robot(g[i]);
      // A hello: each side's version vector.
      transmit(formats::encodeVersionVector(host_v), by_type, bytes, "hello");
      transmit(formats::encodeVersionVector(m.lib.versions()), by_type, bytes, "hello");
      const Bytes pb = formats::writePacketFile(merge::makePacket(fileOf(m), host_v, host.id));
      if (!transmit(pb, by_type, bytes)) continue;
      deliver(pb, host.id, in, "packet from robot " + std::to_string(m.id), by_type, bytes);
    }
    std::optional<Stopwatch> w(timings_.exchange);
    // mmm-merge HOST PACKETS... -o HOST, in place (the polytopes each robot has built are kept).
    receive(host, std::move(in));
    if (events_.is_open()) events_ << "exchange " << exact(t) << " " << join(g) << "\n";
    const LibraryFile merged = fileOf(host);
    for (std::size_t i = 1; i < g.size(); ++i) {
      Robot& m = robot(g[i]);
      const Bytes pb = formats::writePacketFile(merge::makePacket(merged, m.lib.versions(), m.id));
      if (!transmit(pb, by_type, bytes)) continue;
      std::vector<merge::NamedPacket> back;
      deliver(pb, m.id, back, "packet from the host", by_type, bytes);
      receive(m, std::move(back));
    }
    // Everyone's SFI as a merge leaves it (mmm-merge): a library the exchange left unchanged (it brought
    // everything the others had, or, standing still, scanned nothing new) may hold an SFI grown scan
    // by scan; a merge leaves a canonical one. The same content, the same SFI: everyone here holds the
    // same bytes. It is a function of the content (the polytopes held, the versions, the SFI's
    // parameters), so robots holding the same content share one computation.
    std::vector<std::uint32_t> done;
    for (auto id : g) {
      Robot& r = robot(id);
      const auto same = std::find_if(done.begin(), done.end(), [&](std::uint32_t o) {
        return merge::sameMergedSfi(robot(o).lib, robot(o).sfi, r.lib, r.sfi);
      });
      r.sfi = same != done.end() ? robot(*same).sfi : merge::mergedSfi(r.lib, r.sfi, "robot " + std::to_string(id) + "'s library");
      done.push_back(id);
    }
    w.reset();
    // Mission copies: the intersection of participants; presumed losses: the union, less who is here.
    std::set<std::uint32_t> lost;
    for (auto id : g) lost.insert(robot(id).known_lost.begin(), robot(id).known_lost.end());
    for (auto id : g) lost.erase(id);
    for (auto id : g) {
      robot(id).known_lost = lost;
      for (auto& m : robot(id).missions) m.participants = expected(g, m.id);
    }
    exchanges_.push_back({{"time", t}, {"robots", g}, {"why", why}, {"bytes", bytes}, {"by_record", by_type}});
    total_bytes_ += bytes;
    addBytes(by_type);
  }

  void addBytes(const json& by_type) {
    for (auto it = by_type.begin(); it != by_type.end(); ++it)
      bytes_by_type_[it.key()] = bytes_by_type_.value(it.key(), std::uint64_t(0)) + it.value().get<std::uint64_t>();
  }

  static std::string join(const std::vector<std::uint32_t>& v) {
    std::string s;
    for (auto x : v) {
      if (!s.empty()) s += ',';
      s += std::to_string(x);
    }
    return s;
  }

  // The host plans the next mission of `parts`; `done`: the mission this meeting completes.
  void meet(const std::vector<std::uint32_t>& g, const std::vector<std::uint32_t>& parts, const std::optional<Mission>& done, double t,
            const char* kind) {
    json entry = {{"id", meetings_.size() + 1}, {"time", t}, {"kind", kind}, {"participants", parts}, {"host", parts.front()}, {"group", g}};
    if (done) {
      entry["mission"] = done->id;
      entry["mission_time"] = done->time();
      entry["rendezvous"] = point(done->position());
      json arrivals = json::object();
      for (auto p : parts) {
        const Robot& r = robot(p);
        arrivals[std::to_string(p)] = r.arrived ? *r.arrived : t;
      }
      entry["arrivals"] = arrivals;
      // The absent whom the participants presume lost (a timeout's, now or earlier): not those an
      // accidental meeting released from the mission, whom a participant's copy may still list.
      std::vector<std::uint32_t> lost;
      for (auto p : done->participants)
        if (!std::count(parts.begin(), parts.end(), p) && robot(parts.front()).known_lost.count(p)) lost.push_back(p);
      entry["presumed_lost"] = lost;
      for (auto p : parts) {
        auto& q = robot(p).missions;
        if (!q.empty() && q.front().id == done->id) q.pop_front();
      }
    }
    plan(parts, g, t, entry);
    meetings_.push_back(std::move(entry));
  }

  // The host (the lowest id) plans a mission for `parts` and hands it out. A participant that holds
  // missions already attends them first (T_c counts the last one, as the paper's (P_l, T_l)).
  void plan(const std::vector<std::uint32_t>& parts, const std::vector<std::uint32_t>& g, double t, json& entry) {
    Robot& host = robot(parts.front());
    // Where the group was and what each participant held (its library's bytes, the owner left out): for checks.
    json positions = json::object(), held = json::object();
    for (auto p : g) positions[std::to_string(p)] = point(robot(p).position);
    for (auto p : parts) {
      LibraryFile f = fileOf(robot(p));
      f.header.owner = 0;
      held[std::to_string(p)] = crc32(formats::writeLibraryFile(f));
    }
    entry["positions"] = positions;
    entry["library_crc"] = held;
    std::vector<plan::RobotState> states;
    json robots_json = json::array();
    for (auto p : parts) {
      const Robot& r = robot(p);
      plan::RobotState s;
      s.id = p;
      s.position = r.position;
      s.speed = o_.speed;
      json rj = {{"id", p}, {"position", point(r.position)}, {"speed", o_.speed}};
      if (!r.missions.empty()) {
        s.last_mission_position = r.missions.back().position();
        s.last_mission_time = r.missions.back().time();
        rj["last_mission"] = {{"position", point(*s.last_mission_position)}, {"time", s.last_mission_time}};
      }
      states.push_back(s);
      robots_json.push_back(rj);
    }
    plan::MeetingRequest req;
    req.strategy = o_.strategy;
    req.solve.pass_limit = o_.passes;
    req.extra_time = o_.extra_time;
    req.now = t;
    req.min_area = o_.min_area;
    const std::uint32_t mission_id = std::uint32_t(meetings_.size() + 1);
    std::optional<plan::MissionFile> mf;
    try {
      Stopwatch w(timings_.mission);
      mf = plan::planMission(host.lib, host.sfi, states, req, "robot " + std::to_string(host.id) + "'s library");
    } catch (const DataError& e) {
      entry["no_mission"] = e.what();
      for (auto p : parts) robot(p).failed_plan_at = robot(p).lib.versions();
    }
    json by_type = json::object();
    std::uint64_t bytes = 0;
    if (mf) {
      const Bytes mb = plan::writeMissionFile(*mf);
      for (auto p : parts) {
        if (p != host.id && !transmit(mb, by_type, bytes)) continue;
        Mission m;
        m.id = mission_id;
        Bytes copy = mb;
        m.file = plan::readMissionFile(formats::parseContainer(copy, "<mission>"), "<mission>");
        m.participants = parts;
        robot(p).missions.push_back(std::move(m));
        robot(p).failed_plan_at.reset();
      }
      entry["next"] = {{"mission", mission_id}, {"rendezvous", point(mf->meeting_position)}, {"time", mf->meeting_time}};
      if (!o_.record_dir.empty()) {
        const auto dir = std::filesystem::path(o_.record_dir) / "meetings";
        char stem[32];
        std::snprintf(stem, sizeof stem, "%03u", mission_id);
        writeOutput((dir / (std::string(stem) + "-mission.mmm")).string(), mb);
        const std::string rj = json{{"robots", robots_json}}.dump(1) + "\n";
        writeOutput((dir / (std::string(stem) + "-robots.json")).string(), Bytes(rj.begin(), rj.end()));
      }
    }
    if (!o_.record_dir.empty()) {
      const auto dir = std::filesystem::path(o_.record_dir) / "meetings";
      for (auto p : parts) {
        char stem[48];
        std::snprintf(stem, sizeof stem, "%03u-robot-%u.mmm", mission_id, p);
        writeOutput((dir / stem).string(), formats::writeLibraryFile(fileOf(robot(p))));
      }
      events_ << "meeting " << mission_id << " " << exact(t) << " " << join(parts) << "\n";
    }
    entry["bytes"] = entry.value("bytes", std::uint64_t(0)) + bytes;
    total_bytes_ += bytes;
    addBytes(by_type);
  }

  // The accidental-meeting rule: the lowest id keeps mission m; the others leave it and meet the keeper after it.
  void accidental(const std::vector<std::uint32_t>& g, const std::vector<std::uint32_t>& present, const Mission& m, double t) {
    const std::uint32_t keeper = present.front();
    std::vector<std::uint32_t> released(present.begin() + 1, present.end());
    for (auto id : g)
      for (auto& c : robot(id).missions)
        if (c.id == m.id) std::erase_if(c.participants, [&](std::uint32_t p) { return std::count(released.begin(), released.end(), p) != 0; });
    for (auto p : released) {
      auto& q = robot(p).missions;
      std::erase_if(q, [&](const Mission& x) { return x.id == m.id; });
    }
    json entry = {{"id", meetings_.size() + 1}, {"time", t}, {"kind", "accidental"}, {"participants", present}, {"host", keeper},
                  {"group", g}, {"mission", m.id}, {"keeps", keeper}, {"released", released}};
    plan(present, g, t, entry);
    meetings_.push_back(std::move(entry));
  }

  // ---- the baselines (--method burgard|rooker|global) -------------------------------------------

  // A new scan goes to everyone in the robot's group at once (the baselines share maps whenever
  // they are in range): a packet of what the peer lacks, added to its library as its own scans are
  // (the frontier set does not depend on the order of additions); its SFI is brought up to date
  // when next needed (ensureSfi). A robot without a target chooses one at once; one on its way
  // checks its target at its own next scan.
  void share(Robot& from, double t) {
    json by_type = json::object();
    std::uint64_t bytes = 0;
    formats::PacketFile packet;
    packet.sender.owner = from.id;
    packet.sender.bounded = from.lib.region().has_value();
    if (from.lib.region()) packet.sender.region = *from.lib.region();
    packet.head = from.lib.versions();
    packet.voxels = voxels();
    for (auto id : from.group) {
      if (id == from.id || !robot(id).alive) continue;
      Robot& q = robot(id);
      packet.recipient = q.id;
      packet.base = q.lib.versions();
      packet.polytopes.clear();
      for (std::size_t i = 0; i < from.lib.size(); ++i)
        if (!q.lib.holds(from.lib.record(i).robot, from.lib.record(i).sequence)) packet.polytopes.push_back(from.lib.record(i));
      if (packet.polytopes.empty()) continue;
      const Bytes pb = formats::writePacketFile(packet);
      if (!transmit(pb, by_type, bytes)) continue;
      {
        Stopwatch w(timings_.exchange);
        const auto got = formats::readPacketFile(formats::parseContainer(pb, "<packet>"), "<packet>");
        if (!q.stale_since) q.stale_since = q.sfi.has_clusters ? q.lib.frontiers() : std::vector<frontier::FrontierFacet>{};
        const std::string source = "packet from robot " + std::to_string(from.id);
        for (const auto& rec : got.polytopes) q.lib.add(rec, source, builtByItsRobot(rec));
        q.lib.raiseVersions(got.head);
      }
      if (!q.route) chooseTargets({q.id}, t);
    }
    total_bytes_ += bytes;
    addBytes(by_type);
  }

  void ensureSfi(Robot& r) {
    if (!r.stale_since) return;
    const auto before = std::move(*r.stale_since);
    r.stale_since.reset();
    refreshSfi(r, before);
  }

  // A baseline robot's target: where its route ends.
  static std::optional<Vec3> goalOf(const Robot& r) {
    if (!r.route || r.route->polyline.empty()) return std::nullopt;
    return r.route->polyline.back();
  }

  std::vector<formats::SuperViewpointRecord> targetsOf(Robot& r) {
    ensureSfi(r);
    return plan::worthVisiting(r.lib, r.sfi, 0.5);
  }

  bool stillATarget(Robot& r, const Vec3& goal) {
    for (const auto& v : targetsOf(r))
      if ((v.position - goal).norm() < 1.0) return true;
    return false;
  }

  // Burgard's assignment (sim/frontier_assignment.hpp) for the robots `who` on the first one's
  // library (in a group they hold the same after an exchange); the targets the others in their
  // group hold discount the utilities. Rooker: a robot closing up on the anchor heads for it instead.
  void chooseTargets(const std::vector<std::uint32_t>& who, double t) {
    Robot& base = robot(who.front());
    std::vector<std::uint32_t> choosing;
    for (auto id : who) {
      Robot& r = robot(id);
      r.route.reset(), r.next = 1, r.arrived.reset();
      if (!r.alive) continue;
      if (r.closing_up && closeUp(r, t)) continue;
      choosing.push_back(id);
    }
    if (choosing.empty()) return;
    Stopwatch w(timings_.lonely);
    auto svps = targetsOf(base);
    AssignmentProblem p;
    // Every target's utility starts at 1 (Burgard 2005, Table I).
    // Rooker: the others choose among the targets within communication range of the anchor's.
    std::optional<Vec3> near;
    if (o_.method == "rooker" && !std::count(choosing.begin(), choosing.end(), anchor())) near = goalOf(robot(anchor()));
    std::vector<formats::SuperViewpointRecord> kept;
    for (const auto& v : svps)
      if (!near || (v.position - *near).norm() <= o_.comm_range) kept.push_back(v);
    svps = std::move(kept);
    for (const auto& v : svps) p.targets.push_back(v.position);
    p.range = o_.star.range;
    // (Rooker: not when the anchor chooses. The others' targets lie within reach of its own last
    // one, so their discount drove it away from where it was going, and back.)
    const bool anchor_chooses = o_.method == "rooker" && std::count(choosing.begin(), choosing.end(), anchor());
    for (auto id : base.group)
      if (!anchor_chooses && !std::count(choosing.begin(), choosing.end(), id) && robot(id).alive && goalOf(robot(id)))
        p.held.push_back(*goalOf(robot(id)));
    const plan::PoseGraph& graph = base.graphs.update(base.lib);
    std::vector<std::vector<plan::PosePath>> paths;
    for (auto id : choosing) {
      paths.push_back(graph.pathsFrom(robot(id).position, p.targets));
      std::vector<double> c;
      for (const auto& q : paths.back()) c.push_back(q.length);
      // Not the targets it gave up (blocked on the way to them twice at one place).
      for (const Vec3& g : robot(id).given_up)
        for (std::size_t k = 0; k < c.size(); ++k)
          if ((p.targets[k] - g).norm() < 1.0) c[k] = plan::kUnreachable;
      p.cost.push_back(std::move(c));
    }
    // The planners' minimum-area rule (plan::largeEnough), among the targets some robot can reach.
    std::vector<bool> usable(svps.size(), false);
    for (const auto& c : p.cost)
      for (std::size_t i = 0; i < c.size(); ++i) usable[i] = usable[i] || c[i] != plan::kUnreachable;
    const auto large = plan::largeEnough(svps, usable, o_.min_area);
    for (auto& c : p.cost)
      for (std::size_t i = 0; i < c.size(); ++i)
        if (!large[i]) c[i] = plan::kUnreachable;
    const auto chosen = assignTargets(p);
    for (std::size_t i = 0; i < choosing.size(); ++i) {
      if (!chosen[i]) continue;
      const auto& v = svps[*chosen[i]];
      setRoute(robot(choosing[i]), paths[i][*chosen[i]], t, v.id, float(v.area));
    }
  }

  void setRoute(Robot& r, const plan::PosePath& path, double t, std::uint32_t svp, float value) {
    plan::RouteFile rf;
    rf.robot = r.id;
    rf.now = t;
    rf.position = r.position;
    rf.meeting = path.polyline.back();
    rf.time = path.length / o_.speed;
    rf.deadline = t + rf.time;
    rf.value = value;
    rf.visits.push_back({svp, path.polyline.back(), t + rf.time, value});
    rf.polyline = path.polyline;
    r.route = std::move(rf);
    r.next = 1;
    if (r.next >= r.route->polyline.size()) r.arrived = t;
  }

  // Rooker: the anchor is the lowest id alive; the others keep within reach of the team around it.
  std::uint32_t anchor() const {
    for (const auto& r : robots_)
      if (r.alive) return r.id;
    return 0;
  }

  // Heads for where the anchor is going (the next point of its route, in its sight; where it
  // stands when it has none) while farther than half the communication range from it; false when there.
  bool closeUp(Robot& r, double t) {
    const Robot& a = robot(anchor());
    const Vec3 to = a.route && a.next < a.route->polyline.size() ? a.route->polyline[a.next] : a.position;
    if (a.id == r.id || (to - r.position).norm() <= r.close_to) {
      r.closing_up = false;
      return false;
    }
    const auto path = r.graphs.update(r.lib).pathsFrom(r.position, {to});
    if (path[0].length == plan::kUnreachable) {
      r.closing_up = false;
      return false;
    }
    setRoute(r, path[0], t, 0, 0.f);
    return true;
  }

  // Where one step along its route would take the robot (no side effects); `blocked`, when given,
  // tells whether the ground truth stops the step on one of its legs (move() would not take it).
  Vec3 stepAhead(const Robot& r, bool* blocked = nullptr, double max_step = std::numeric_limits<double>::infinity()) const {
    Vec3 p = r.position;
    if (blocked) *blocked = false;
    if (!r.route) return p;
    double left = std::min({o_.speed * o_.dt, max_step, std::max(o_.sense_every - r.since_sense, 1e-6)});
    for (std::size_t k = r.next; k < r.route->polyline.size() && left > 1e-12; ++k) {
      const Vec3 d = r.route->polyline[k] - p;
      const double len = d.norm();
      const Vec3 to = len <= left ? r.route->polyline[k] : Vec3(p + d / len * left);
      if (blocked && len > 1e-9 && !segmentFree(p, to)) {
        *blocked = true;
        return p;
      }
      left = len <= left ? left - len : 0;
      p = to;
    }
    return p;
  }

  // Whether every alive robot is linked to every other (transitively) with `who` at `at`.
  bool teamConnected(const Robot& who, const Vec3& at) const {
    std::vector<const Robot*> alive;
    for (const auto& r : robots_)
      if (r.alive) alive.push_back(&r);
    auto pos = [&](const Robot* r) { return r == &who ? at : r->position; };
    std::vector<char> reached(alive.size(), 0);
    std::vector<std::size_t> stack = {0};
    reached[0] = 1;
    while (!stack.empty()) {
      const std::size_t i = stack.back();
      stack.pop_back();
      for (std::size_t j = 0; j < alive.size(); ++j) {
        if (reached[j]) continue;
        const Vec3 a = pos(alive[i]), b = pos(alive[j]);
        if (linked(a, b)) reached[j] = 1, stack.push_back(j);
      }
    }
    return std::all_of(reached.begin(), reached.end(), [](char c) { return c != 0; });
  }

  // Rooker 2007: a robot moves only where the team stays connected. One that has waited
  // `kPatience` seconds closes up on the anchor, then chooses a target again; the anchor, when it
  // has waited that long, calls the others to where it is going.
  void moveKeepingTheTeam(Robot& r, double t) {
    static constexpr double kPatience = 3.0;
    if (r.contracting) {
      contractStep(r, t);
      return;
    }
    // A step the ground truth blocks is not taken, so it cannot split the team: move() stops, looks
    // again and replans, as for every method (a wait for the team would never end).
    bool blocked = false;
    const Vec3 ahead = stepAhead(r, &blocked);
    double part = std::numeric_limits<double>::infinity();
    bool keeps = blocked || !r.route || r.next >= r.route->polyline.size() || teamConnected(r, ahead);
    // Where the whole step would split the team, a part of it may not (Rooker's robots choose among
    // the moves that keep the team connected, shorter ones among them): first as far as the route's
    // next corner, where the followers see it along the leg, then a half, a quarter, an eighth and
    // a sixteenth of the step.
    if (!keeps) {
      const double full = o_.speed * o_.dt;
      for (const double c : {(r.route->polyline[r.next] - r.position).norm(), full / 2, full / 4, full / 8, full / 16}) {
        if (c < 1e-9 || c >= full) continue;
        bool b = false;
        const Vec3 shorter = stepAhead(r, &b, c);
        if (!b && teamConnected(r, shorter)) {
          part = c, keeps = true;
          break;
        }
      }
    }
    if (!keeps) {
      r.alive_time += o_.dt;
      r.waited += o_.dt;
      if (r.waited >= kPatience - 1e-9) {
        r.waited = 0;
        // Closing up did not get it there: it goes straight along its link instead.
        if (r.closing_up) {
          r.contracting = true;
          return;
        }
        std::vector<std::uint32_t> callees;
        if (r.id != anchor()) callees.push_back(r.id);
        else
          for (const auto& q : robots_)
            if (q.alive && q.id != r.id) callees.push_back(q.id);
        for (auto id : callees) {
          Robot& q = robot(id);
          if (q.closing_up) continue;
          q.closing_up = true;
          // Called by the anchor: right up to where it is going (it cannot take its step otherwise).
          q.close_to = r.id == anchor() ? 0.25 : o_.comm_range / 2;
          if (!closeUp(q, t)) chooseTargets({q.id}, t);
        }
      }
      return;
    }
    r.waited = 0;
    move(r, t, part);
  }

  // Rooker: when the team has gained nothing for kStall seconds (its members keep stopping each
  // other), the others follow the anchor in a convoy until the team has gained 1% more.
  void watchProgress(double t) {
    static constexpr double kStall = 60;
    const double c = coverage_->coverage();
    if (c > progress_at_ + 1e-3) progress_at_ = c, progress_time_ = t;
    if (!convoy_ && t - progress_time_ >= kStall) convoy_ = true, convoy_from_ = c;
    if (convoy_ && c >= convoy_from_ + 0.01) {
      convoy_ = false;
      for (auto& r : robots_) r.contracting = false;
    }
  }

  // The robot next on the way to the anchor over the links (breadth first from the anchor).
  const Robot* parentOf(const Robot& r) const {
    std::vector<const Robot*> alive;
    for (const auto& q : robots_)
      if (q.alive) alive.push_back(&q);
    std::map<const Robot*, const Robot*> parent;
    std::vector<const Robot*> todo = {&robot(anchor())};
    parent[todo.front()] = nullptr;
    for (std::size_t k = 0; k < todo.size(); ++k)
      for (const Robot* q : alive)
        if (!parent.count(q) && linked(q->position, todo[k]->position))
          parent[q] = todo[k], todo.push_back(q);
    const auto it = parent.find(&r);
    return it == parent.end() ? nullptr : it->second;
  }

  // One step straight toward the robot it is linked to on the way to the anchor: the segment is in
  // sight (that is the link), so the link holds and the team stays connected; the deepest robots
  // can always take such a step, so the team cannot deadlock. Done within 0.2 m: it chooses again.
  void contractStep(Robot& r, double t) {
    r.alive_time += o_.dt;
    const Robot* p = r.id == anchor() ? nullptr : parentOf(r);
    const double d = p ? (p->position - r.position).norm() : 0;
    // In convoy it comes right up to the one it follows. It stayed 0.2 m behind before, and a
    // leader whose step turned a corner lost sight of it: the leader waited for the follower and the
    // follower for the leader, to the time limit (14 of the grid's 47 Rooker runs of two to four
    // robots). From where the leader stood, its step is in sight along the leg it takes.
    const double hold = convoy_ ? 0.0 : 0.2;
    if (convoy_ && p && d <= hold + 1e-9) return;
    if (!p || (!convoy_ && d <= 0.2 + 1e-9)) {
      r.contracting = r.closing_up = false;
      chooseTargets({r.id}, t);
      return;
    }
    const double step = std::min({o_.speed * o_.dt, d - hold, std::max(o_.sense_every - r.since_sense, 1e-6)});
    const Vec3 to = step >= d ? p->position : Vec3(r.position + (p->position - r.position) / d * step);
    if (!segmentFree(r.position, to) || !teamConnected(r, to)) return;  // (a sibling's link it carried: wait)
    r.position = to;
    r.distance += step;
    r.since_sense += step;
    const double at = t + step / o_.speed;
    r.trajectory.push_back({at, r.position});
    if (r.since_sense >= o_.sense_every - 1e-9) sense(r, at);
  }

  // ---- the report ------------------------------------------------------------------------------

  // The floor plan of what each robot explored (formats/SIMULATION.md, "floor_plan"): a character a
  // column, rows from the lowest y up.
  json floorPlanJson() const {
    static const char* kRobot = "123456789abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ#$%";
    const auto plan = coverage_->floorPlan();
    json rows = json::array();
    for (int j = 0; j < coverage_->height(); ++j) {
      std::string row(std::size_t(coverage_->width()), ' ');
      for (int i = 0; i < coverage_->width(); ++i) {
        const std::uint8_t v = plan[std::size_t(i) + std::size_t(coverage_->width()) * std::size_t(j)];
        row[std::size_t(i)] = v == 0 ? ' ' : v == 255 ? '.' : kRobot[(v - 1) % 64];
      }
      rows.push_back(std::move(row));
    }
    const Vec3 o = coverage_->origin();
    return {{"cell", coverage_->cell()}, {"origin", {o.x(), o.y()}}, {"width", coverage_->width()}, {"height", coverage_->height()},
            {"legend", "' ' no reachable free space, '.' not yet known, 1-9 a-z A-Z #$%: the robot (1-64) that saw it first"},
            {"rows", rows}};
  }

  // A robot's library at the end, as a reader sees it: its file reads back with every integrity check
  // (formats::readLibraryFile: unique polytopes within the version vector, frontiers naming polytopes,
  // the SFI consistent with the frontiers), and the frontiers computed afresh from its polytopes alone
  // are the ones it holds.
  bool libraryValid(const Robot& r) const {
    try {
      const Bytes b = formats::writeLibraryFile(fileOf(r));
      LibraryFile f = formats::readLibraryFile(formats::parseContainer(b, "<library>"), "<library>");
      f.has_frontiers = false;
      f.frontiers.clear();
      f.sfi = {};
      const auto rebuilt = frontier::EnvironmentLibrary::fromFile(std::move(f), "<library>");
      return rebuilt.toFile().frontiers == r.lib.toFile().frontiers;
    } catch (const Error&) {
      return false;
    }
  }

  json report(double t, const std::string& end) const {
    json out;
    out["tool"] = "mmm-sim";
    out["method"] = o_.method;
    out["world"] = {{"name", name_}, {"bounds", {point(world_.bounds().min), point(world_.bounds().max)}},
                    {"resolution", world_.resolution()}, {"reachable_cells", coverage_->reachableCells()},
                    {"coverage_cell", o_.coverage_cell}, {"clearance", o_.clearance}};
    out["options"] = {{"robots", o_.robots},           {"start", point(o_.start)},       {"sensor_range", o_.star.range},
                      {"comm_range", o_.comm_range},   {"speed", o_.speed},              {"seed", o_.seed},
                      {"time_limit", o_.time_limit},   {"packet_loss", o_.packet_loss},  {"dt", o_.dt},
                      {"sense_every", o_.sense_every}, {"extra_time", o_.extra_time},    {"meeting_timeout", o_.meeting_timeout},
                      {"target", o_.target},           {"passes", o_.passes},            {"min_area", o_.min_area},
                      {"discount", o_.discount},       {"urgency", o_.urgency}};
    json fails = json::array();
    for (const auto& f : o_.failures) fails.push_back({{"robot", f.robot}, {"time", f.time}});
    out["options"]["failures"] = fails;
    json delays = json::array();
    for (const auto& d : o_.delays) delays.push_back({{"robot", d.robot}, {"time", d.time}, {"duration", d.duration}});
    out["options"]["delays"] = delays;
    out["options"]["duplicate"] = o_.duplicate;
    out["options"]["reorder"] = o_.reorder;
    out["finished"] = end == "coverage";
    out["end"] = end;
    out["time"] = t;
    out["coverage"] = coverage_->coverage();
    json times = json::object();
    for (auto [c, key] : {std::pair{0.90, "90"}, {0.95, "95"}, {0.99, "99"}})
      times[key] = reached_.count(c) ? json(reached_.at(c)) : json(nullptr);
    out["exploration_time"] = times;
    json curve = json::array();
    for (const auto& [ts, c] : curve_) curve.push_back({ts, c});
    out["coverage_over_time"] = curve;
    out["repeated_percent"] = 100 * coverage_->repeatedShare();
    out["reexplored_percent"] = 100 * coverage_->reexploredShare();
    double alone = 0, alive = 0, length = 0;
    json per = json::array();
    for (const auto& r : robots_) {
      alone += r.alone * (robots_.size() > 1 ? 1 : 0);
      alive += r.alive_time;
      length += r.distance;
      json traj = json::array();
      for (const auto& [ts, p] : r.trajectory) traj.push_back({ts, p.x(), p.y(), p.z()});
      json lost = json::array();
      for (auto l : r.known_lost) lost.push_back(l);
      per.push_back({{"id", r.id},
                     {"alive", r.alive},
                     {"scans", r.scans},
                     {"distance", r.distance},
                     {"independent_time", r.alone},
                     {"polytopes_held", r.lib.size()},
                     {"frontiers", r.lib.frontierCount()},
                     {"library_valid", o_.check_libraries ? json(libraryValid(r)) : json(nullptr)},
                     {"presumes_lost", lost},
                     {"trajectory", traj}});
    }
    out["independent_percent"] = alive > 0 ? 100 * alone / alive : 0.0;
    out["trajectory_length"] = {{"mean", robots_.empty() ? 0.0 : length / double(robots_.size())}, {"total", length}};
    std::uint64_t meeting_bytes = 0;
    for (const auto& m : meetings_) meeting_bytes += m.value("bytes", std::uint64_t(0));
    for (const auto& e : exchanges_) meeting_bytes += e.value("bytes", std::uint64_t(0));
    out["bytes"] = {{"total", total_bytes_},
                    {"by_record", bytes_by_type_},
                    {"per_meeting", meetings_.empty() ? 0.0 : double(meeting_bytes) / double(meetings_.size())},
                    {"packets_lost", lost_packets_},
                    {"packets_duplicated", duplicated_packets_},
                    {"packets_overtaken", late_packets_},
                    {"packets_ignored", packets_ignored_},
                    {"packets_refused", packets_refused_}};
    out["packet_errors"] = packet_errors_;
    out["meetings"] = meetings_;
    out["exchanges"] = exchanges_;
    out["floor_plan"] = floorPlanJson();
    out["blocked_moves"] = blocked_;
    out["plan_errors"] = plan_errors_;
    out["robots"] = per;
    return out;
  }

  const map::VoxelGrid& world_;
  std::string name_;
  SimOptions o_;
  freespace::StarOptions star_;
  std::mt19937_64 rng_;
  std::mt19937_64 fault_rng_;
  std::optional<CoverageGrid> coverage_;
  std::optional<Box3> region_;
  double z_min_ = 0, z_max_ = 0;
  std::vector<Robot> robots_;
  std::vector<std::pair<double, double>> curve_;
  std::map<double, double> reached_;
  json meetings_ = json::array(), exchanges_ = json::array(), bytes_by_type_ = json::object(), plan_errors_ = json::array();
  std::uint64_t total_bytes_ = 0, lost_packets_ = 0, blocked_ = 0;
  std::uint64_t duplicated_packets_ = 0, late_packets_ = 0, packets_ignored_ = 0, packets_refused_ = 0;
  std::map<std::uint32_t, std::vector<merge::NamedPacket>> late_;  // overtaken copies, by receiver
  json packet_errors_ = json::array();
  bool exchanging_ = false;
  bool convoy_ = false;  // rooker: see watchProgress
  double progress_at_ = 0, progress_time_ = 0, convoy_from_ = 0;
  std::ofstream events_;
  std::size_t plans_recorded_ = 0;  // plan events so far: the record's routes/NNNNN-robot-K.mmm, 0 first

 public:
  SimTimings timings_;
};

}  // namespace

Vec3 defaultStart(const map::VoxelGrid& g) {
  const Box3 b = g.bounds();
  const Vec3 c((b.min.x() + b.max.x()) / 2, (b.min.y() + b.max.y()) / 2, std::min(b.min.z() + 1.0, (b.min.z() + b.max.z()) / 2));
  const double res = g.resolution();
  const int r = int(std::ceil(0.5 / res - 1e-9));
  for (int ring = 0; ring < g.dims().maxCoeff(); ++ring)
    for (int dy = -ring; dy <= ring; ++dy)
      for (int dx = -ring; dx <= ring; ++dx) {
        if (std::max(std::abs(dx), std::abs(dy)) != ring) continue;
        const Vec3 p = c + Vec3(dx, dy, 0) * res;
        bool clear = true;
        for (int k = -r; k <= r && clear; ++k)
          for (int j = -r; j <= r && clear; ++j)
            for (int i = -r; i <= r && clear; ++i) clear = g.state(p + Vec3(i, j, k) * res) == map::Occupancy::free;
        if (clear) return p;
      }
  return c;
}

json simulate(const map::VoxelGrid& world, const std::string& world_name, const SimOptions& options,
              const std::function<void(const Progress&)>& progress, SimTimings* timings) {
  Simulation sim(world, world_name, options);
  json out = sim.run(progress);
  if (timings) *timings = sim.timings_;
  return out;
}

}  // namespace mmm::sim
