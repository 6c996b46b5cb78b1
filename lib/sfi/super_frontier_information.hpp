#pragma once
// The Super Frontier Information of a library (paper III-C, III-D): frontier clusters, their
// viewpoints and the super viewpoints, kept up to date incrementally as the frontier set changes.
//
// The state is formats::SfiRecords, with `cluster_of` parallel to the library's frontiers in
// canonical order. The life cycle:
//   - the frontier set changes (mmm-frontier adds polytopes): reconcile() carries each surviving
//     frontier's cluster across; a cluster that lost a member is dissolved (its other members
//     become unclustered) with its viewpoint; new frontiers are unclustered;
//   - updateClusters() (mmm-cluster) clusters the unclustered frontiers together with the clusters
//     that hold one of their k nearest neighbours (the subgraph of the k-nearest-neighbour graph
//     they induce, exactly as a full clustering would see it); every other cluster keeps its id and members, and a
//     cluster that comes out with exactly the members of one it replaced keeps that id too;
//   - updateViewpoints() (mmm-viewpoint) finds a viewpoint for each cluster that has none (or for
//     all when the parameters changed) and regroups the super viewpoints.
#include <cstdint>
#include <vector>

#include "formats/records.hpp"
#include "sfi/frontier_clustering.hpp"
#include "sfi/viewpoints.hpp"

namespace mmm::sfi {

// After the frontier set changed from `before` to `after` (both canonical; sfi.cluster_of is
// parallel to `before` and becomes parallel to `after`). Returns the number of clusters dissolved.
std::size_t reconcile(formats::SfiRecords& sfi, const std::vector<FrontierFacet>& before,
                      const std::vector<FrontierFacet>& after);

struct ClusterUpdate {
  bool full = false;               // everything clustered anew (no clusters before, or other parameters)
  std::size_t reclustered = 0;     // frontiers clustered in this update
  std::size_t kept = 0;            // clusters untouched
  std::size_t dissolved = 0;       // clusters next to the change (holding a k-nearest neighbour of an unclustered frontier), clustered again
  std::size_t kept_ids = 0;        // of the clusters made, those that got an old id back (same members)
  std::size_t created = 0;         // clusters with a new id
  ClusteringStats stats;
};
// Brings the clusters up to date with `frontiers` (canonical order, as sfi.cluster_of).
ClusterUpdate updateClusters(formats::SfiRecords& sfi, const std::vector<FrontierFacet>& frontiers, const ClusteringOptions& o,
                             Eigensolver solver = Eigensolver::automatic);

struct ViewpointUpdate {
  bool full = false;            // every cluster's viewpoint generated anew
  std::size_t generated = 0;    // clusters whose viewpoint was searched in this update
  std::size_t remembered = 0;   // clusters left without one because their search failed before and nothing changed near them
  std::size_t found = 0;        // of those, with a valid viewpoint
  std::size_t without = 0;      // clusters with no valid viewpoint, after the update
  std::size_t candidates = 0;   // candidates tested
};
// The clusters whose viewpoint search failed, kept between updates by a caller whose free space only
// grows (a robot's own library): a search fails again, candidate for candidate, unless free space
// grew within viewpointReach of the cluster's centre (its candidates' tests are all "is this inside
// some polytope", and polytopes are only added). In 500 s of the 3-robot large run nine tenths of
// all candidates tested were in searches that failed, most of them again and again.
struct ViewpointFailures {
  formats::ViewpointParameters parameters;
  double z_min = 0, z_max = 0, max_elevation = 0;
  std::vector<std::pair<formats::ClusterRecord, std::size_t>> failed;  // the cluster, free.revision() then; by cluster id
};

// Needs sfi.has_clusters. `z_min, z_max`: the height band candidates must stay in; `max_elevation`:
// how far above or below the horizontal a viewpoint may see its cluster's centre (radians; a
// library's: viewingElevationLimit). A viewpoint held that sees its centre beyond it is searched
// again. `failures`: see ViewpointFailures; the result is the same with it or without.
ViewpointUpdate updateViewpoints(formats::SfiRecords& sfi, const FreeSpace& free, const ViewpointOptions& o, double z_min,
                                 double z_max, double max_elevation, ViewpointFailures* failures = nullptr);

// Drops viewpoints whose cluster is gone and regroups the super viewpoints (after clusters changed).
void refreshSuperViewpoints(formats::SfiRecords& sfi);

}  // namespace mmm::sfi
