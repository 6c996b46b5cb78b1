#pragma once
// Reading maps into the VoxelGrid, describing them for mmm-info, and writing worlds.
// Formats: OctoMap .bt (binary) and .ot (full), point clouds .pcd (every PCD encoding) and .ply.
// Point clouds are ground-truth worlds: a voxel holding a point is occupied, every other voxel in
// the cloud's bounding box is free. Input "-" is stdin; the format is recognised by content first,
// by extension second.
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/bytes.hpp"
#include "map/voxel_grid.hpp"

namespace mmm::map {

enum class MapFormat { octomap_binary, octomap_full, pcd, ply, unknown };
const char* formatName(MapFormat f);
MapFormat detectFormat(ByteSpan head, const std::string& path);

struct MapLoadOptions {
  double resolution = 0.1;  // voxel size for point clouds (OctoMap trees keep their own)
  double inflate = 0.0;     // grow obstacles by this radius, metres
  std::size_t max_voxels = std::size_t(1) << 31;  // refuse grids larger than this (memory)
};

// Throws Error(no_input) when the file cannot be opened and DataError (exit 65) when it is not a
// readable map, naming the file and, where known, the byte offset.
VoxelGrid loadMap(const std::string& path, const MapLoadOptions& options = {});
// Checks the options a tool takes for loading (--resolution in [0.005, 10] m, --inflate in [0, 10] m);
// throws UsageError naming the option.
void checkLoadOptions(const MapLoadOptions& options);
VoxelGrid loadMapBytes(ByteSpan bytes, const std::string& name, const MapLoadOptions& options = {});

struct MapInfo {
  MapFormat format = MapFormat::unknown;
  std::string encoding;        // PCD: ascii, binary, binary_compressed; PLY: its format line; OctoMap: tree id
  double resolution = 0.0;     // the tree's, or the voxelisation's for clouds
  Box3 bounds;                 // of known space (trees) or of the points (clouds)
  std::size_t points = 0;      // clouds: points read (finite ones)
  std::size_t nan_points = 0;  // clouds: non-finite points skipped
  std::vector<std::string> fields;
  std::size_t nodes = 0, occupied_leaves = 0, free_leaves = 0;  // trees
  std::size_t voxels_occupied = 0, voxels_free = 0;             // the VoxelGrid built from it
};
MapInfo describeMap(ByteSpan bytes, const std::string& name, const MapLoadOptions& options = {});

// Writers for mmm-world. The .bt writer emits OctoMap's binary stream straight from the grid
// (unknown voxels are absent, uniform blocks pruned), as OctoMap's own reader expects it.
Bytes writeOctomapBinary(const VoxelGrid& grid);
Bytes writePcdBinary(const std::vector<Eigen::Vector3f>& points, const std::string& comment = "");
Bytes writePlyPoints(const std::vector<Eigen::Vector3f>& points, const std::string& comment = "");
// Centres of the occupied voxels, in grid order.
std::vector<Eigen::Vector3f> occupiedCentres(const VoxelGrid& grid);

}  // namespace mmm::map
