#pragma once
// Packets (formats/SPEC.md, "Packets"): what one robot sends another in a meeting. A packet carries
// the polytopes the peer lacks by its version vector, and nothing the peer can recompute (frontiers,
// clusters, viewpoints). Polytopes travel in the packed form: ranges predicted from their
// neighbours in the sampling pattern, residuals as variable-length integers, all deflated (zlib).
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "formats/container.hpp"
#include "formats/records.hpp"

namespace mmm::formats {

inline constexpr ChunkType kPacketHeaderChunk = chunkType("PHDR");
inline constexpr ChunkType kBaseVersionChunk = chunkType("VBAS");
// The packed polytopes: ZPVC (since 1.6) when the sender names the voxel grid its rays were cast in,
// else ZPLY (since 1.4); ZPVX (1.5) is still read and written on request, ZPOL (1.3) still read.
inline constexpr ChunkType kPackedCrossingPolytopesChunk = chunkType("ZPVC");
inline constexpr ChunkType kPackedVoxelPolytopesChunk = chunkType("ZPVX");
inline constexpr ChunkType kPackedPolytopesChunk = chunkType("ZPLY");
inline constexpr ChunkType kPackedPolytopes13Chunk = chunkType("ZPOL");
inline constexpr std::uint32_t kMaxPacketPolytopes = 1u << 24;

// Version vectors as sets of what is held: entry lookup, element-wise maximum, and comparison.
std::uint32_t nextSequence(const VersionVector& v, std::uint32_t robot);  // 0 when the robot is absent
VersionVector maxVersions(const VersionVector& a, const VersionVector& b);
bool dominates(const VersionVector& a, const VersionVector& b);  // a >= b entry by entry

struct PacketFile {
  LibraryHeader sender;          // the sending library's owner and region (LHDR)
  std::uint32_t recipient = kNoId;  // the peer it was made for, kNoId when made for a bare version vector
  VersionVector head;            // what the sender holds (VVEC)
  VersionVector base;            // what the peer held when the packet was made (VBAS)
  // Every polytope of the sender whose sequence is at or above the base's entry for its robot,
  // sorted by (robot, sequence).
  std::vector<PolytopeRecord> polytopes;
  // The sender's voxel grid: written as ZPVC when given, else ZPLY (read back from ZPVC and ZPVX).
  std::optional<VoxelFaces> voxels;
  // The packed polytopes' chunk type to write when not the default above (ZPVX with `voxels`, for a
  // peer that reads 1.5); what it was, when read.
  std::optional<ChunkType> layout;
  std::vector<std::string> skipped;
};

// The packed polytopes (a ZPLY payload, or ZPVC's with `voxels`; `layout` kPackedVoxelPolytopesChunk
// writes 1.5's ZPVX, for a peer that reads no ZPVC), and back from any layout (`layout`: the chunk
// type; a ZPVC or ZPVX payload's grid is returned in `voxels` when given).
// unpackPolytopes checks every polytope as decodePolytope does; `file` and `offset` (of the payload)
// name the place of an error.
Bytes packPolytopes(const std::vector<PolytopeRecord>& polytopes, const std::optional<VoxelFaces>& voxels = std::nullopt,
                    std::optional<ChunkType> layout = std::nullopt);
std::vector<PolytopeRecord> unpackPolytopes(ByteSpan payload, const std::string& file, std::uint64_t offset,
                                            ChunkType layout = kPackedPolytopesChunk, std::optional<VoxelFaces>* voxels = nullptr);

// How many of p's refinement rays (the first of p.extra) ZPLY finds again by replaying the
// refinement rule, rather than naming their parents (SPEC.md, "Packets"): all of a castPolytope
// record's but its safety rays. For tests and benchmarks.
std::uint32_t raysFoundByRefinementRule(const PolytopeRecord& p);

// ZPVC's values of ray `ray` of p on `grid` (SPEC.md, "ZPVC"): the ranges at which it crosses a voxel
// boundary, within its full length, and that full length for a free ray; ascending, or descending,
// as the coder walks them. For tests.
std::vector<std::int64_t> crossingValues(const PolytopeRecord& p, const VoxelFaces& grid, std::uint32_t ray, bool descending = false);

Bytes writePacketFile(const PacketFile& p);
// Also checks the packet's integrity: polytopes unique, each within [base, head) of its robot.
PacketFile readPacketFile(const Container& c, const std::string& file);

}  // namespace mmm::formats
