// Super Frontier Information (issue 5): clustering recovers known answers (adjusted Rand index),
// keeps the limits, does not depend on input order, agrees between eigensolvers and with a dense
// eigensolve; incremental updates keep the clusters far from the change; viewpoints are valid in
// the ground-truth map and are the exhaustive minimum of their candidate set; super viewpoints
// partition the clusters; SFI chunks are checked on reading.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <numeric>
#include <random>
#include <set>
#include <tuple>

#include <Eigen/Eigenvalues>

#include "core/error.hpp"
#include "formats/container.hpp"
#include "frontier/environment_library.hpp"
#include "library_files.hpp"
#include "scenes.hpp"
#include "sfi/frontier_clustering.hpp"
#include "sfi/super_frontier_information.hpp"
#include "sfi/viewpoints.hpp"

namespace mmm {
namespace {

using sfi::FrontierFacet;
constexpr double kPi = 3.14159265358979323846;

// --- Synthetic frontier sets with known answers ----------------------------------------------

struct Labelled {
  std::vector<FrontierFacet> facets;
  std::vector<int> truth;
};

// A planar patch: facets every `step` over [0, w] x [0, h] along u and v from `corner`, normal n.
void addPatch(Labelled& s, int label, const Vec3& corner, const Vec3& u, const Vec3& v, double w, double h, const Vec3& n,
              double step = 0.15) {
  for (double a = step / 2; a < w; a += step)
    for (double b = step / 2; b < h; b += step) {
      FrontierFacet f;
      f.robot = 0;
      f.sequence = std::uint32_t(label);
      f.facet = std::uint32_t(s.facets.size());
      f.centre = corner + a * u + b * v;
      f.normal = {float(n.x()), float(n.y()), float(n.z())};
      f.area = float(step * step);
      s.facets.push_back(f);
      s.truth.push_back(label);
    }
}

// Jitters centres (sigma metres) and normals (about `degrees`), then renormalises; a share
// `outliers` of the facets get a normal up to 60 degrees off instead.
void addNoise(Labelled& s, double sigma, double degrees, std::uint64_t seed, double outliers = 0) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0, 1);
  std::uniform_real_distribution<double> u(0, 1);
  const double t = std::tan(degrees * kPi / 180);
  for (auto& f : s.facets) {
    f.centre += sigma * Vec3(g(rng), g(rng), g(rng));
    const double off = u(rng) < outliers ? std::tan(60 * kPi / 180) * u(rng) : t;
    Vec3 n = Vec3(f.normal[0], f.normal[1], f.normal[2]) + off * Vec3(g(rng), g(rng), g(rng)) / std::sqrt(3.0);
    n.normalize();
    f.normal = {float(n.x()), float(n.y()), float(n.z())};
  }
}

// Three 1.5 m square openings in one wall, 3 m apart.
Labelled separateOpenings() {
  Labelled s;
  for (int i = 0; i < 3; ++i) addPatch(s, i, Vec3(0, 4.5 * i, 0.2), Vec3::UnitY(), Vec3::UnitZ(), 1.5, 1.5, Vec3::UnitX());
  return s;
}

// Two 1.5 m square frontier patches in one plane joined by a doorway: a neck 0.3 m wide and 0.6 m
// long. Neck facets belong to the nearer patch.
Labelled doorway() {
  Labelled s;
  addPatch(s, 0, Vec3(0, 0, 0), Vec3::UnitY(), Vec3::UnitZ(), 1.5, 1.5, Vec3::UnitX());
  addPatch(s, 1, Vec3(0, 2.1, 0), Vec3::UnitY(), Vec3::UnitZ(), 1.5, 1.5, Vec3::UnitX());
  Labelled neck;
  addPatch(neck, 0, Vec3(0, 1.5, 0.6), Vec3::UnitY(), Vec3::UnitZ(), 0.6, 0.3, Vec3::UnitX());
  for (auto f : neck.facets) {
    f.facet = std::uint32_t(s.facets.size());
    s.truth.push_back(f.centre.y() < 1.8 ? 0 : 1);
    f.sequence = std::uint32_t(s.truth.back());
    s.facets.push_back(f);
  }
  return s;
}

// The inside of a room's corner: two perpendicular walls meeting at an edge, normals +x and +y.
Labelled wallEdge() {
  Labelled s;
  addPatch(s, 0, Vec3(0, 0.05, 0), Vec3::UnitY(), Vec3::UnitZ(), 1.5, 1.5, Vec3::UnitX());
  addPatch(s, 1, Vec3(0.05, 0, 0), Vec3::UnitX(), Vec3::UnitZ(), 1.5, 1.5, Vec3::UnitY());
  return s;
}

Labelled allScenes() {
  Labelled s;
  int base = 0;
  for (const Labelled& part : {separateOpenings(), doorway(), wallEdge()}) {
    const Vec3 shift(0, 30.0 * base, 0);
    int top = 0;
    for (std::size_t i = 0; i < part.facets.size(); ++i) {
      FrontierFacet f = part.facets[i];
      f.centre += shift;
      f.sequence = std::uint32_t(base * 10 + part.truth[i]);
      f.facet = std::uint32_t(s.facets.size());
      s.facets.push_back(f);
      s.truth.push_back(base * 10 + part.truth[i]);
      top = std::max(top, part.truth[i]);
    }
    ++base;
  }
  return s;
}

// The adjusted Rand index of two labelings (Hubert and Arabie 1985).
double adjustedRandIndex(const std::vector<int>& a, const std::vector<std::uint32_t>& b) {
  std::map<std::pair<int, std::uint32_t>, double> n;
  std::map<int, double> ra;
  std::map<std::uint32_t, double> rb;
  for (std::size_t i = 0; i < a.size(); ++i) {
    n[{a[i], b[i]}] += 1;
    ra[a[i]] += 1;
    rb[b[i]] += 1;
  }
  auto c2 = [](double x) { return x * (x - 1) / 2; };
  double index = 0, sa = 0, sb = 0;
  for (const auto& [k, v] : n) index += c2(v);
  for (const auto& [k, v] : ra) sa += c2(v);
  for (const auto& [k, v] : rb) sb += c2(v);
  const double expected = sa * sb / c2(double(a.size()));
  const double max = 0.5 * (sa + sb);
  return max == expected ? 1.0 : (index - expected) / (max - expected);
}

std::vector<std::vector<std::uint32_t>> membersOf(const std::vector<std::uint32_t>& label) {
  std::map<std::uint32_t, std::vector<std::uint32_t>> m;
  for (std::uint32_t i = 0; i < label.size(); ++i) m[label[i]].push_back(i);
  std::vector<std::vector<std::uint32_t>> out;
  for (auto& [k, v] : m) out.push_back(std::move(v));
  return out;
}

void expectWithinLimits(const std::vector<FrontierFacet>& f, const std::vector<std::uint32_t>& label,
                        const sfi::ClusteringOptions& o) {
  for (const auto& m : membersOf(label)) {
    const auto st = sfi::clusterStatistics(f, m);
    EXPECT_LE(st.extent, o.max_extent) << m.size() << " facets";
    EXPECT_LE(st.normal_spread, o.max_normal_spread) << m.size() << " facets";
  }
}

TEST(Similarity, IsThePapersWeightedSum) {
  FrontierFacet a, b;
  a.centre = Vec3(0, 0, 0);
  b.centre = Vec3(3, 4, 0);
  a.normal = {1, 0, 0};
  b.normal = {0, 1, 0};
  sfi::ClusteringOptions o;
  o.w_tangential = 2;
  o.w_normal = 3;
  o.w_normal_diff = 5;
  // (c_a - c_b) = (-3, -4, 0); n_b = y: d_t = 4, d_n = |(-3,-4,0) x (0,1,0)| = 3; delta_n = sqrt(2)/2.
  EXPECT_NEAR(sfi::similarityDistance(a, b, o), 2 * 4 + 3 * 3 + 5 * std::sqrt(2.0) / 2, 1e-12);
}

struct NamedSet {
  const char* name;
  Labelled (*make)();
};

class KnownAnswers : public ::testing::TestWithParam<NamedSet> {};

TEST_P(KnownAnswers, RecoveredWithAdjustedRandIndexOfAtLeast09) {
  for (const int noise : {0, 1, 2}) {
    Labelled s = GetParam().make();
    if (noise == 1) addNoise(s, 0.03, 5, 42);
    if (noise == 2) addNoise(s, 0.06, 10, 43, 0.03);  // and 3% of the normals far off
    const char* level[] = {"", "_noise", "_strong_noise"};
    const sfi::ClusteringOptions o;
    sfi::ClusteringStats st;
    const auto label = sfi::clusterFrontiers(s.facets, o, sfi::Eigensolver::automatic, &st);
    const double ari = adjustedRandIndex(s.truth, label);
    EXPECT_GE(ari, 0.9) << GetParam().name << level[noise] << ": " << membersOf(label).size() << " clusters";
    expectWithinLimits(s.facets, label, o);
    RecordProperty(std::string(GetParam().name) + level[noise] + "_ari", std::to_string(ari));
  }
}

INSTANTIATE_TEST_SUITE_P(Sets, KnownAnswers,
                         ::testing::Values(NamedSet{"openings", separateOpenings}, NamedSet{"doorway", doorway},
                                           NamedSet{"wall_edge", wallEdge}, NamedSet{"all", allScenes}),
                         [](const auto& info) { return std::string(info.param.name); });

TEST(Clustering, SparseSolversAgreeWithADenseEigensolve) {
  Labelled s = allScenes();
  addNoise(s, 0.02, 3, 5);
  sfi::ClusteringOptions o;
  const auto g = sfi::similarityGraph(s.facets, o);
  // One connected component: the doorway (about 220 facets).
  std::vector<std::uint32_t> nodes;
  for (std::uint32_t i = 0; i < s.facets.size(); ++i)
    if (s.truth[i] == 10 || s.truth[i] == 11) nodes.push_back(i);
  const auto dense = sfi::laplacianSpectrum(g, nodes, 8, sfi::Eigensolver::dense);
  for (auto solver : {sfi::Eigensolver::spectra, sfi::Eigensolver::shift_invert}) {
    const auto sp = sfi::laplacianSpectrum(g, nodes, 8, solver);
    for (int i = 0; i < 8; ++i) {
      EXPECT_NEAR(sp.values[i], dense.values[i], 1e-8) << "eigenvalue " << i;
      // Same eigenvector up to sign (the eigenvalues here are simple).
      EXPECT_NEAR(std::abs(sp.vectors.col(i).dot(dense.vectors.col(i))), 1.0, 1e-6) << "eigenvector " << i;
    }
  }
  EXPECT_NEAR(dense.values[0], 0.0, 1e-10);  // connected: one zero eigenvalue
  EXPECT_GT(dense.values[1], 1e-6);
  // Every solver gives the same clusters.
  const auto a = sfi::clusterFrontiers(s.facets, o, sfi::Eigensolver::dense);
  EXPECT_EQ(sfi::clusterFrontiers(s.facets, o, sfi::Eigensolver::shift_invert), a);
  EXPECT_EQ(sfi::clusterFrontiers(s.facets, o, sfi::Eigensolver::spectra), a);
}

TEST(Clustering, GraphIsTheSymmetricKNearestUnion) {
  Labelled s = allScenes();
  addNoise(s, 0.05, 10, 9);
  sfi::ClusteringOptions o;
  o.k = 7;
  const auto g = sfi::similarityGraph(s.facets, o);
  const std::size_t n = s.facets.size();
  std::set<std::pair<std::uint32_t, std::uint32_t>> expect;
  for (std::uint32_t i = 0; i < n; ++i) {
    std::vector<std::pair<double, std::uint32_t>> d;
    for (std::uint32_t j = 0; j < n; ++j)
      if (j != i) d.emplace_back((s.facets[i].centre - s.facets[j].centre).squaredNorm(), j);
    std::partial_sort(d.begin(), d.begin() + o.k, d.end());
    for (std::uint32_t m = 0; m < o.k; ++m) {
      expect.insert({i, d[m].second});
      expect.insert({d[m].second, i});
    }
  }
  std::set<std::pair<std::uint32_t, std::uint32_t>> got;
  for (std::uint32_t i = 0; i < n; ++i)
    for (std::uint32_t e = g.offsets[i]; e < g.offsets[i + 1]; ++e) {
      const std::uint32_t j = g.targets[e];
      got.insert({i, j});
      const double sij = 0.5 * (sfi::similarityDistance(s.facets[i], s.facets[j], o) +
                                sfi::similarityDistance(s.facets[j], s.facets[i], o));
      EXPECT_NEAR(g.weights[e], std::max(std::exp(-sij * sij / (2.0 * o.sigma * o.sigma)), 1e-12), 1e-12);
    }
  EXPECT_EQ(got, expect);
}

// The centre index's k nearest, against brute force ordered by (squared distance as nanoflann sums
// it, index): on regular grids, where many neighbours tie, and with repeated centres; from a tree of
// all facets, and from local trees around a few facets (a query near or beyond such a tree's edge
// is answered from all facets: the same answer).
TEST(CentreIndex, NearestAreBruteForcesWithTiesByIndexFromWholeAndLocalTrees) {
  Labelled s = allScenes();
  const std::size_t n0 = s.facets.size();
  for (std::size_t i = 0; i < n0; i += 17) s.facets.push_back(s.facets[i]);  // the same centre twice
  const auto& f = s.facets;
  const std::uint32_t n = std::uint32_t(f.size());
  auto brute = [&](std::uint32_t i, std::size_t k) {
    std::vector<std::pair<double, std::uint32_t>> d;
    for (std::uint32_t j = 0; j < n; ++j) {
      if (j == i) continue;
      double s2 = 0;
      for (int a = 0; a < 3; ++a) s2 += (f[i].centre[a] - f[j].centre[a]) * (f[i].centre[a] - f[j].centre[a]);
      d.emplace_back(s2, j);
    }
    std::sort(d.begin(), d.end());
    std::vector<std::uint32_t> out;
    for (std::size_t m = 0; m < std::min(k, d.size()); ++m) out.push_back(d[m].second);
    return out;
  };
  std::mt19937_64 rng(5);
  const sfi::CentreIndex all(f);
  // A few facets of one opening, and of the doorway's neck.
  const std::vector<std::vector<std::uint32_t>> groups = {{3, 4, 40}, {std::uint32_t(n0 / 2), std::uint32_t(n0 / 2 + 9)}};
  std::size_t tied = 0;
  for (const std::size_t k : {1, 4, 7, 30}) {
    std::vector<std::unique_ptr<sfi::CentreIndex>> local;
    for (const auto& g : groups) local.push_back(std::make_unique<sfi::CentreIndex>(f, g, 0.5));
    std::vector<std::uint32_t> asked;
    for (const auto& g : groups) asked.insert(asked.end(), g.begin(), g.end());
    for (int m = 0; m < 60; ++m) asked.push_back(std::uint32_t(rng() % n));
    for (const auto i : asked) {
      const auto want = brute(i, k);
      ASSERT_EQ(all.nearest(i, k), want) << "facet " << i << ", k " << k;
      for (const auto& l : local) ASSERT_EQ(l->nearest(i, k), want) << "facet " << i << ", k " << k << ", local tree";
      // (Whether the k-th and the next tie: the case an arbitrary choice among equals would get wrong.)
      const auto more = brute(i, k + 1);
      if (more.size() == k + 1) {
        double a = 0, b = 0;
        for (int c = 0; c < 3; ++c) {
          a += (f[i].centre[c] - f[more[k - 1]].centre[c]) * (f[i].centre[c] - f[more[k - 1]].centre[c]);
          b += (f[i].centre[c] - f[more[k]].centre[c]) * (f[i].centre[c] - f[more[k]].centre[c]);
        }
        tied += a == b;
      }
    }
  }
  EXPECT_GT(tied, 20u) << "too few ties at the k-th neighbour to test their order";
}

TEST(Clustering, IndependentOfInputOrder) {
  Labelled s = allScenes();
  addNoise(s, 0.03, 5, 3);
  const sfi::ClusteringOptions o;
  const auto base = membersOf(sfi::clusterFrontiers(s.facets, o));
  std::mt19937_64 rng(8);
  for (int t = 0; t < 3; ++t) {
    std::vector<std::uint32_t> perm(s.facets.size());
    std::iota(perm.begin(), perm.end(), 0u);
    std::shuffle(perm.begin(), perm.end(), rng);
    std::vector<FrontierFacet> shuffled;
    for (auto i : perm) shuffled.push_back(s.facets[i]);
    const auto label = sfi::clusterFrontiers(shuffled, o);
    std::vector<std::uint32_t> back(s.facets.size());
    for (std::size_t i = 0; i < perm.size(); ++i) back[perm[i]] = label[i];
    EXPECT_EQ(membersOf(back), base);
  }
}

TEST(Clustering, TightLimitsAreKept) {
  Labelled s = allScenes();
  addNoise(s, 0.03, 20, 4);
  sfi::ClusteringOptions o;
  o.max_extent = 0.5;
  o.max_normal_spread = 20;
  const auto label = sfi::clusterFrontiers(s.facets, o);
  expectWithinLimits(s.facets, label, o);
  EXPECT_GT(membersOf(label).size(), 20u);
}

TEST(Clustering, EmptyAndTinySets) {
  const sfi::ClusteringOptions o;
  EXPECT_TRUE(sfi::clusterFrontiers({}, o).empty());
  Labelled s;
  addPatch(s, 0, Vec3::Zero(), Vec3::UnitY(), Vec3::UnitZ(), 0.3, 0.15, Vec3::UnitX());
  ASSERT_EQ(s.facets.size(), 2u);
  EXPECT_EQ(sfi::clusterFrontiers({s.facets[0]}, o), std::vector<std::uint32_t>{0});
  EXPECT_EQ(sfi::clusterFrontiers(s.facets, o), (std::vector<std::uint32_t>{0, 0}));
}

// --- Libraries over trajectories -------------------------------------------------------------

frontier::EnvironmentLibrary libraryOf(const test::Scene& sc, std::uint64_t seed, int steps) {
  frontier::EnvironmentLibrary lib;
  for (const auto& r : test::trajectory(sc, seed, steps, 0)) lib.add(r);
  return lib;
}

TEST(Clustering, RealFrontiersKeepTheLimitsInAnyOrder) {
  for (std::size_t s = 0; s < 3; ++s) {
    const auto lib = libraryOf(test::scenes()[s], 31 + s, 8);
    const auto f = lib.frontiers();
    ASSERT_GT(f.size(), 100u);
    const sfi::ClusteringOptions o;
    const auto label = sfi::clusterFrontiers(f, o);
    expectWithinLimits(f, label, o);
    auto rev = f;
    std::reverse(rev.begin(), rev.end());
    auto back = sfi::clusterFrontiers(rev, o);
    std::reverse(back.begin(), back.end());
    EXPECT_EQ(membersOf(back), membersOf(label));
  }
}

// Incremental: after more polytopes, clusters with no similarity-graph edge to a changed frontier
// keep their ids and members; every frontier is clustered; the limits hold.
TEST(SuperFrontierInformation, IncrementalUpdateKeepsClustersAwayFromTheChange) {
  const auto& sc = test::scenes()[0];
  const auto recs = test::trajectory(sc, 61, 12, 0);
  ASSERT_GE(recs.size(), 10u);
  frontier::EnvironmentLibrary lib;
  for (std::size_t i = 0; i < 8; ++i) lib.add(recs[i]);
  const sfi::ClusteringOptions o;
  formats::SfiRecords s;
  auto before = lib.frontiers();
  auto u = sfi::updateClusters(s, before, o);
  EXPECT_TRUE(u.full);
  std::size_t far_total = 0, far_kept = 0;
  for (std::size_t i = 8; i < recs.size(); ++i) {
    const auto old = s;
    lib.add(recs[i]);
    const auto after = lib.frontiers();
    sfi::reconcile(s, before, after);
    // Unclustered now: frontiers born, and the survivors of clusters that lost a member.
    std::vector<bool> loose(after.size());
    for (std::size_t j = 0; j < after.size(); ++j) loose[j] = s.cluster_of[j] == formats::kNoId;
    u = sfi::updateClusters(s, after, o);
    EXPECT_FALSE(u.full);
    EXPECT_LT(u.reclustered, after.size());
    for (auto id : s.cluster_of) EXPECT_NE(id, formats::kNoId);
    for (const auto& c : s.clusters) {
      EXPECT_LE(c.extent, o.max_extent);
      EXPECT_LE(c.normal_spread, o.max_normal_spread);
    }
    // Old clusters whose every member survives and none of whose members is a graph neighbour of
    // an unclustered frontier (in the new graph) keep id and members.
    const auto g = sfi::similarityGraph(after, o);
    std::map<std::uint32_t, std::vector<std::size_t>> old_members;
    for (std::size_t j = 0; j < before.size(); ++j) old_members[old.cluster_of[j]].push_back(j);
    std::map<std::uint32_t, std::vector<std::size_t>> new_members;
    for (std::size_t j = 0; j < after.size(); ++j) new_members[s.cluster_of[j]].push_back(j);
    const Vec3 origin = recs[i].origin;
    for (const auto& [id, m] : old_members) {
      bool survives = true, near_loose = false;
      std::vector<std::size_t> now;
      double nearest = 1e9;
      for (auto j : m) {
        const auto& f = before[j];
        nearest = std::min(nearest, (f.centre - origin).norm());
        const auto it = std::lower_bound(after.begin(), after.end(), f);
        if (it == after.end() || !(*it == f)) {
          survives = false;
          continue;
        }
        const std::size_t k = std::size_t(it - after.begin());
        now.push_back(k);
        for (std::uint32_t e = g.offsets[k]; e < g.offsets[k + 1]; ++e) near_loose = near_loose || loose[g.targets[e]];
      }
      if (nearest > 10) {
        ++far_total;
        far_kept += new_members.count(id) && new_members[id] == now;
      }
      if (!survives || near_loose) continue;
      ASSERT_TRUE(new_members.count(id)) << "cluster " << id << " lost its id";
      EXPECT_EQ(new_members[id], now) << "cluster " << id;
    }
    before = after;
  }
  // Clusters whose facets all lie more than 10 m from the new polytope's origin keep their ids.
  ASSERT_GT(far_total, 0u);
  EXPECT_GE(double(far_kept) / far_total, 0.95) << far_kept << " of " << far_total;
  RecordProperty("far_clusters_kept", std::to_string(far_kept) + "/" + std::to_string(far_total));
}

TEST(SuperFrontierInformation, OtherParametersClusterAgainFromScratch) {
  const auto lib = libraryOf(test::scenes()[1], 5, 5);
  const auto f = lib.frontiers();
  formats::SfiRecords s;
  sfi::ClusteringOptions o;
  sfi::updateClusters(s, f, o);
  const auto first = s;
  EXPECT_FALSE(sfi::updateClusters(s, f, o).full);
  EXPECT_EQ(s, first);  // nothing changed: nothing to do
  o.k = 6;
  const auto u = sfi::updateClusters(s, f, o);
  EXPECT_TRUE(u.full);
  EXPECT_EQ(u.reclustered, f.size());
  EXPECT_GE(s.clusters.front().id, first.next_cluster_id);  // ids are never reused
}

// --- Viewpoints ------------------------------------------------------------------------------

struct ViewpointCase {
  frontier::EnvironmentLibrary lib;
  formats::SfiRecords sfi;
};

ViewpointCase viewpointCase(const test::Scene& sc, std::uint64_t seed) {
  ViewpointCase c{libraryOf(sc, seed, 8), {}};
  sfi::updateClusters(c.sfi, c.lib.frontiers(), sfi::ClusteringOptions{});
  return c;
}

// Whether x sees the centre c within `max_elevation` of the horizontal, written out.
bool withinElevation(const Vec3& x, const Vec3& c, double max_elevation) {
  const Vec3 d = c - x;
  return std::atan2(std::abs(d.z()), std::hypot(d.x(), d.y())) <= max_elevation + 1e-9;
}

// The exhaustive minimum over the same candidate set (every height and radius), no early exit.
double exhaustiveBest(const formats::ClusterRecord& c, const sfi::FreeSpace& free, const sfi::ViewpointOptions& o, double max_elevation) {
  double best = std::numeric_limits<double>::infinity();
  const Vec3 n(c.normal[0], c.normal[1], c.normal[2]);
  for (const auto& k : sfi::viewpointCandidates(c.centre, n, o, -1e3, 1e3, sfi::kAnyElevation))
    if (withinElevation(k.position, c.centre, max_elevation) && free.isFree(k.position, o.clearance) &&
        free.segmentFree(k.position, c.centre, sfi::kSegmentTail))
      best = std::min(best, k.score);
  return best;
}

// A finer search: radii every 0.05 m, azimuths every degree, the same heights.
double fineBest(const formats::ClusterRecord& c, const sfi::FreeSpace& free, const sfi::ViewpointOptions& o, double max_elevation) {
  double best = std::numeric_limits<double>::infinity();
  const Vec3 n(c.normal[0], c.normal[1], c.normal[2]);
  for (double dz : {0.0, -0.5, 0.5, -1.0, 1.0})
    for (double r = o.r_min; r <= o.r_max + 1e-9; r += 0.05)
      for (int a = 0; a < 360; ++a) {
        const double phi = a * kPi / 180;
        const Vec3 p = c.centre + Vec3(r * std::cos(phi), r * std::sin(phi), dz);
        const Vec3 d = p - c.centre;
        const double score = o.w_theta * std::acos(std::clamp(d.dot(n) / d.norm(), -1.0, 1.0)) + o.w_r * std::abs(d.norm() - o.r_opt);
        if (score < best && withinElevation(p, c.centre, max_elevation) && free.isFree(p, o.clearance) &&
            free.segmentFree(p, c.centre, sfi::kSegmentTail))
          best = score;
      }
  return best;
}

// With the ground-truth map deciding, every viewpoint is free with the clearance in the truth, its
// segment to the cluster centre is free, and its score is the exhaustive minimum of its candidates
// and within the sampling resolution of a search 5 times finer.
TEST(Viewpoints, ValidInTheGroundTruthAndTheBestOfTheirCandidates) {
  const auto& sc = test::scenes()[0];
  auto c = viewpointCase(sc, 71);
  const sfi::MapFreeSpace truth(sc.grid);
  sfi::ViewpointOptions o;
  o.map_checked = 1;
  const double max_elevation = sfi::viewingElevationLimit(c.lib);
  EXPECT_NEAR(max_elevation, 15 * kPi / 180, 1e-9);  // the scenes' polytopes: +-15 degrees
  const auto u = sfi::updateViewpoints(c.sfi, truth, o, -1e3, 1e3, max_elevation);
  ASSERT_GT(u.found, 5u);
  EXPECT_EQ(u.without + c.sfi.viewpoints.size(), c.sfi.clusters.size());
  const double slack = o.w_theta * sfi::kAzimuthStep + o.w_r * sfi::kRadialStep;
  std::size_t within = 0;
  for (const auto& v : c.sfi.viewpoints) {
    const auto& cl = *std::find_if(c.sfi.clusters.begin(), c.sfi.clusters.end(), [&](const auto& x) { return x.id == v.cluster; });
    EXPECT_TRUE(truth.isFree(v.position, o.clearance));
    EXPECT_TRUE(sc.grid.castRay(v.position, (cl.centre - v.position).normalized(),
                                (cl.centre - v.position).norm() - sfi::kSegmentTail).stop == map::Occupancy::free);
    const Vec3 d = v.position - cl.centre;
    EXPECT_NEAR(v.distance, d.norm(), 1e-5);
    // f32 records; acos amplifies rounding near 0 (1e-4 rad is 0.006 degrees).
    EXPECT_NEAR(v.angle_error, std::acos(std::clamp(d.normalized().dot(Vec3(cl.normal[0], cl.normal[1], cl.normal[2])), -1.0, 1.0)), 1e-4);
    const double score = o.w_theta * v.angle_error + o.w_r * std::abs(v.distance - o.r_opt);
    EXPECT_TRUE(withinElevation(v.position, cl.centre, max_elevation)) << "cluster " << cl.id;
    EXPECT_NEAR(score, exhaustiveBest(cl, truth, o, max_elevation), 1e-4) << "cluster " << cl.id;
    within += score <= fineBest(cl, truth, o, max_elevation) + slack + 1e-4;
  }
  // A narrow free gap can hold a fine candidate and no coarse one; that must be rare.
  EXPECT_GE(double(within), 0.9 * double(c.sfi.viewpoints.size())) << within << " of " << c.sfi.viewpoints.size();
  RecordProperty("within_resolution", std::to_string(within) + "/" + std::to_string(c.sfi.viewpoints.size()));
}

// Viewpoints made without the field-of-view limit (as before it existed, or for polytopes of a wider
// sensor) and then updated with it: those beyond it are searched again, the others kept, and the
// result is the SFI made with the limit from the start.
TEST(Viewpoints, ThoseBeyondTheFieldOfViewAreSearchedAgain) {
  const auto& sc = test::scenes()[0];
  auto c = viewpointCase(sc, 71);
  const sfi::LibraryFreeSpace known(c.lib);
  const sfi::ViewpointOptions o;
  const double limit = sfi::viewingElevationLimit(c.lib);
  formats::SfiRecords wide = c.sfi, narrow = c.sfi;
  sfi::updateViewpoints(wide, known, o, -1e3, 1e3, sfi::kAnyElevation);
  std::size_t beyond = 0;
  for (const auto& v : wide.viewpoints) beyond += std::abs(v.direction[2]) > std::sin(limit) + 1e-6;
  EXPECT_GT(beyond, 0u) << "no viewpoint beyond the limit: the case checks nothing";
  const std::size_t without_any = wide.clusters.size() - wide.viewpoints.size();
  const auto u = sfi::updateViewpoints(wide, known, o, -1e3, 1e3, limit);
  EXPECT_EQ(u.generated, beyond + without_any);  // the others kept
  sfi::updateViewpoints(narrow, known, o, -1e3, 1e3, limit);
  EXPECT_TRUE(wide == narrow);
  for (const auto& v : narrow.viewpoints) EXPECT_LE(std::abs(v.direction[2]), std::sin(limit) + 1e-6);
}

// Without a map, the library's known free space decides; those viewpoints are free in the truth.
TEST(Viewpoints, FromTheLibraryAloneAreFreeInTheGroundTruth) {
  for (std::size_t s = 0; s < 2; ++s) {
    const auto& sc = test::scenes()[s];
    auto c = viewpointCase(sc, 81 + s);
    const sfi::LibraryFreeSpace known(c.lib);
    const sfi::MapFreeSpace truth(sc.grid);
    const sfi::ViewpointOptions o;
    const auto u = sfi::updateViewpoints(c.sfi, known, o, -1e3, 1e3, sfi::viewingElevationLimit(c.lib));
    ASSERT_GT(u.found, 3u);
    for (const auto& v : c.sfi.viewpoints) {
      const auto& cl = *std::find_if(c.sfi.clusters.begin(), c.sfi.clusters.end(), [&](const auto& x) { return x.id == v.cluster; });
      EXPECT_TRUE(c.lib.contains(v.position));
      EXPECT_TRUE(truth.isFree(v.position, 0.5 * o.clearance)) << v.position.transpose();
      EXPECT_TRUE(sc.grid.castRay(v.position, (cl.centre - v.position).normalized(),
                                  (cl.centre - v.position).norm() - sfi::kSegmentTail).stop != map::Occupancy::occupied);
    }
  }
}

// viewpointReach bounds everything a search asks of its free space (what lets a robot skip a failed
// search when nothing grew that near), and tightly. Free space that refuses every candidate makes
// the search try them all; then one that takes every point but refuses every segment.
TEST(Viewpoints, EverythingASearchAsksLiesWithinItsReach) {
  struct Recorder final : sfi::FreeSpace {
    Vec3 centre;
    bool points_free = false;
    mutable double farthest = 0;
    bool isFree(const Vec3& x, double clearance) const override {
      farthest = std::max(farthest, (x - centre).norm() + clearance);
      return points_free;
    }
    bool segmentFree(const Vec3& a, const Vec3& b, double) const override {
      farthest = std::max({farthest, (a - centre).norm(), (b - centre).norm()});
      return false;
    }
  };
  const auto c = viewpointCase(test::scenes()[1], 91);
  ASSERT_FALSE(c.sfi.clusters.empty());
  for (const auto& o : {sfi::ViewpointOptions{}, [] {
         sfi::ViewpointOptions w;
         w.clearance = 0.6f, w.r_min = 2.5f, w.r_max = 3.5f;
         return w;
       }()}) {
    const double reach = sfi::viewpointReach(o);
    for (bool points_free : {false, true}) {
      double farthest = 0;
      for (const auto& cl : c.sfi.clusters) {
        Recorder r;
        r.centre = cl.centre;
        r.points_free = points_free;
        formats::ViewpointRecord v;
        EXPECT_FALSE(sfi::generateViewpoint(cl, r, o, -1e3, 1e3, sfi::kAnyElevation, v));
        farthest = std::max(farthest, r.farthest);
      }
      EXPECT_LE(farthest, reach);
      EXPECT_GT(farthest, reach - 1e-3) << "the reach is not tight";
    }
  }
}

// A robot remembers the clusters whose viewpoint search failed and searches again only when its
// library grew near them: the SFI is the same as searching every time, scan after scan. The
// counts show both sides were exercised: searches skipped, and failed clusters that later found
// a viewpoint (the library grew near them, so they had to be searched again).
TEST(Viewpoints, RememberedFailuresGiveTheSameSfiAsSearchingAgain) {
  std::size_t remembered = 0, recovered = 0, steps = 0;
  for (std::size_t s = 0; s < 3; ++s) {
    const auto& sc = test::scenes()[s];
    const auto recs = test::trajectory(sc, 171 + s, 60, 0);
    frontier::EnvironmentLibrary lib;
    formats::SfiRecords with, without;
    sfi::ViewpointFailures failures;
    std::vector<frontier::FrontierFacet> before;
    std::vector<formats::ClusterRecord> failed_before;  // without memory: clusters that found none
    // Wide clearance and far candidates: in these small rooms many clusters then find no viewpoint.
    sfi::ViewpointOptions o;
    o.clearance = 0.6f;
    o.r_min = 2.5f, o.r_opt = 3.0f, o.r_max = 3.5f;
    for (const auto& r : recs) {
      lib.add(r);
      const auto after = lib.frontiers();
      for (auto* x : {&with, &without}) {
        sfi::reconcile(*x, before, after);
        sfi::updateClusters(*x, after, sfi::ClusteringOptions{});
      }
      const sfi::LibraryFreeSpace known(lib);
      remembered += sfi::updateViewpoints(with, known, o, -1e3, 1e3, sfi::viewingElevationLimit(lib), &failures).remembered;
      EXPECT_EQ(sfi::updateViewpoints(without, known, o, -1e3, 1e3, sfi::viewingElevationLimit(lib)).remembered, 0u);
      ASSERT_TRUE(with == without) << "scene " << s << ", after polytope " << r.sequence;
      for (const auto& c : without.clusters) {
        const bool has = std::any_of(without.viewpoints.begin(), without.viewpoints.end(), [&](const auto& v) { return v.cluster == c.id; });
        const bool failed = std::find(failed_before.begin(), failed_before.end(), c) != failed_before.end();
        recovered += has && failed;
      }
      failed_before.clear();
      for (const auto& c : without.clusters)
        if (std::none_of(without.viewpoints.begin(), without.viewpoints.end(), [&](const auto& v) { return v.cluster == c.id; }))
          failed_before.push_back(c);
      before = after;
      ++steps;
    }
  }
  EXPECT_GT(remembered, 0u);
  EXPECT_GT(recovered, 0u);
  RecordProperty("remembered_searches", std::to_string(remembered));
  RecordProperty("failed_then_found", std::to_string(recovered));
  std::printf("failed searches remembered: %zu; clusters that failed and later found a viewpoint: %zu (%zu scans)\n", remembered,
              recovered, steps);
}

TEST(Viewpoints, SuperViewpointsPartitionTheClustersWithViewpoints) {
  const auto& sc = test::scenes()[1];
  auto c = viewpointCase(sc, 91);
  const sfi::LibraryFreeSpace known(c.lib);
  sfi::ViewpointOptions o;
  o.svp_radius = 2.5;
  sfi::updateViewpoints(c.sfi, known, o, -1e3, 1e3, sfi::viewingElevationLimit(c.lib));
  ASSERT_FALSE(c.sfi.viewpoints.empty());
  std::map<std::uint32_t, std::uint32_t> count;
  for (const auto& v : c.sfi.viewpoints) ++count[v.super_viewpoint];
  std::uint32_t total = 0;
  for (const auto& s : c.sfi.super_viewpoints) {
    EXPECT_EQ(count[s.id], s.clusters);
    total += s.clusters;
    for (const auto& v : c.sfi.viewpoints)
      if (v.super_viewpoint == s.id) {
        EXPECT_LE((v.position - s.position).norm(), o.svp_radius + 1e-12);
      }
  }
  EXPECT_EQ(total, c.sfi.viewpoints.size());
  EXPECT_EQ(count.size(), c.sfi.super_viewpoints.size());
  EXPECT_LT(c.sfi.super_viewpoints.size(), c.sfi.viewpoints.size());
}

// The grid grouping against the plain quadratic rule: seeds in (x, y, z, cluster) order, each
// taking every ungrouped viewpoint within the radius, its area the sum of theirs in that order.
// Random positions, then positions on a lattice of half metres (distances of exactly the radius,
// points on the grid's cell boundaries); viewpoints in cluster order and shuffled; some clusters
// missing (area 0).
TEST(Viewpoints, SuperViewpointGroupingEqualsTheQuadraticRule) {
  for (const bool lattice : {false, true})
    for (const bool shuffled : {false, true}) {
      std::mt19937_64 rng(12);
      std::uniform_real_distribution<double> u(0, 20);
      std::vector<formats::ViewpointRecord> v(600);
      std::vector<formats::ClusterRecord> clusters;
      for (std::uint32_t i = 0; i < v.size(); ++i) {
        v[i].cluster = i;
        v[i].position = lattice ? Vec3(std::floor(u(rng)) / 2, std::floor(u(rng)) / 2, std::floor(u(rng) / 10) / 2)
                                : Vec3(u(rng), u(rng), u(rng) / 10);
        v[i].direction = {float(i), 0.f, 1.f};
        formats::ClusterRecord c;
        c.id = i;
        c.area = float(u(rng));
        if (i % 13 != 5) clusters.push_back(c);
      }
      if (shuffled) std::shuffle(v.begin(), v.end(), rng);
      for (const double radius : {0.0, 0.5, 0.7, 2.5, 30.0}) {
        auto grid = v;
        const auto svp = sfi::groupSuperViewpoints(grid, clusters, radius);
        auto ref = v;
        std::vector<std::size_t> order(ref.size());
        std::iota(order.begin(), order.end(), std::size_t(0));
        std::sort(order.begin(), order.end(), [&](auto a, auto b) {
          return std::make_tuple(ref[a].position.x(), ref[a].position.y(), ref[a].position.z(), ref[a].cluster) <
                 std::make_tuple(ref[b].position.x(), ref[b].position.y(), ref[b].position.z(), ref[b].cluster);
        });
        for (auto& x : ref) x.super_viewpoint = formats::kNoId;
        std::vector<formats::SuperViewpointRecord> want;
        for (auto a : order) {
          if (ref[a].super_viewpoint != formats::kNoId) continue;
          formats::SuperViewpointRecord s;
          s.id = std::uint32_t(want.size());
          s.position = ref[a].position;
          s.direction = ref[a].direction;
          for (auto b : order)
            if (ref[b].super_viewpoint == formats::kNoId && (ref[b].position - ref[a].position).norm() <= radius) {
              ref[b].super_viewpoint = s.id;
              ++s.clusters;
              for (const auto& c : clusters)
                if (c.id == ref[b].cluster) s.area += c.area;
            }
          want.push_back(s);
        }
        ASSERT_EQ(svp.size(), want.size()) << radius;
        for (std::size_t i = 0; i < want.size(); ++i) {
          EXPECT_EQ(svp[i].position, want[i].position) << radius;
          EXPECT_EQ(svp[i].direction, want[i].direction) << radius;
          EXPECT_EQ(svp[i].clusters, want[i].clusters) << radius;
          EXPECT_EQ(svp[i].area, want[i].area) << radius;  // the same sum in the same order, bit for bit
        }
        for (std::size_t i = 0; i < v.size(); ++i) EXPECT_EQ(grid[i].super_viewpoint, ref[i].super_viewpoint) << radius;
        if (lattice && radius == 0.5) {
          EXPECT_LT(svp.size(), v.size() / 2);
        }  // the lattice's neighbours at exactly 0.5 m were grouped
      }
    }
}

// --- SFI chunks ------------------------------------------------------------------------------

formats::LibraryFile clusteredFile() {
  auto c = viewpointCase(test::scenes()[0], 101);
  const sfi::LibraryFreeSpace known(c.lib);
  sfi::updateViewpoints(c.sfi, known, sfi::ViewpointOptions{}, -1e3, 1e3, sfi::viewingElevationLimit(c.lib));
  formats::LibraryFile f = c.lib.toFile();
  f.sfi = c.sfi;
  return f;
}

using test::expectRefused;

TEST(SfiChunks, RoundTripAndRefuseInconsistentContent) {
  const auto f = clusteredFile();
  ASSERT_TRUE(f.sfi.has_viewpoints);
  const Bytes b = formats::writeLibraryFile(f);
  const auto back = formats::readLibraryFile(formats::parseContainer(b, "ok.mmm"), "ok.mmm");
  EXPECT_EQ(back.sfi, f.sfi);
  EXPECT_EQ(formats::writeLibraryFile(back), b);

  auto bad = f;
  bad.sfi.cluster_of.pop_back();
  expectRefused(bad, "FCID has");
  bad = f;
  bad.sfi.cluster_of[0] = 999999;
  expectRefused(bad, "which CLST does not hold");
  bad = f;
  bad.sfi.clusters[0].frontiers += 1;
  expectRefused(bad, "declares");
  bad = f;
  bad.sfi.viewpoints[0].super_viewpoint = 999999;
  expectRefused(bad, "which SVPT does not hold");
  bad = f;
  bad.sfi.super_viewpoints[0].clusters += 1;
  expectRefused(bad, "VIEW gives it");
  bad = f;
  bad.sfi.next_cluster_id = 0;
  expectRefused(bad, "next cluster id");
  bad = f;
  std::swap(bad.sfi.clusters[0], bad.sfi.clusters[1]);
  expectRefused(bad, "strictly increasing");
  bad = f;
  bad.sfi.clusters[0].normal = {1, 1, 0};
  expectRefused(bad, "unit vector");
  bad = f;
  bad.sfi.cluster_parameters.k = 0;
  expectRefused(bad, "cluster k");
}

TEST(SfiChunks, HugeCountsRefusedBeforeAllocating) {
  // A library whose CLST, FCID, VIEW or SVPT declares 2^24 - 1 records (within the limit) and
  // holds none: refused with the place named, nothing allocated for them.
  for (const auto type : {formats::kClusterChunk, formats::kClusterOfChunk, formats::kViewpointChunk,
                          formats::kSuperViewpointChunk}) {
    formats::SfiRecords sfi;
    Bytes clst = formats::encodeClusters(sfi), fcid = formats::encodeClusterOf(sfi), view = formats::encodeViewpoints(sfi),
          svpt = formats::encodeSuperViewpoints(sfi);
    Bytes& target = type == formats::kClusterChunk ? clst : type == formats::kClusterOfChunk ? fcid
                    : type == formats::kViewpointChunk ? view : svpt;
    const std::uint32_t n = (1u << 24) - 1;
    std::memcpy(target.data() + target.size() - 4, &n, 4);
    formats::ContainerWriter w(formats::Kind::library);
    w.add(formats::kLibraryHeaderChunk, formats::encodeLibraryHeader({}));
    w.add(formats::kVersionVectorChunk, formats::encodeVersionVector({}));
    w.add(formats::kFrontierChunk, formats::encodeFrontiers({}));
    w.add(formats::kClusterChunk, clst);
    w.add(formats::kClusterOfChunk, fcid);
    w.add(formats::kViewpointChunk, view);
    w.add(formats::kSuperViewpointChunk, svpt);
    const Bytes b = w.finish();
    try {
      formats::readLibraryFile(formats::parseContainer(b, "huge.mmm"), "huge.mmm");
      ADD_FAILURE() << "accepted";
    } catch (const DataError& e) {
      EXPECT_NE(std::string(e.what()).find("declared, only"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace mmm
