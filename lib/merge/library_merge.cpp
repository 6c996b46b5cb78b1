#include "merge/library_merge.hpp"

#include <algorithm>
#include <map>

#include "core/error.hpp"
#include "frontier/environment_library.hpp"
#include "sfi/super_frontier_information.hpp"
#include "sfi/viewpoints.hpp"

namespace mmm::merge {
namespace {

using formats::LibraryHeader;
using formats::PolytopeRecord;
using formats::VersionVector;

std::string describe(const LibraryHeader& h) { return formats::regionText(h.bounded ? std::optional<Box3>(h.region) : std::nullopt); }
// The header a library in memory would write.
LibraryHeader headerOf(const frontier::EnvironmentLibrary& lib) {
  return formats::LibraryHeader{lib.owner(), bool(lib.region()), lib.region().value_or(Box3{})};
}
bool sameRegion(const LibraryHeader& a, const LibraryHeader& b) {
  return a.bounded == b.bounded && (!a.bounded || (a.region.min == b.region.min && a.region.max == b.region.max));
}
// Every field, as on the wire (the same key with other refinement parameters is another polytope too).
bool samePolytope(const PolytopeRecord& a, const PolytopeRecord& b) { return formats::encodePolytope(a) == formats::encodePolytope(b); }
std::uint64_t key(const PolytopeRecord& p) { return formats::polytopeKey(p.robot, p.sequence); }

// A packet applies when the library holds, from every robot, at least what the packet's peer held
// (or what the sender holds, when that is less): then nothing is missing below what it brings.
bool applies(const VersionVector& held, const formats::PacketFile& p) {
  return std::all_of(p.base.begin(), p.base.end(), [&](const formats::VersionEntry& e) {
    return formats::nextSequence(held, e.robot) >= std::min(e.next_sequence, formats::nextSequence(p.head, e.robot));
  });
}

// The SFI parameters the inputs agree on (those clustered or with viewpoints must agree).
struct SfiParameters {
  std::optional<formats::ClusterParameters> clusters;
  std::optional<formats::ViewpointParameters> viewpoints;
  std::string clusters_from, viewpoints_from;
  void take(const NamedLibrary& l) {
    const auto& s = l.file.sfi;
    if (s.has_clusters) {
      if (clusters && !(*clusters == s.cluster_parameters))
        throw DataError(l.name, "it was clustered with other parameters than " + clusters_from + " (recluster one with mmm-cluster)");
      clusters = s.cluster_parameters;
      if (clusters_from.empty()) clusters_from = l.name;
    }
    if (s.has_viewpoints) {
      auto v = s.viewpoint_parameters;
      v.map_checked = 0;  // a merge checks viewpoints against the merged polytopes, whoever checked them before
      if (viewpoints && !(*viewpoints == v))
        throw DataError(l.name, "its viewpoints were made with other parameters than " + viewpoints_from + "'s");
      viewpoints = v;
      if (viewpoints_from.empty()) viewpoints_from = l.name;
    }
  }
};

// Every polytope offered, once (the same (robot, sequence) must be the same polytope everywhere),
// and the version vector of what is held.
struct Offers {
  explicit Offers(MergeReport& r) : rep(r) {}
  MergeReport& rep;
  std::map<std::uint64_t, std::pair<const PolytopeRecord*, const std::string*>> offered;
  VersionVector versions;

  bool offer(const PolytopeRecord& p, const std::string& name) {
    const auto [it, fresh] = offered.emplace(key(p), std::make_pair(&p, &name));
    if (fresh) return true;
    if (!samePolytope(*it->second.first, p))
      throw DataError(name, "polytope (robot " + std::to_string(p.robot) + ", sequence " + std::to_string(p.sequence) +
                                ") differs from the one with the same robot and sequence in " + *it->second.second);
    ++rep.duplicates;
    return false;
  }

  // Packets in an order their bases allow: each one raises what is held, so the set applied does
  // not depend on the order given. A packet no order reaches is refused (naming `first`, the library).
  void applyPackets(const std::vector<NamedPacket>& packets, const std::string& first) {
    std::vector<const NamedPacket*> pending;
    for (const auto& p : packets) pending.push_back(&p);
    for (bool progress = true; progress && !pending.empty();) {
      progress = false;
      for (auto it = pending.begin(); it != pending.end();) {
        const auto& p = (*it)->packet;
        if (!applies(versions, p)) {
          ++it;
          continue;
        }
        bool fresh = !formats::dominates(versions, p.head);
        for (const auto& q : p.polytopes) fresh = offer(q, (*it)->name) || fresh;
        versions = formats::maxVersions(versions, p.head);
        if (fresh) {
          ++rep.packets_applied;
        } else {
          ++rep.packets_ignored;
          rep.ignored.push_back((*it)->name);
        }
        it = pending.erase(it);
        progress = true;
      }
    }
    if (pending.empty()) return;
    const auto& p = pending.front()->packet;
    for (const auto& e : p.base) {
      const auto need = std::min(e.next_sequence, formats::nextSequence(p.head, e.robot));
      if (formats::nextSequence(versions, e.robot) < need)
        throw DataError(pending.front()->name,
                        "the packet was made for a library holding robot " + std::to_string(e.robot) + "'s polytopes up to sequence " +
                            std::to_string(need) + "; " + first + " and the other inputs hold them only up to " +
                            std::to_string(formats::nextSequence(versions, e.robot)) + " (apply the packets before it first)");
    }
  }
};

// The SFI from scratch (a function of the content alone): clusters as mmm-cluster --full, viewpoints
// in the library's own free space.
formats::SfiRecords freshSfi(const frontier::EnvironmentLibrary& lib, const std::vector<formats::FrontierRecord>& frontiers,
                             const SfiParameters& params) {
  formats::SfiRecords out;
  if (!params.clusters) return out;
  sfi::updateClusters(out, frontiers, *params.clusters);
  if (params.viewpoints) {
    const double z_min = lib.region() ? lib.region()->min.z() : -1e7, z_max = lib.region() ? lib.region()->max.z() : 1e7;
    sfi::updateViewpoints(out, sfi::LibraryFreeSpace(lib), *params.viewpoints, z_min, z_max, sfi::viewingElevationLimit(lib));
  }
  return out;
}

}  // namespace

formats::LibraryFile mergeLibraries(const std::vector<NamedLibrary>& libraries, const std::vector<NamedPacket>& packets,
                                    const MergeOptions& o, MergeReport* report) {
  if (libraries.empty()) throw UsageError("a merge needs at least one library");
  MergeReport rep;
  const NamedLibrary& first = libraries.front();
  const auto mismatch = [&](const std::string& name, const LibraryHeader& h) {
    return DataError(name, "its exploration region (" + describe(h) + ") differs from " + first.name + "'s (" +
                               describe(first.file.header) + "): only libraries of one exploration merge");
  };
  SfiParameters params;
  for (const auto& l : libraries) {
    if (!sameRegion(l.file.header, first.file.header)) throw mismatch(l.name, l.file.header);
    params.take(l);
  }
  for (const auto& p : packets)
    if (!sameRegion(p.packet.sender, first.file.header)) throw mismatch(p.name, p.packet.sender);

  Offers offers(rep);
  for (const auto& l : libraries) {
    for (const auto& p : l.file.polytopes) offers.offer(p, l.name);
    offers.versions = formats::maxVersions(offers.versions, l.file.versions);
  }
  offers.applyPackets(packets, first.name);
  const auto& offered = offers.offered;
  const auto& versions = offers.versions;

  // (A library without frontiers, as mmm-star --layout library writes, gets them computed.)
  rep.changed = offered.size() != first.file.polytopes.size() || versions != first.file.versions || !first.file.has_frontiers;
  formats::LibraryFile out;
  if (!rep.changed) {
    out = first.file;
  } else {
    // Start from the library holding the most (its frontiers are already right) and add the rest:
    // the live set does not depend on the order polytopes arrive in.
    const NamedLibrary* base = &first;
    for (const auto& l : libraries)
      if (l.file.polytopes.size() > base->file.polytopes.size()) base = &l;
    formats::LibraryFile start = base->file;
    start.sfi = {};
    auto lib = frontier::EnvironmentLibrary::fromFile(std::move(start), base->name);
    for (const auto& [k, p] : offered)
      if (!lib.holds(p.first->robot, p.first->sequence)) lib.add(*p.first, *p.second);
    lib.raiseVersions(versions);
    out = lib.toFile();
    out.sfi = freshSfi(lib, out.frontiers, params);
  }
  out.header.owner = o.owner.value_or(first.file.header.owner);
  // The voxel grid, like the owner, is the first library's (else the first another names): it only
  // shapes the packets this library sends.
  out.voxels = first.file.voxels;
  for (const auto& l : libraries)
    if (!out.voxels) out.voxels = l.file.voxels;
  rep.polytopes = out.polytopes.size();
  rep.added = out.polytopes.size() - first.file.polytopes.size();
  rep.frontiers = out.frontiers.size();
  if (report) *report = std::move(rep);
  return out;
}

formats::SfiRecords mergedSfi(const frontier::EnvironmentLibrary& lib, const formats::SfiRecords& sfi, const std::string& name) {
  formats::LibraryFile shell;  // the library's SFI parameters, as mergeLibraries reads them from its file
  shell.sfi = sfi;
  SfiParameters params;
  params.take(NamedLibrary{std::move(shell), name});
  return freshSfi(lib, lib.frontiers(), params);
}

bool sameMergedSfi(const frontier::EnvironmentLibrary& a, const formats::SfiRecords& sa, const frontier::EnvironmentLibrary& b,
                   const formats::SfiRecords& sb) {
  if (!sameRegion(headerOf(a), headerOf(b)) || a.versions() != b.versions() || a.size() != b.size() || sa.has_clusters != sb.has_clusters ||
      sa.has_viewpoints != sb.has_viewpoints || (sa.has_clusters && !(sa.cluster_parameters == sb.cluster_parameters)))
    return false;
  if (sa.has_viewpoints) {
    auto va = sa.viewpoint_parameters, vb = sb.viewpoint_parameters;
    va.map_checked = vb.map_checked = 0;  // (a merge zeroes it)
    if (!(va == vb)) return false;
  }
  // (One (robot, sequence) is one polytope everywhere: the same keys are the same polytopes.)
  for (std::size_t i = 0; i < a.size(); ++i)
    if (!b.holds(a.record(i).robot, a.record(i).sequence)) return false;
  return true;
}

MergeReport applyPackets(frontier::EnvironmentLibrary& lib, formats::SfiRecords& sfi, const std::vector<NamedPacket>& packets,
                         const std::string& name, const BuiltPolytopes& built, bool refresh_sfi) {
  MergeReport rep;
  const LibraryHeader header = headerOf(lib);
  for (const auto& p : packets)
    if (!sameRegion(p.packet.sender, header))
      throw DataError(p.name, "its exploration region (" + describe(p.packet.sender) + ") differs from " + name + "'s (" + describe(header) +
                                  "): only libraries of one exploration merge");
  Offers offers(rep);
  for (std::size_t i = 0; i < lib.size(); ++i) offers.offer(lib.record(i), name);
  offers.versions = lib.versions();
  offers.applyPackets(packets, name);
  rep.changed = offers.offered.size() != lib.size() || offers.versions != lib.versions();
  if (rep.changed) {
    const std::size_t before = lib.size();
    std::vector<std::pair<PolytopeRecord, std::string>> fresh;  // copied: add() may move the records lib holds
    for (const auto& [k, p] : offers.offered)
      if (!lib.holds(p.first->robot, p.first->sequence)) fresh.emplace_back(*p.first, *p.second);
    for (const auto& [p, n] : fresh) lib.add(p, n, built ? built(p) : frontier::BuiltPolytope{});
    lib.raiseVersions(offers.versions);
    if (refresh_sfi) sfi = mergedSfi(lib, sfi, name);
    rep.added = lib.size() - before;
  }
  rep.polytopes = lib.size();
  rep.frontiers = lib.frontierCount();
  return rep;
}

formats::PacketFile makePacket(const formats::LibraryFile& from, const formats::VersionVector& peer, std::uint32_t recipient) {
  formats::PacketFile p;
  p.sender = from.header;
  p.recipient = recipient;
  p.head = from.versions;
  p.base = peer;
  p.voxels = from.voxels;  // the sender's map's grid, when its library names one: ZPVC
  for (const auto& q : from.polytopes)
    if (q.sequence >= formats::nextSequence(peer, q.robot)) p.polytopes.push_back(q);
  std::sort(p.polytopes.begin(), p.polytopes.end(),
            [](const PolytopeRecord& a, const PolytopeRecord& b) { return key(a) < key(b); });
  return p;
}

}  // namespace mmm::merge
