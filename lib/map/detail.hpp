#pragma once
// Internal to lib/map: the backends, each in its own translation unit so that OctoMap's headers
// stay out of everything else.
#include <string>
#include <string_view>
#include <vector>

#include "map/map_io.hpp"

namespace mmm::map::detail {

// Refuses, before allocating, a grid of `count` voxels over the options' limit (exit 65).
// `hint` ends the message (how the user can get a smaller grid), or is empty.
void checkVoxelBudget(const std::string& name, double count, double resolution, const MapLoadOptions& o,
                      const std::string& hint = "");

VoxelGrid gridFromOctomap(ByteSpan bytes, const std::string& name, bool binary, const MapLoadOptions& o);
MapInfo describeOctomap(ByteSpan bytes, const std::string& name, bool binary, const MapLoadOptions& o);

// Reads x, y, z of every point; fills `info` (encoding, fields, counts, bounds). Dispatches to:
std::vector<Eigen::Vector3f> readPointCloud(ByteSpan bytes, const std::string& name, MapFormat f, MapInfo& info);
std::vector<Eigen::Vector3f> readPcd(ByteSpan bytes, const std::string& name, MapInfo& info);  // pcd_reader.cpp
std::vector<Eigen::Vector3f> readPly(ByteSpan bytes, const std::string& name, MapInfo& info);  // ply_reader.cpp

// The readers' common parts: a number of a text cloud, read as a float when `size` is 4 and as a
// double otherwise (nan and inf included; false when the token is not all of one number), and a
// point kept (finite, within 1e7 m: then counted in info.points and bounds) or counted as nan.
bool parseCloudNumber(std::string_view token, int size, double& value);
// The next whitespace-separated token of a text cloud at or after `at` (moved past it); empty at the end.
std::string_view nextCloudToken(ByteSpan text, std::size_t& at);
void keepPoint(const Vec3& point, std::vector<Eigen::Vector3f>& points, MapInfo& info);

VoxelGrid gridFromPoints(const std::vector<Eigen::Vector3f>& pts, const std::string& name, const MapLoadOptions& o);

}  // namespace mmm::map::detail
