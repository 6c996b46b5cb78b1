#pragma once
// Internal to lib/map: the backends, each in its own translation unit so that OctoMap and PCL
// headers stay out of everything else.
#include <string>
#include <vector>

#include "map/map_io.hpp"

namespace mmm::map::detail {

// Refuses, before allocating, a grid of `count` voxels over the options' limit (exit 65).
// `hint` ends the message (how the user can get a smaller grid), or is empty.
void checkVoxelBudget(const std::string& name, double count, double resolution, const MapLoadOptions& o,
                      const std::string& hint = "");

VoxelGrid gridFromOctomap(ByteSpan bytes, const std::string& name, bool binary, const MapLoadOptions& o);
MapInfo describeOctomap(ByteSpan bytes, const std::string& name, bool binary, const MapLoadOptions& o);

// Reads x, y, z of every point; fills `info` (encoding, fields, counts, bounds).
std::vector<Eigen::Vector3f> readPointCloud(ByteSpan bytes, const std::string& name, MapFormat f, MapInfo& info);

VoxelGrid gridFromPoints(const std::vector<Eigen::Vector3f>& pts, const std::string& name, const MapLoadOptions& o);

}  // namespace mmm::map::detail
