#pragma once
// Frontier clustering (paper III-C; DESIGN.md section 4, "Clustering").
//
// Similarity of two frontier facets F_i, F_j (centres c, unit normals n), as in the paper:
//   d_t = |(c_i - c_j) . n_j|, d_n = |(c_i - c_j) x n_j|, delta_n = |n_i - n_j| / 2,
//   s = w_t d_t + w_n d_n + w_nd delta_n, weight exp(-s^2 / (2 sigma^2)).
// (The paper calls the distance along the normal "tangential"; we keep its names and formulas.)
// s is not symmetric (it uses n_j); the graph uses the mean of s(i, j) and s(j, i).
//
// The graph joins each facet to its k nearest by centre (the union of both directions). Facets are
// split into connected components first (frontiers far apart never share a cluster); each
// component is clustered spectrally: the smallest eigenpairs of its normalised Laplacian
// L = I - D^-1/2 W D^-1/2, the number of clusters from the eigengap, k-means on the row-normalised
// eigenvectors (Ng, Jordan and Weiss). The eigengap is read as a relative jump among the first 11
// eigenvalues: k clusters when lambda_k / lambda_{k-1} is the largest such ratio and at least 3;
// otherwise one cluster. (The eigenvalues of one uniform patch grow steadily with their index, so
// the largest absolute gap would cut a patch that one viewpoint sees into pieces.) A cluster whose
// extent or normal spread breaks the limits is clustered again the same way (at least two parts);
// when the spectrum cannot split it, it is cut geometrically (along its longest axis, or between
// its two most different normals).
//
// The result depends only on the set of facets: they are sorted by (robot, sequence, facet) first.
#include <cstdint>
#include <memory>
#include <vector>

#include <Eigen/Core>

#include "formats/records.hpp"

namespace mmm::sfi {

using FrontierFacet = formats::FrontierRecord;
using ClusteringOptions = formats::ClusterParameters;
inline constexpr std::size_t kMaxNeighbours = 100;  // the largest k (formats: ClusterParameters::k <= 100)

// How the eigenpairs are found: `automatic` is dense up to 200 facets a component, shift-invert
// (CHOLMOD factorisation of L + 1e-3 I, Lanczos in Spectra) above.
enum class Eigensolver { automatic, dense, spectra, shift_invert };

// Symmetric weighted graph over facets 0..n-1 in compressed rows (each edge stored both ways).
struct SimilarityGraph {
  std::vector<std::uint32_t> offsets{0};  // n + 1
  std::vector<std::uint32_t> targets;
  std::vector<double> weights;
  std::size_t size() const { return offsets.size() - 1; }
};

// s(F_i, F_j) of the paper (not symmetric).
double similarityDistance(const FrontierFacet& fi, const FrontierFacet& fj, const ClusteringOptions& o);

// A k-d tree over facet centres (nanoflann, kept out of this header).
class CentreIndex {
 public:
  explicit CentreIndex(const std::vector<FrontierFacet>& facets);
  // The same answers, for queries of facets near `nodes`: the tree holds only the facets within
  // `margin` metres of their bounding box, and a query whose k-th neighbour is not nearer than that
  // subset's edge is answered by a tree of all facets (built then, once). An incremental clustering
  // asks about a few facets of a large library: the local tree costs a fraction of the whole.
  CentreIndex(const std::vector<FrontierFacet>& facets, const std::vector<std::uint32_t>& nodes, double margin = 3.0);
  ~CentreIndex();
  CentreIndex(const CentreIndex&) = delete;
  CentreIndex& operator=(const CentreIndex&) = delete;
  // The k facets nearest to facet i by centre, i itself left out, nearest first, ties by index
  // (every facet at the k-th distance is weighed, so the answer does not depend on the tree); k at
  // most kMaxNeighbours. The second form writes them to `out` and returns how many.
  std::vector<std::uint32_t> nearest(std::uint32_t i, std::size_t k) const;
  std::size_t nearest(std::uint32_t i, std::size_t k, std::uint32_t* out) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The k-nearest-neighbour similarity graph of `facets`, in their order.
SimilarityGraph similarityGraph(const std::vector<FrontierFacet>& facets, const ClusteringOptions& o);
// The same graph's edges between the facets `nodes` only (the subgraph they induce, exactly, at
// the cost of their own neighbour searches); offsets still run over all facets.
SimilarityGraph similaritySubgraph(const std::vector<FrontierFacet>& facets, const CentreIndex& index,
                                   const std::vector<std::uint32_t>& nodes, const ClusteringOptions& o);

// The `count` smallest eigenvalues (ascending) and their eigenvectors (columns) of the normalised
// Laplacian of the subgraph of `g` induced by `nodes` (indices into g, any order; rows follow it).
// The subgraph must have no isolated node. Throws SoftwareError when the sparse solver fails.
struct Spectrum {
  Eigen::VectorXd values;
  Eigen::MatrixXd vectors;
};
Spectrum laplacianSpectrum(const SimilarityGraph& g, const std::vector<std::uint32_t>& nodes, int count,
                           Eigensolver solver = Eigensolver::automatic);

struct ClusteringStats {
  std::size_t components = 0;   // connected components clustered
  std::size_t eigensolves = 0;  // spectra computed
  std::size_t geometric_cuts = 0;  // clusters cut by geometry because the spectrum did not split them
};

// Clusters the facets `nodes` (indices into `facets` and `g`; `facets` in canonical order, as the
// library holds them). Returns one list of facet indices per cluster, each ascending, the clusters
// ordered by their first index.
std::vector<std::vector<std::uint32_t>> clusterNodes(const std::vector<FrontierFacet>& facets, const SimilarityGraph& g,
                                                     const std::vector<std::uint32_t>& nodes, const ClusteringOptions& o,
                                                     Eigensolver solver = Eigensolver::automatic,
                                                     ClusteringStats* stats = nullptr);

// Clusters `facets` (any order): the cluster number of each facet, 0..m-1, numbered by the
// canonical order of their first facet.
std::vector<std::uint32_t> clusterFrontiers(const std::vector<FrontierFacet>& facets, const ClusteringOptions& o,
                                            Eigensolver solver = Eigensolver::automatic,
                                            ClusteringStats* stats = nullptr);

// The statistics of a cluster of `members` (indices into `facets`): centre, normal, area,
// extent, normal spread (formats::ClusterRecord without its id).
formats::ClusterRecord clusterStatistics(const std::vector<FrontierFacet>& facets, const std::vector<std::uint32_t>& members);
// Whether a cluster with these statistics keeps the limits of `o`.
bool withinLimits(const formats::ClusterRecord& c, const ClusteringOptions& o);

}  // namespace mmm::sfi
