#pragma once
// The plain records carried by mmm chunks (formats/SPEC.md). Higher layers convert their own
// types to and from these; this layer checks bytes, counts and ranges, nothing geometric beyond
// what the spec defines (the ray directions of a sampling pattern).
#include <array>
#include <optional>
#include <cstdint>
#include <string>
#include <tuple>
#include <vector>

#include "core/bytes.hpp"
#include "core/geometry.hpp"
#include "formats/container.hpp"

namespace mmm::formats {

inline constexpr ChunkType kPolytopeChunk = chunkType("POLY");
inline constexpr ChunkType kLibraryHeaderChunk = chunkType("LHDR");
inline constexpr ChunkType kVersionVectorChunk = chunkType("VVEC");
inline constexpr ChunkType kFrontierChunk = chunkType("FRNT");
inline constexpr ChunkType kClusterChunk = chunkType("CLST");
inline constexpr ChunkType kClusterOfChunk = chunkType("FCID");
inline constexpr ChunkType kViewpointChunk = chunkType("VIEW");
inline constexpr ChunkType kSuperViewpointChunk = chunkType("SVPT");
// The voxel grid a file's polytopes were cast in (since 1.6; polytope files and libraries).
inline constexpr ChunkType kVoxelGridChunk = chunkType("VGRD");

// Limits every reader enforces (a file declaring more is refused before anything is allocated).
inline constexpr std::uint32_t kMaxRays = 1u << 20;
inline constexpr std::uint16_t kMaxRings = 16;
inline constexpr std::uint32_t kMaxVersionEntries = 1u << 16;
inline constexpr std::uint32_t kMaxFrontiers = 1u << 24;  // also bounds clusters, viewpoints, super viewpoints
// "No cluster" / "no super viewpoint" in FCID and VIEW.
inline constexpr std::uint32_t kNoId = 0xFFFFFFFFu;

// How a polytope's rays were laid out: cylindrical sample points around the origin (SPEC.md,
// "Sampling pattern"). Angles in degrees except yaw (radians); heights absolute, metres.
struct SamplingPattern {
  float range = 10.0f;   // R_sensor, radius of the outer ring
  float yaw = 0.0f;      // centre of the horizontal field of view, radians
  float fov_h = 360.0f;  // horizontal field of view, degrees, (0, 360]
  float fov_v = 30.0f;   // vertical field of view, degrees, [0, 180)
  float z_min = -1e3f;   // height band, absolute z
  float z_max = 1e3f;
  std::uint16_t rings = 3;  // ring radii range, range/2, range/4, ...
  std::uint16_t rays_h = 64;
  std::uint16_t rays_v = 8;
  float refine_distance = 2.0f;  // what the producer used; the decoder does not need them
  float refine_angle = 30.0f;
  std::uint32_t baseRays() const { return std::uint32_t(rings) * rays_h * rays_v; }
  bool operator==(const SamplingPattern&) const = default;
};

// A polytope's identity, (robot, sequence), as one sortable number: robot << 32 | sequence.
inline std::uint64_t polytopeKey(std::uint32_t robot, std::uint32_t sequence) { return std::uint64_t(robot) << 32 | sequence; }

struct PolytopeRecord {
  std::uint32_t robot = 0;
  std::uint32_t sequence = 0;
  double stamp = 0.0;
  Vec3 origin = Vec3::Zero();
  SamplingPattern pattern;
  float quantum = 0.01f;  // metres per range unit
  // Refinement rays, appended after the base rays: each is the mid-point of two earlier rays'
  // sample offsets, given by their indices.
  std::vector<std::array<std::uint32_t, 2>> extra;
  std::vector<std::uint16_t> range;   // per ray, in units of `quantum`
  std::vector<std::uint8_t> obstacle; // per ray: 1 when the ray stopped at an occupied voxel

  std::uint32_t rayCount() const { return pattern.baseRays() + static_cast<std::uint32_t>(extra.size()); }
  bool operator==(const PolytopeRecord&) const = default;
};

// Sample offsets (from the origin, metres) of every ray of `rec`, in ray order; a ray's direction
// is its offset normalised. Throws DataError (naming `file` and `offset`) when the pattern is
// degenerate for this origin.
std::vector<Vec3> sampleOffsets(const PolytopeRecord& rec, const std::string& file = "<record>",
                                std::uint64_t offset = 0);
// Maximum length of a ray of direction `dir` (unit): to the boundary of the sensor region, the
// cylinder of radius `range` cut by the band (SPEC.md, "Sampling pattern").
double maxRayLength(const PolytopeRecord& rec, const Vec3& dir);
// A lower bound of maxRayLength without its hypot, for callers that only need to know whether a
// length falls short of it: the horizontal reach is at least `range` (less a margin for hypot's last
// bit), the band's limit is maxRayLength's own division.
double maxRayLengthLowerBound(const PolytopeRecord& rec, const Vec3& dir);
// Ray end points, origin + direction * range * quantum.
std::vector<Vec3> rayEndPoints(const PolytopeRecord& rec, const std::vector<Vec3>& offsets);

Bytes encodePolytope(const PolytopeRecord& rec);
PolytopeRecord decodePolytope(const Chunk& chunk, const std::string& file);

struct LibraryHeader {
  std::uint32_t owner = 0;  // robot id of the robot whose library this is
  bool bounded = false;     // exploration region given
  Box3 region;              // meaningful when bounded
};
Bytes encodeLibraryHeader(const LibraryHeader& h);
LibraryHeader decodeLibraryHeader(const Chunk& chunk, const std::string& file);

// What a library holds from which robot: for each robot id, one past the highest sequence number.
struct VersionEntry {
  std::uint32_t robot = 0;
  std::uint32_t next_sequence = 0;
  bool operator==(const VersionEntry&) const = default;
};
using VersionVector = std::vector<VersionEntry>;  // sorted by robot, no duplicates
Bytes encodeVersionVector(const VersionVector& v);
VersionVector decodeVersionVector(const Chunk& chunk, const std::string& file);

// A live frontier facet of a library (paper III-B): a facet of the polytope (robot, sequence), by its
// index in that polytope's canonical facet list, with what the later stages need without
// rebuilding the polytope: its centre, its unit normal toward the polytope's origin, its area.
struct FrontierRecord {
  std::uint32_t robot = 0;
  std::uint32_t sequence = 0;
  std::uint32_t facet = 0;
  Vec3 centre = Vec3::Zero();                  // f64 on disk: deletion tests it exactly
  std::array<float, 3> normal{0.f, 0.f, 1.f};  // f32 on disk
  float area = 0.f;
  bool operator==(const FrontierRecord&) const = default;
  // The canonical order: by polytope, then facet.
  bool operator<(const FrontierRecord& o) const {
    return std::tie(robot, sequence, facet) < std::tie(o.robot, o.sequence, o.facet);
  }
};
inline constexpr std::size_t kFrontierRecordBytes = 52;
// Records strictly increasing in the canonical order.
Bytes encodeFrontiers(const std::vector<FrontierRecord>& f);
std::vector<FrontierRecord> decodeFrontiers(const Chunk& chunk, const std::string& file);

// Super Frontier Information (paper III-C, III-D; format 1.2). What the clustering was run with: a
// library clustered with other parameters is clustered again from scratch.
struct ClusterParameters {
  std::uint32_t k = 10;              // neighbours per facet in the similarity graph
  float sigma = 4.47213595f;         // Gaussian kernel width (sigma^2 = 20, as in public code)
  float w_tangential = 1.0f;         // weight of d_t = |(c_i - c_j) . n_j|
  float w_normal = 1.0f;             // weight of d_n = |(c_i - c_j) x n_j|
  float w_normal_diff = 10.0f;       // weight of delta_n = |n_i - n_j| / 2
  float max_extent = 2.0f;           // largest distance from a member's centre to the cluster centre, m
  float max_normal_spread = 45.0f;   // largest angle between a member's normal and the cluster normal, degrees
  bool operator==(const ClusterParameters&) const = default;
};
// A frontier cluster FC_i: its members are the frontiers whose FCID entry is `id`.
struct ClusterRecord {
  std::uint32_t id = 0;
  std::uint32_t frontiers = 0;                 // members, >= 1
  Vec3 centre = Vec3::Zero();                  // C_i: mean of the members' centres
  std::array<float, 3> normal{0.f, 0.f, 1.f};  // N_i: mean of the members' normals, normalised
  float area = 0.f;                            // sum of the members' areas, m^2
  float extent = 0.f;                          // largest |c_j - C_i|, m
  float normal_spread = 0.f;                   // largest angle(n_j, N_i), degrees
  bool operator==(const ClusterRecord&) const = default;
};
struct ViewpointParameters {
  float r_min = 1.5f, r_max = 2.5f, r_opt = 2.0f;  // candidate distances from the cluster centre, m
  float w_theta = 1.0f, w_r = 1.0f;                // weights of the angle error (rad) and distance error (m)
  float clearance = 0.3f;                          // free radius around a viewpoint, m
  float svp_radius = 3.0f;                         // super viewpoint sphere radius, m
  std::uint32_t map_checked = 0;                   // 1: validity was decided by a map, 0: by the library alone
  bool operator==(const ViewpointParameters&) const = default;
};
// The viewpoint VP_i of cluster `cluster`.
struct ViewpointRecord {
  std::uint32_t cluster = 0;
  std::uint32_t super_viewpoint = 0;              // the id of the super viewpoint it belongs to
  Vec3 position = Vec3::Zero();
  std::array<float, 3> direction{1.f, 0.f, 0.f};  // unit, from the viewpoint toward the cluster centre
  float angle_error = 0.f;                        // d_theta, radians
  float distance = 0.f;                           // |VP_i - C_i|, m
  bool operator==(const ViewpointRecord&) const = default;
};
// A super viewpoint SVP: the viewpoints within the sphere of radius svp_radius around its position.
struct SuperViewpointRecord {
  std::uint32_t id = 0;
  std::uint32_t clusters = 0;                     // member viewpoints (clusters), >= 1
  Vec3 position = Vec3::Zero();                   // the position of its seed viewpoint
  std::array<float, 3> direction{1.f, 0.f, 0.f};  // the seed viewpoint's direction
  float area = 0.f;                               // frontier area of its clusters, m^2
  bool operator==(const SuperViewpointRecord&) const = default;
};
inline constexpr std::size_t kClusterRecordBytes = 56, kViewpointRecordBytes = 52, kSuperViewpointRecordBytes = 48;
struct SfiRecords {
  bool has_clusters = false;  // CLST and FCID present
  ClusterParameters cluster_parameters;
  std::uint32_t next_cluster_id = 0;            // ids are never reused: every new cluster takes the next one
  std::vector<ClusterRecord> clusters;          // ascending id
  std::vector<std::uint32_t> cluster_of;        // per frontier (the library's FRNT order): id or kNoId
  bool has_viewpoints = false;  // VIEW and SVPT present
  ViewpointParameters viewpoint_parameters;
  std::vector<ViewpointRecord> viewpoints;      // ascending cluster id, at most one a cluster
  std::vector<SuperViewpointRecord> super_viewpoints;  // ascending id
  bool operator==(const SfiRecords&) const = default;
};
// The index of cluster `id` in `clusters` (ascending id), or clusters.size() when it is not there.
std::size_t clusterIndex(const std::vector<ClusterRecord>& clusters, std::uint32_t id);

Bytes encodeClusters(const SfiRecords& s);
Bytes encodeClusterOf(const SfiRecords& s);
Bytes encodeViewpoints(const SfiRecords& s);
Bytes encodeSuperViewpoints(const SfiRecords& s);

// The voxel grid of the map a robot's rays were cast in (mmm-star --map): a ray that stopped at a
// voxel entered it through an axis-aligned face on the grid, so a neighbour's face predicts its
// range, and its range is one of the few at which the ray crosses a voxel boundary (SPEC.md,
// "Packets", ZPVX and ZPVC). Only the compression of packets depends on it: any grid, right or
// wrong, decodes to the same polytopes. Stored as VGRD in polytope files and libraries, and in the
// packed polytopes of a packet.
struct VoxelFaces {
  Vec3 origin = Vec3::Zero();  // the minimum corner of voxel (0, 0, 0)
  double resolution = 0.1;     // voxel size, metres: (0, 100] ([1e-4, 100] for ZPVC and VGRD)
  double margin = 0.2;         // how far short of the voxel mmm-star stopped its rays (--margin), metres: [0, 10]
};
inline constexpr std::size_t kVoxelFacesBytes = 40;  // f64 x 3 origin, f64 voxel size, f64 margin
// The 40 bytes of a grid (as VGRD's payload and ZPVC's prefix), and back from where `in` stands: a grid no
// reader can predict with (not finite, origin beyond 1e9 m, voxel size outside (0, 100] m, or below
// 1e-4 m with `crossings`, margin outside [0, 10] m) is an error naming the place.
Bytes encodeVoxelFaces(const VoxelFaces& v);
VoxelFaces decodeVoxelFaces(ByteReader& in, bool crossings);
// The same check for a grid in memory: throws Error(software) naming `what` (a writer's grid), or
// says whether it passes.
void checkVoxelFaces(const VoxelFaces& v, const std::string& what, bool crossings);
bool validVoxelFaces(const VoxelFaces& v, bool crossings);

// A whole polytope file or library file, decoded and checked. Unknown chunk types are skipped
// and listed in `skipped`.
struct PolytopeFile {
  PolytopeRecord polytope;
  std::optional<VoxelFaces> voxels;  // VGRD: the grid its rays were cast in, when the file names it
  std::vector<std::string> skipped;
};
struct LibraryFile {
  LibraryHeader header;
  VersionVector versions;
  std::vector<PolytopeRecord> polytopes;
  std::vector<FrontierRecord> frontiers;  // live frontier facets, canonical order
  // A FRNT chunk was present / is written. Without one (format 1.0, or a library mmm-star wrote)
  // the frontiers have not been computed; EnvironmentLibrary::fromFile computes them.
  bool has_frontiers = false;
  SfiRecords sfi;  // clusters and viewpoints (format 1.2); empty when the file has none
  // VGRD: the voxel grid of the owner's map, its polytopes' rays were cast in (packets use it).
  std::optional<VoxelFaces> voxels;
  std::vector<std::string> skipped;
};
PolytopeFile readPolytopeFile(const Container& c, const std::string& file);
// Also checks the library's integrity: no two polytopes with the same (robot, sequence), each
// polytope's sequence below its robot's version-vector entry, every frontier naming a polytope,
// and the SFI consistent (SPEC.md: every FCID entry names a cluster of CLST, each cluster's member
// count matches, each viewpoint names a cluster and a super viewpoint, each super viewpoint's count).
LibraryFile readLibraryFile(const Container& c, const std::string& file);
// Reads the file `path` ("-": stdin), which must hold exactly one library container.
LibraryFile loadLibraryFile(const std::string& path);
// An exploration region as the tools print it: "x0,y0,z0,x1,y1,z1", or "unbounded".
std::string regionText(const std::optional<Box3>& region);
Bytes writePolytopeFile(const PolytopeRecord& p, const std::optional<VoxelFaces>& voxels = std::nullopt);
Bytes writeLibraryFile(const LibraryFile& lib);

}  // namespace mmm::formats
