#pragma once
// A meeting's merge (paper IV-A; README, mmm-merge): the union of Environment Libraries and packets.
//
// Content: the polytopes (deduplicated by robot id and sequence number), the version vector (the
// element-wise maximum) and the live frontiers (the frontier rule and MeshTable deletion of
// mmm-frontier, which do not depend on the order polytopes arrive in). The Super Frontier
// Information is a function of the content: clustered and given viewpoints from scratch (viewpoints
// checked against the merged polytopes), so the merged library is what one robot would hold had it
// seen everything itself and clustered it with `mmm-cluster --full`, and every host computes the same.
//
// When the inputs add nothing to the first library, the result is that library unchanged (its
// clusters and viewpoints included): a replayed packet or a meeting with nothing new leaves it as
// it was. Hence merge(A, A) = A; commutativity and associativity hold for the content always,
// and for the whole file when the inputs are merge results (their SFI is already the function of their content).
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "formats/packet.hpp"
#include "formats/records.hpp"

namespace mmm::frontier {
class EnvironmentLibrary;
struct BuiltPolytope;
}  // namespace mmm::frontier
namespace mmm::freespace { struct StarConvexPolytope; }

namespace mmm::merge {

struct NamedLibrary {
  formats::LibraryFile file;
  std::string name;  // for messages
};
struct NamedPacket {
  formats::PacketFile packet;
  std::string name;
};

struct MergeOptions {
  std::optional<std::uint32_t> owner;  // of the result; default: the first library's owner
};

struct MergeReport {
  bool changed = false;           // the content differs from the first library's
  std::size_t polytopes = 0;      // in the result
  std::size_t added = 0;          // polytopes the first library did not hold
  std::size_t duplicates = 0;     // polytopes offered more than once (held already, or repeated)
  std::size_t frontiers = 0;
  std::size_t packets_applied = 0;
  std::size_t packets_ignored = 0;  // replays: nothing the library lacked
  std::vector<std::string> ignored;  // names of the packets ignored
};

// Merges `libraries` (at least one; the first is the one packets apply to) and `packets`. Packets
// apply in an order that respects their bases (any order given works); a packet whose base the
// union does not reach (it was made for a library holding more) is refused, as are inputs whose
// regions or SFI parameters disagree: DataError naming the input, and nothing is returned.
formats::LibraryFile mergeLibraries(const std::vector<NamedLibrary>& libraries, const std::vector<NamedPacket>& packets,
                                    const MergeOptions& o = {}, MergeReport* report = nullptr);

// The same as mergeLibraries({the library lib and sfi make}, packets), applied in place to a library
// already in memory (the simulator's robots): the polytopes it has built are kept, so the cost follows
// what the packets bring. `lib` and `sfi` are left as they were when it throws.
//
// `built`, when given, may return for a record a polytope already built from it elsewhere, with its
// MeshTable (another library in memory: the simulator's robots), shared instead of rebuilt; it must
// be what freespace::buildPolytope makes of that record (every reader rebuilds the same polytope bit
// for bit), and is used only when its record equals the packet's.
//
// `refresh_sfi` false leaves `sfi` as it was, for a caller that refreshes it itself (mergedSfi): once
// for several libraries of the same content.
using BuiltPolytopes = std::function<frontier::BuiltPolytope(const formats::PolytopeRecord&)>;
MergeReport applyPackets(frontier::EnvironmentLibrary& lib, formats::SfiRecords& sfi, const std::vector<NamedPacket>& packets,
                         const std::string& name, const BuiltPolytopes& built = {}, bool refresh_sfi = true);

// The SFI a merge leaves on `lib`: recomputed from its frontiers alone (a function of the content, not
// of the order things were seen in), with the clustering and viewpoint parameters `sfi` records; none
// when `sfi` has none. What applyPackets does when a packet brings something.
formats::SfiRecords mergedSfi(const frontier::EnvironmentLibrary& lib, const formats::SfiRecords& sfi, const std::string& name);
// Whether mergedSfi(a, sa) and mergedSfi(b, sb) are bound to be equal: the same region, versions and
// polytopes (so the same frontiers, whatever the order), and the same SFI parameters.
bool sameMergedSfi(const frontier::EnvironmentLibrary& a, const formats::SfiRecords& sa, const frontier::EnvironmentLibrary& b,
                   const formats::SfiRecords& sb);

// What the library `from` sends a peer that holds `peer` (its version vector): every polytope at or
// above the peer's entry for its robot, with the voxel grid `from` names (VGRD; packed as ZPVC), if
// any. `recipient`: the peer's robot id, when known.
formats::PacketFile makePacket(const formats::LibraryFile& from, const formats::VersionVector& peer,
                               std::uint32_t recipient = formats::kNoId);

}  // namespace mmm::merge
