#include "sfi/frontier_clustering.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>

#include <Eigen/CholmodSupport>
#include <Eigen/Eigenvalues>
#include <Eigen/SparseCore>
#include <Spectra/MatOp/SparseSymMatProd.h>
#include <Spectra/SymEigsShiftSolver.h>
#include <Spectra/SymEigsSolver.h>
// nanoflann 1.4 trips GCC 12's -Wmaybe-uninitialized in its own bounding-box code.
#pragma GCC diagnostic push
#if !defined(__clang__)  // (Clang, for the fuzzers, has no such warning and warns of the unknown name)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#include <nanoflann.hpp>
#pragma GCC diagnostic pop

#include "core/error.hpp"

namespace mmm::sfi {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kMaxClustersPerSolve = 10;    // eigengap searched among the first 11 eigenvalues
constexpr std::size_t kDenseLimit = 40;     // automatic: dense eigensolve up to this many facets (measured: BENCHMARKS.md)
constexpr double kShift = -1e-3;            // shift-invert about -1e-3: L + 1e-3 I is positive definite
constexpr double kMinJump = 3.0;            // the eigengap: lambda_k / lambda_{k-1} at least this

using SpMat = Eigen::SparseMatrix<double>;

Vec3 normalOf(const FrontierFacet& f) { return Vec3(f.normal[0], f.normal[1], f.normal[2]); }

// The normalised adjacency D^-1/2 W D^-1/2 of the subgraph induced by `nodes` (rows in that order).
SpMat normalisedAdjacency(const SimilarityGraph& g, const std::vector<std::uint32_t>& nodes) {
  std::vector<std::int32_t> local(g.size(), -1);
  for (std::size_t i = 0; i < nodes.size(); ++i) local[nodes[i]] = std::int32_t(i);
  Eigen::VectorXd degree = Eigen::VectorXd::Zero(Eigen::Index(nodes.size()));
  std::vector<Eigen::Triplet<double>> t;
  for (std::size_t i = 0; i < nodes.size(); ++i)
    for (std::uint32_t e = g.offsets[nodes[i]]; e < g.offsets[nodes[i] + 1]; ++e)
      if (const std::int32_t j = local[g.targets[e]]; j >= 0) {
        t.emplace_back(Eigen::Index(i), j, g.weights[e]);
        degree[Eigen::Index(i)] += g.weights[e];
      }
  for (auto& x : t) x = Eigen::Triplet<double>(x.row(), x.col(), x.value() / std::sqrt(degree[x.row()] * degree[x.col()]));
  SpMat m(Eigen::Index(nodes.size()), Eigen::Index(nodes.size()));
  m.setFromTriplets(t.begin(), t.end());
  return m;
}

// y = (L - sigma I)^-1 x with L = I - A, factorised once by CHOLMOD (Spectra's shift-solve concept).
class CholmodShiftSolve {
 public:
  using Scalar = double;
  // CHOLMOD prints its warnings on stdout, which may be a tool's data stream: silenced.
  explicit CholmodShiftSolve(const SpMat& adjacency) : a_(adjacency) { solver_.cholmod().print = 0; }
  Eigen::Index rows() const { return a_.rows(); }
  Eigen::Index cols() const { return a_.cols(); }
  void set_shift(double sigma) {
    SpMat id(a_.rows(), a_.cols());
    id.setIdentity();
    const SpMat m = (1.0 - sigma) * id - a_;
    solver_.compute(m);
    if (solver_.info() != Eigen::Success) throw Error(ExitCode::software, "CHOLMOD could not factorise the shifted Laplacian");
  }
  void perform_op(const double* x, double* y) const {
    Eigen::Map<Eigen::VectorXd>(y, a_.rows()) = solver_.solve(Eigen::Map<const Eigen::VectorXd>(x, a_.rows()));
  }

 private:
  const SpMat& a_;
  Eigen::CholmodDecomposition<SpMat, Eigen::Lower> solver_;
};

Spectrum sortedSpectrum(Eigen::VectorXd values, Eigen::MatrixXd vectors) {
  std::vector<Eigen::Index> order(std::size_t(values.size()));
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](auto a, auto b) { return values[a] < values[b]; });
  Spectrum s;
  s.values.resize(values.size());
  s.vectors.resize(vectors.rows(), vectors.cols());
  for (std::size_t i = 0; i < order.size(); ++i) {
    s.values[Eigen::Index(i)] = values[order[i]];
    s.vectors.col(Eigen::Index(i)) = vectors.col(order[i]);
  }
  return s;
}

// Deterministic k-means (farthest-point start from row 0, then Lloyd) on the rows of x.
std::vector<int> kMeans(const Eigen::MatrixXd& x, int k) {
  const Eigen::Index n = x.rows();
  Eigen::MatrixXd centres(k, x.cols());
  centres.row(0) = x.row(0);
  Eigen::VectorXd nearest = (x.rowwise() - centres.row(0)).rowwise().squaredNorm();
  for (int c = 1; c < k; ++c) {
    Eigen::Index far = 0;
    nearest.maxCoeff(&far);
    centres.row(c) = x.row(far);
    nearest = nearest.cwiseMin((x.rowwise() - centres.row(c)).rowwise().squaredNorm());
  }
  std::vector<int> label(std::size_t(n), -1);
  for (int iter = 0; iter < 100; ++iter) {
    bool changed = false;
    for (Eigen::Index i = 0; i < n; ++i) {
      Eigen::Index best = 0;
      (centres.rowwise() - x.row(i)).rowwise().squaredNorm().minCoeff(&best);
      if (label[std::size_t(i)] != int(best)) {
        label[std::size_t(i)] = int(best);
        changed = true;
      }
    }
    if (!changed) break;
    Eigen::MatrixXd sum = Eigen::MatrixXd::Zero(k, x.cols());
    Eigen::VectorXd count = Eigen::VectorXd::Zero(k);
    for (Eigen::Index i = 0; i < n; ++i) {
      sum.row(label[std::size_t(i)]) += x.row(i);
      count[label[std::size_t(i)]] += 1;
    }
    for (int c = 0; c < k; ++c)
      if (count[c] > 0) centres.row(c) = sum.row(c) / count[c];
  }
  return label;
}

class Clusterer {
 public:
  Clusterer(const std::vector<FrontierFacet>& f, const SimilarityGraph& g, const ClusteringOptions& o, Eigensolver s,
            ClusteringStats& stats)
      : f_(f), g_(g), o_(o), solver_(s), stats_(stats), mark_(g.size(), 0) {}

  void run(const std::vector<std::uint32_t>& nodes) {
    for (auto& c : components(nodes)) {
      ++stats_.components;
      cluster(std::move(c), 0);
    }
  }
  std::vector<std::vector<std::uint32_t>> take() {
    for (auto& c : out_) std::sort(c.begin(), c.end());
    std::sort(out_.begin(), out_.end());
    return std::move(out_);
  }

 private:
  // Connected components of the subgraph induced by `nodes`, each ascending.
  std::vector<std::vector<std::uint32_t>> components(const std::vector<std::uint32_t>& nodes) {
    ++epoch_;
    for (auto v : nodes) mark_[v] = epoch_;
    std::vector<std::vector<std::uint32_t>> out;
    std::vector<std::uint32_t> stack;
    for (auto start : nodes) {
      if (mark_[start] != epoch_) continue;
      out.emplace_back();
      mark_[start] = epoch_ + 1;
      stack.push_back(start);
      while (!stack.empty()) {
        const auto v = stack.back();
        stack.pop_back();
        out.back().push_back(v);
        for (std::uint32_t e = g_.offsets[v]; e < g_.offsets[v + 1]; ++e)
          if (mark_[g_.targets[e]] == epoch_) {
            mark_[g_.targets[e]] = epoch_ + 1;
            stack.push_back(g_.targets[e]);
          }
      }
      std::sort(out.back().begin(), out.back().end());
    }
    ++epoch_;
    return out;
  }

  bool fits(const std::vector<std::uint32_t>& c) const { return withinLimits(clusterStatistics(f_, c), o_); }

  // One connected set of facets.
  void cluster(std::vector<std::uint32_t> c, int depth) {
    const formats::ClusterRecord st = clusterStatistics(f_, c);
    const bool ok = withinLimits(st, o_);
    if (c.size() == 1 || (ok && c.size() <= 3)) {
      out_.push_back(std::move(c));
      return;
    }
    std::vector<std::vector<std::uint32_t>> parts;
    // Too wide a spread of normals in a cluster small enough: cut by normals first, then let
    // each part find its own structure.
    if (!ok && st.extent <= o_.max_extent && depth < 64) {
      parts = normalCut(c);
      if (parts.size() >= 2) {
        for (auto& p : parts)
          for (auto& q : components(p)) cluster(std::move(q), depth + 1);
        return;
      }
    }
    if (c.size() > 3 && depth < 64) parts = spectralParts(c, !ok);
    if (parts.size() < 2) {
      if (ok) {
        out_.push_back(std::move(c));
        return;
      }
      parts = geometricCut(c);
      ++stats_.geometric_cuts;
    }
    for (auto& p : parts) {
      if (fits(p)) {
        out_.push_back(std::move(p));
        continue;
      }
      for (auto& q : components(p)) cluster(std::move(q), depth + 1);
    }
  }

  // Eigengap clustering of a connected set; with `force`, at least two parts.
  std::vector<std::vector<std::uint32_t>> spectralParts(const std::vector<std::uint32_t>& c, bool force) {
    const int count = int(std::min<std::size_t>(c.size(), kMaxClustersPerSolve + 1));
    Spectrum s;
    try {
      s = laplacianSpectrum(g_, c, count, solver_);
    } catch (const std::exception&) {
      return {};  // no convergence (or Spectra refused the sizes): the caller cuts geometrically
    }
    ++stats_.eigensolves;
    // The eigengap, read as a relative jump: k clusters when the first k eigenvalues are at least
    // kMinJump times smaller than the next (a uniform patch's eigenvalues grow steadily, and an
    // absolute gap would cut it into pieces).
    int k = 1;
    double jump = kMinJump;
    for (int i = 2; i < count; ++i) {
      const double r = s.values[i] / std::max(s.values[i - 1], 1e-12);
      if (r >= jump) {
        jump = r;
        k = i;
      }
    }
    if (k == 1) {
      if (!force) return {};
      k = 2;
    }
    Eigen::MatrixXd x = s.vectors.leftCols(k);
    for (Eigen::Index i = 0; i < x.rows(); ++i) {
      const double len = x.row(i).norm();
      if (len > 0) x.row(i) /= len;
    }
    const auto label = kMeans(x, k);
    std::vector<std::vector<std::uint32_t>> parts(static_cast<std::size_t>(k));
    for (std::size_t i = 0; i < c.size(); ++i) parts[std::size_t(label[i])].push_back(c[i]);
    std::erase_if(parts, [](const auto& p) { return p.empty(); });
    return parts;
  }

  // Two parts by normals (2-means on the unit sphere from the most deviant normal and the mean),
  // which sets stray normals apart instead of halving the patch they sit in.
  std::vector<std::vector<std::uint32_t>> normalCut(const std::vector<std::uint32_t>& c) const {
    const formats::ClusterRecord st = clusterStatistics(f_, c);
    Vec3 mean(st.normal[0], st.normal[1], st.normal[2]);
    std::size_t a = 0;
    for (std::size_t i = 1; i < c.size(); ++i)
      if (normalOf(f_[c[i]]).dot(mean) < normalOf(f_[c[a]]).dot(mean)) a = i;
    Vec3 stray = normalOf(f_[c[a]]);
    std::vector<std::uint8_t> side(c.size(), 0);
    for (int iter = 0; iter < 20; ++iter) {
      bool changed = false;
      Vec3 sum[2] = {Vec3::Zero(), Vec3::Zero()};
      for (std::size_t i = 0; i < c.size(); ++i) {
        const Vec3 n = normalOf(f_[c[i]]);
        const std::uint8_t s = n.dot(stray) > n.dot(mean) ? 1 : 0;
        changed = changed || s != side[i];
        side[i] = s;
        sum[s] += n;
      }
      if (iter > 0 && !changed) break;
      if (sum[0].norm() > 1e-12) mean = sum[0].normalized();
      if (sum[1].norm() > 1e-12) stray = sum[1].normalized();
    }
    std::vector<std::vector<std::uint32_t>> parts(2);
    for (std::size_t i = 0; i < c.size(); ++i) parts[side[i]].push_back(c[i]);
    std::erase_if(parts, [](const auto& p) { return p.empty(); });
    return parts;
  }

  // Two halves at the median along the centres' longest principal axis: always two parts.
  std::vector<std::vector<std::uint32_t>> geometricCut(const std::vector<std::uint32_t>& c) const {
    const formats::ClusterRecord st = clusterStatistics(f_, c);
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (auto i : c) {
      const Vec3 d = f_[i].centre - st.centre;
      cov += d * d.transpose();
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
    const Vec3 axis = es.eigenvectors().col(2);
    std::vector<double> key(c.size());
    for (std::size_t i = 0; i < c.size(); ++i) key[i] = (f_[c[i]].centre - st.centre).dot(axis);
    std::vector<std::uint32_t> order(c.size());
    std::iota(order.begin(), order.end(), 0u);
    std::stable_sort(order.begin(), order.end(), [&](auto x, auto y) { return key[x] < key[y]; });
    std::vector<std::vector<std::uint32_t>> parts(2);
    for (std::size_t i = 0; i < order.size(); ++i) parts[i < order.size() / 2 ? 0 : 1].push_back(c[order[i]]);
    for (auto& p : parts) std::sort(p.begin(), p.end());
    return parts;
  }

  const std::vector<FrontierFacet>& f_;
  const SimilarityGraph& g_;
  const ClusteringOptions& o_;
  Eigensolver solver_;
  ClusteringStats& stats_;
  std::vector<std::uint32_t> mark_;
  std::uint32_t epoch_ = 0;
  std::vector<std::vector<std::uint32_t>> out_;
};

}  // namespace

double similarityDistance(const FrontierFacet& fi, const FrontierFacet& fj, const ClusteringOptions& o) {
  const Vec3 d = fi.centre - fj.centre;
  const Vec3 ni = normalOf(fi), nj = normalOf(fj);
  return o.w_tangential * std::abs(d.dot(nj)) + o.w_normal * d.cross(nj).norm() + o.w_normal_diff * (ni - nj).norm() / 2;
}

namespace {
// The centres of a subset of the facets (`ids`), as nanoflann reads points.
struct SubsetCloud {
  const std::vector<FrontierFacet>& f;
  std::vector<std::uint32_t> ids;
  std::size_t kdtree_get_point_count() const { return ids.size(); }
  double kdtree_get_pt(std::size_t i, std::size_t d) const { return f[ids[i]].centre[d]; }
  template <class B>
  bool kdtree_get_bbox(B&) const { return false; }
};
}  // namespace

struct CentreIndex::Impl {
  using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, SubsetCloud>, SubsetCloud, 3, std::uint32_t>;
  SubsetCloud cloud;
  Tree tree;
  bool whole;
  Vec3 lo, hi;  // the subset: the facets with centres in [lo, hi] (whole: all)
  mutable std::unique_ptr<Impl> all;
  Impl(const std::vector<FrontierFacet>& f, std::vector<std::uint32_t> ids, bool whole_set, const Vec3& l, const Vec3& h)
      : cloud{f, std::move(ids)}, tree(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(10)), whole(whole_set), lo(l), hi(h) {
    tree.buildIndex();
  }
  static std::unique_ptr<Impl> ofAll(const std::vector<FrontierFacet>& f) {
    std::vector<std::uint32_t> ids(f.size());
    std::iota(ids.begin(), ids.end(), 0u);
    return std::make_unique<Impl>(f, std::move(ids), true, Vec3::Zero(), Vec3::Zero());
  }
  const Impl& whole_index() const {
    if (whole) return *this;
    if (!all) all = ofAll(cloud.f);
    return *all;
  }
  // Squared distance from c to the subset box's nearest face (c inside; 0 or less when outside).
  double inner2(const Vec3& c) const {
    double b = 1e300;
    for (int a = 0; a < 3; ++a) b = std::min({b, c[a] - lo[a], hi[a] - c[a]});
    return b > 0 ? b * b : 0.0;
  }
  // Every facet within the (k+1)-th nearest distance of c (which counts i itself), as (squared
  // distance, index); false when this subset cannot be sure of it.
  bool near(const Vec3& c, std::size_t k, std::vector<std::pair<double, std::uint32_t>>& out) const {
    std::array<std::uint32_t, kMaxNeighbours + 1> idx;
    std::array<double, kMaxNeighbours + 1> dist;
    const double q[3] = {c.x(), c.y(), c.z()};
    const std::size_t found = tree.knnSearch(q, k + 1, idx.data(), dist.data());
    if (found == 0 || (!whole && found < k + 1)) return false;
    const double cutoff = dist[found - 1];
    // Points outside the box lie at least its inner distance away: farther than the cutoff, so none is missed.
    if (!whole && !(inner2(c) > cutoff)) return false;
    std::vector<std::pair<std::uint32_t, double>> hits;
    tree.radiusSearch(q, std::nextafter(cutoff, 1e300), hits, nanoflann::SearchParams(32, 0.0f, false));
    out.clear();
    for (const auto& [l, d] : hits) out.push_back({d, cloud.ids[l]});
    return true;
  }
};

CentreIndex::CentreIndex(const std::vector<FrontierFacet>& facets) : impl_(Impl::ofAll(facets)) {}

CentreIndex::CentreIndex(const std::vector<FrontierFacet>& facets, const std::vector<std::uint32_t>& nodes, double margin) {
  if (nodes.empty() || nodes.size() * 4 >= facets.size()) {
    impl_ = Impl::ofAll(facets);
    return;
  }
  Vec3 lo = Vec3::Constant(1e300), hi = Vec3::Constant(-1e300);
  for (auto i : nodes) lo = lo.cwiseMin(facets[i].centre), hi = hi.cwiseMax(facets[i].centre);
  lo.array() -= margin, hi.array() += margin;
  std::vector<std::uint32_t> ids;
  for (std::uint32_t i = 0; i < facets.size(); ++i) {
    const Vec3& c = facets[i].centre;
    if ((c.array() >= lo.array()).all() && (c.array() <= hi.array()).all()) ids.push_back(i);
  }
  impl_ = std::make_unique<Impl>(facets, std::move(ids), false, lo, hi);
}
CentreIndex::~CentreIndex() = default;

std::size_t CentreIndex::nearest(std::uint32_t i, std::size_t k, std::uint32_t* out) const {
  const auto& f = impl_->cloud.f;
  k = std::min({k, f.size() - 1, kMaxNeighbours});
  if (k == 0) return 0;
  thread_local std::vector<std::pair<double, std::uint32_t>> d;
  if (!impl_->near(f[i].centre, k, d)) impl_->whole_index().near(f[i].centre, k, d);
  std::erase_if(d, [&](const auto& e) { return e.second == i; });
  std::sort(d.begin(), d.end());
  const std::size_t m = std::min(d.size(), k);
  for (std::size_t j = 0; j < m; ++j) out[j] = d[j].second;
  return m;
}

std::vector<std::uint32_t> CentreIndex::nearest(std::uint32_t i, std::size_t k) const {
  std::vector<std::uint32_t> out(std::min(k, kMaxNeighbours));
  out.resize(nearest(i, k, out.data()));
  return out;
}

namespace {

// The graph from directed neighbour lists (the union of both directions), weights by the kernel.
// lists[q * k .. q * k + count[q]) are the neighbours of from[q].
SimilarityGraph graphOf(const std::vector<FrontierFacet>& facets, const std::vector<std::uint32_t>& from,
                        const std::vector<std::uint32_t>& lists, const std::vector<std::uint32_t>& count, std::size_t k,
                        const ClusteringOptions& o, const std::vector<std::uint8_t>* keep) {
  const std::size_t n = facets.size();
  SimilarityGraph g;
  g.offsets.assign(n + 1, 0);
  std::vector<std::uint32_t> degree(n, 0);
  auto kept = [&](std::uint32_t t) { return !keep || (*keep)[t]; };
  for (std::size_t q = 0; q < from.size(); ++q)
    for (std::size_t j = 0; j < count[q]; ++j)
      if (const auto t = lists[q * k + j]; kept(t)) ++degree[from[q]], ++degree[t];
  std::vector<std::uint32_t> start(n + 1, 0);
  for (std::size_t i = 0; i < n; ++i) start[i + 1] = start[i] + degree[i];
  std::vector<std::uint32_t> adj(start[n]);
  std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
  for (std::size_t q = 0; q < from.size(); ++q)
    for (std::size_t j = 0; j < count[q]; ++j)
      if (const auto t = lists[q * k + j]; kept(t)) adj[fill[from[q]]++] = t, adj[fill[t]++] = from[q];
  const double two_sigma2 = 2.0 * double(o.sigma) * o.sigma;
  g.targets.reserve(start[n]);
  g.weights.reserve(start[n]);
  for (std::uint32_t i = 0; i < n; ++i) {
    auto* first = adj.data() + start[i];
    auto* last = adj.data() + start[i + 1];
    std::sort(first, last);
    last = std::unique(first, last);
    for (auto* t = first; t != last; ++t) {
      const auto j = *t;
      g.targets.push_back(j);
      const double s = 0.5 * (similarityDistance(facets[i], facets[j], o) + similarityDistance(facets[j], facets[i], o));
      // A floor keeps every kNN edge in the graph: the kernel of two far-apart neighbours underflows.
      g.weights.push_back(std::max(std::exp(-s * s / two_sigma2), 1e-12));
    }
    g.offsets[i + 1] = std::uint32_t(g.targets.size());
  }
  return g;
}

}  // namespace

namespace {

// Neighbour lists of `nodes`, flat (k a node) with their counts.
void neighbourLists(const CentreIndex& index, const std::vector<std::uint32_t>& nodes, std::size_t k,
                    std::vector<std::uint32_t>& lists, std::vector<std::uint32_t>& count) {
  lists.assign(nodes.size() * k, 0);
  count.assign(nodes.size(), 0);
  for (std::size_t q = 0; q < nodes.size(); ++q) count[q] = std::uint32_t(index.nearest(nodes[q], k, lists.data() + q * k));
}

}  // namespace

SimilarityGraph similarityGraph(const std::vector<FrontierFacet>& facets, const ClusteringOptions& o) {
  std::vector<std::uint32_t> all(facets.size());
  std::iota(all.begin(), all.end(), 0u);
  std::vector<std::uint32_t> lists, count(all.size(), 0);
  const std::size_t k = std::min<std::size_t>(o.k, kMaxNeighbours);
  if (facets.size() >= 2) neighbourLists(CentreIndex(facets), all, k, lists, count);
  return graphOf(facets, all, lists, count, k, o, nullptr);
}

SimilarityGraph similaritySubgraph(const std::vector<FrontierFacet>& facets, const CentreIndex& index,
                                   const std::vector<std::uint32_t>& nodes, const ClusteringOptions& o) {
  std::vector<std::uint8_t> keep(facets.size(), 0);
  for (auto i : nodes) keep[i] = 1;
  std::vector<std::uint32_t> lists, count(nodes.size(), 0);
  const std::size_t k = std::min<std::size_t>(o.k, kMaxNeighbours);
  if (facets.size() >= 2) neighbourLists(index, nodes, k, lists, count);
  return graphOf(facets, nodes, lists, count, k, o, &keep);
}

Spectrum laplacianSpectrum(const SimilarityGraph& g, const std::vector<std::uint32_t>& nodes, int count, Eigensolver solver) {
  const Eigen::Index n = Eigen::Index(nodes.size());
  count = std::min<int>(count, int(n));
  const SpMat a = normalisedAdjacency(g, nodes);
  if (solver == Eigensolver::automatic) solver = nodes.size() <= kDenseLimit ? Eigensolver::dense : Eigensolver::shift_invert;
  // Lanczos needs room: fall back to dense for tiny problems.
  if (n <= 2 * count + 1) solver = Eigensolver::dense;
  if (solver == Eigensolver::dense) {
    const Eigen::MatrixXd l = Eigen::MatrixXd::Identity(n, n) - Eigen::MatrixXd(a);
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(l);
    return sortedSpectrum(es.eigenvalues().head(count), es.eigenvectors().leftCols(count));
  }
  const Eigen::Index ncv = std::min<Eigen::Index>(n, std::max<Eigen::Index>(2 * count + 1, 24));
  if (solver == Eigensolver::spectra) {
    // The smallest of L are the largest of A = I - L.
    Spectra::SparseSymMatProd<double> op(a);
    Spectra::SymEigsSolver<Spectra::SparseSymMatProd<double>> es(op, count, ncv);
    es.init();
    es.compute(Spectra::SortRule::LargestAlge, 10000, 1e-10);
    if (es.info() != Spectra::CompInfo::Successful) throw Error(ExitCode::software, "Spectra did not converge");
    return sortedSpectrum((1.0 - es.eigenvalues().array()).matrix(), es.eigenvectors());
  }
  CholmodShiftSolve op(a);
  Spectra::SymEigsShiftSolver<CholmodShiftSolve> es(op, count, ncv, kShift);
  es.init();
  es.compute(Spectra::SortRule::LargestMagn, 1000, 1e-10);
  if (es.info() != Spectra::CompInfo::Successful) throw Error(ExitCode::software, "Spectra (shift-invert) did not converge");
  return sortedSpectrum(es.eigenvalues(), es.eigenvectors());
}

formats::ClusterRecord clusterStatistics(const std::vector<FrontierFacet>& facets, const std::vector<std::uint32_t>& members) {
  formats::ClusterRecord c;
  c.frontiers = std::uint32_t(members.size());
  if (members.empty()) return c;
  Vec3 centre = Vec3::Zero(), normal = Vec3::Zero();
  double area = 0;
  for (auto i : members) {
    centre += facets[i].centre;
    normal += normalOf(facets[i]);
    area += facets[i].area;
  }
  centre /= double(members.size());
  // Opposite normals cancel: fall back to the first member's.
  normal = normal.norm() > 1e-9 ? Vec3(normal.normalized()) : normalOf(facets[members.front()]).normalized();
  double extent = 0, spread = 0;
  for (auto i : members) {
    extent = std::max(extent, (facets[i].centre - centre).norm());
    spread = std::max(spread, std::acos(std::clamp(normalOf(facets[i]).normalized().dot(normal), -1.0, 1.0)));
  }
  c.centre = centre;
  c.normal = {float(normal.x()), float(normal.y()), float(normal.z())};
  c.area = float(area);
  c.extent = float(extent);
  c.normal_spread = float(spread * 180.0 / kPi);
  return c;
}

bool withinLimits(const formats::ClusterRecord& c, const ClusteringOptions& o) {
  return c.extent <= o.max_extent && c.normal_spread <= o.max_normal_spread;
}

std::vector<std::vector<std::uint32_t>> clusterNodes(const std::vector<FrontierFacet>& facets, const SimilarityGraph& g,
                                                     const std::vector<std::uint32_t>& nodes, const ClusteringOptions& o,
                                                     Eigensolver solver, ClusteringStats* stats) {
  ClusteringStats local;
  Clusterer c(facets, g, o, solver, stats ? *stats : local);
  std::vector<std::uint32_t> sorted = nodes;
  std::sort(sorted.begin(), sorted.end());
  c.run(sorted);
  return c.take();
}

std::vector<std::uint32_t> clusterFrontiers(const std::vector<FrontierFacet>& facets, const ClusteringOptions& o,
                                            Eigensolver solver, ClusteringStats* stats) {
  std::vector<std::uint32_t> order(facets.size());
  std::iota(order.begin(), order.end(), 0u);
  std::stable_sort(order.begin(), order.end(), [&](auto a, auto b) { return facets[a] < facets[b]; });
  std::vector<FrontierFacet> sorted;
  sorted.reserve(facets.size());
  for (auto i : order) sorted.push_back(facets[i]);
  const SimilarityGraph g = similarityGraph(sorted, o);
  std::vector<std::uint32_t> all(sorted.size());
  std::iota(all.begin(), all.end(), 0u);
  const auto clusters = clusterNodes(sorted, g, all, o, solver, stats);
  std::vector<std::uint32_t> label(facets.size());
  for (std::size_t c = 0; c < clusters.size(); ++c)
    for (auto i : clusters[c]) label[order[i]] = std::uint32_t(c);
  return label;
}

}  // namespace mmm::sfi
