#include "sfi/super_frontier_information.hpp"

#include <algorithm>
#include <map>
#include <numeric>
#include <set>

namespace mmm::sfi {
namespace {

using formats::clusterIndex;
using formats::kNoId;

// Removes the clusters in `gone` (ids) and their members' assignments.
void dissolve(formats::SfiRecords& sfi, const std::set<std::uint32_t>& gone) {
  if (gone.empty()) return;
  for (auto& id : sfi.cluster_of)
    if (id != kNoId && gone.count(id)) id = kNoId;
  std::erase_if(sfi.clusters, [&](const auto& c) { return gone.count(c.id) != 0; });
}

}  // namespace

void refreshSuperViewpoints(formats::SfiRecords& sfi) {
  if (!sfi.has_viewpoints) return;
  std::erase_if(sfi.viewpoints, [&](const auto& v) { return clusterIndex(sfi.clusters, v.cluster) == sfi.clusters.size(); });
  sfi.super_viewpoints = groupSuperViewpoints(sfi.viewpoints, sfi.clusters, sfi.viewpoint_parameters.svp_radius);
}

std::size_t reconcile(formats::SfiRecords& sfi, const std::vector<FrontierFacet>& before, const std::vector<FrontierFacet>& after) {
  if (!sfi.has_clusters) return 0;
  std::vector<std::uint32_t> next(after.size(), kNoId);
  std::set<std::uint32_t> gone;
  std::size_t j = 0;
  for (std::size_t i = 0; i < before.size(); ++i) {
    while (j < after.size() && after[j] < before[i]) ++j;
    const bool kept = j < after.size() && !(before[i] < after[j]) && after[j] == before[i];
    if (kept)
      next[j] = sfi.cluster_of[i];
    else if (sfi.cluster_of[i] != kNoId)
      gone.insert(sfi.cluster_of[i]);
  }
  sfi.cluster_of = std::move(next);
  dissolve(sfi, gone);
  refreshSuperViewpoints(sfi);
  return gone.size();
}

ClusterUpdate updateClusters(formats::SfiRecords& sfi, const std::vector<FrontierFacet>& frontiers, const ClusteringOptions& o,
                             Eigensolver solver) {
  ClusterUpdate u;
  if (!sfi.has_clusters || sfi.cluster_parameters != o || sfi.cluster_of.size() != frontiers.size()) {
    u.full = true;
    sfi.clusters.clear();
    sfi.cluster_of.assign(frontiers.size(), kNoId);
    if (!sfi.has_clusters) sfi.next_cluster_id = 0;
    sfi.has_clusters = true;
    sfi.cluster_parameters = o;
  }
  std::vector<std::uint32_t> todo;
  for (std::uint32_t i = 0; i < frontiers.size(); ++i)
    if (sfi.cluster_of[i] == kNoId) todo.push_back(i);
  if (todo.empty()) {
    u.kept = sfi.clusters.size();
    refreshSuperViewpoints(sfi);
    return u;
  }
  // Clusters holding one of an unclustered frontier's k nearest neighbours are clustered again
  // with it. Only these frontiers' neighbours are searched (not the whole graph's).
  // (Trees over the facets near the ones asked about: the same neighbours as a tree of all.)
  const CentreIndex index(frontiers, todo);
  std::set<std::uint32_t> touched;
  if (frontiers.size() >= 2)
    for (auto i : todo)
      for (auto j : index.nearest(i, o.k))
        if (const auto id = sfi.cluster_of[j]; id != kNoId) touched.insert(id);
  // Old members, to give an id back to a cluster that comes out the same.
  std::map<std::vector<std::uint32_t>, std::uint32_t> old_members;
  {
    std::map<std::uint32_t, std::vector<std::uint32_t>> members;
    for (std::uint32_t i = 0; i < frontiers.size(); ++i)
      if (sfi.cluster_of[i] != kNoId && touched.count(sfi.cluster_of[i])) members[sfi.cluster_of[i]].push_back(i);
    for (auto& [id, m] : members) old_members.emplace(std::move(m), id);
  }
  std::vector<formats::ClusterRecord> old_records;
  for (const auto& c : sfi.clusters)
    if (touched.count(c.id)) old_records.push_back(c);
  u.dissolved = touched.size();
  dissolve(sfi, touched);
  u.kept = sfi.clusters.size();
  todo.clear();
  for (std::uint32_t i = 0; i < frontiers.size(); ++i)
    if (sfi.cluster_of[i] == kNoId) todo.push_back(i);
  u.reclustered = todo.size();

  const SimilarityGraph g = similaritySubgraph(frontiers, CentreIndex(frontiers, todo), todo, o);
  const auto made = clusterNodes(frontiers, g, todo, o, solver, &u.stats);
  for (const auto& members : made) {
    formats::ClusterRecord c = clusterStatistics(frontiers, members);
    const auto it = old_members.find(members);
    if (it != old_members.end()) {
      c.id = it->second;
      ++u.kept_ids;
    } else {
      c.id = sfi.next_cluster_id++;
      ++u.created;
    }
    for (auto i : members) sfi.cluster_of[i] = c.id;
    sfi.clusters.push_back(c);
  }
  std::sort(sfi.clusters.begin(), sfi.clusters.end(), [](const auto& a, const auto& b) { return a.id < b.id; });
  // A cluster that kept its id and members keeps its viewpoint; the rest lose theirs.
  if (sfi.has_viewpoints) {
    std::erase_if(sfi.viewpoints, [&](const auto& v) {
      const std::size_t ci = clusterIndex(sfi.clusters, v.cluster);
      if (ci == sfi.clusters.size()) return true;
      const auto old = std::find_if(old_records.begin(), old_records.end(), [&](const auto& r) { return r.id == v.cluster; });
      return old != old_records.end() && !(*old == sfi.clusters[ci]);
    });
  }
  refreshSuperViewpoints(sfi);
  return u;
}

ViewpointUpdate updateViewpoints(formats::SfiRecords& sfi, const FreeSpace& free, const ViewpointOptions& o, double z_min,
                                 double z_max, double max_elevation, ViewpointFailures* failures) {
  ViewpointUpdate u;
  if (failures && !(failures->parameters == o && failures->z_min == z_min && failures->z_max == z_max &&
                    failures->max_elevation == max_elevation)) {
    *failures = ViewpointFailures{o, z_min, z_max, max_elevation, {}};
  }
  const double reach = viewpointReach(o);
  // The failures of clusters still held (the list and the clusters both by id), for this update.
  std::vector<std::pair<formats::ClusterRecord, std::size_t>> still;
  std::size_t next_failure = 0;
  auto failedBefore = [&](const formats::ClusterRecord& c) -> const std::pair<formats::ClusterRecord, std::size_t>* {
    if (!failures) return nullptr;
    auto& f = failures->failed;
    while (next_failure < f.size() && f[next_failure].first.id < c.id) ++next_failure;
    return next_failure < f.size() && f[next_failure].first == c ? &f[next_failure] : nullptr;
  };
  if (!sfi.has_viewpoints || !(sfi.viewpoint_parameters == o)) {
    u.full = true;
    sfi.viewpoints.clear();
    sfi.has_viewpoints = true;
    sfi.viewpoint_parameters = o;
  }
  // Gone with their clusters, or beyond the elevation limit (a library given polytopes of a narrower
  // field of view; 1e-6: the f32 direction's rounding).
  const double max_dz = std::sin(std::min(max_elevation, kAnyElevation)) + 1e-6;
  std::erase_if(sfi.viewpoints, [&](const auto& v) {
    return clusterIndex(sfi.clusters, v.cluster) == sfi.clusters.size() || std::abs(double(v.direction[2])) > max_dz;
  });
  std::vector<formats::ViewpointRecord> out;
  out.reserve(sfi.clusters.size());
  std::size_t have = 0;
  for (const auto& c : sfi.clusters) {
    while (have < sfi.viewpoints.size() && sfi.viewpoints[have].cluster < c.id) ++have;
    if (have < sfi.viewpoints.size() && sfi.viewpoints[have].cluster == c.id) {
      out.push_back(sfi.viewpoints[have]);
      continue;
    }
    if (const auto* f = failedBefore(c); f && !free.grewNear(c.centre, reach, f->second)) {
      ++u.remembered;
      still.push_back(*f);
      continue;
    }
    ++u.generated;
    formats::ViewpointRecord v;
    const std::size_t revision = free.revision();
    if (generateViewpoint(c, free, o, z_min, z_max, max_elevation, v, &u.candidates)) {
      ++u.found;
      out.push_back(v);
    } else {
      still.push_back({c, revision});
    }
  }
  if (failures) failures->failed = std::move(still);
  sfi.viewpoints = std::move(out);
  u.without = sfi.clusters.size() - sfi.viewpoints.size();
  sfi.super_viewpoints = groupSuperViewpoints(sfi.viewpoints, sfi.clusters, o.svp_radius);
  return u;
}

}  // namespace mmm::sfi
