#include "map/map_io.hpp"

#include <cstdio>
#include <cstring>

#include "core/error.hpp"
#include "core/file_io.hpp"
#include "map/detail.hpp"

namespace mmm::map {
namespace {
bool startsWith(ByteSpan b, const char* s) {
  const std::size_t n = std::strlen(s);
  return b.size() >= n && std::memcmp(b.data(), s, n) == 0;
}
}  // namespace

namespace detail {
void checkVoxelBudget(const std::string& name, double count, double resolution, const MapLoadOptions& o,
                      const std::string& hint) {
  if (count <= double(o.max_voxels)) return;
  // (A double: the count of a box from a malformed file can exceed any integer type.)
  char needed[32];
  std::snprintf(needed, sizeof needed, "%.4g", count);
  throw DataError(name, std::string("the bounding box needs ") + needed + " voxels at " +
                            std::to_string(resolution) + " m, more than the limit of " + std::to_string(o.max_voxels) +
                            hint);
}
}  // namespace detail

const char* formatName(MapFormat f) {
  switch (f) {
    case MapFormat::octomap_binary: return "octomap-bt";
    case MapFormat::octomap_full: return "octomap-ot";
    case MapFormat::pcd: return "pcd";
    case MapFormat::ply: return "ply";
    case MapFormat::unknown: break;
  }
  return "unknown";
}

MapFormat detectFormat(ByteSpan head, const std::string& path) {
  if (startsWith(head, "# Octomap OcTree binary file")) return MapFormat::octomap_binary;
  if (startsWith(head, "# Octomap OcTree file")) return MapFormat::octomap_full;
  if (startsWith(head, "ply\n") || startsWith(head, "ply\r\n")) return MapFormat::ply;
  if (startsWith(head, "# .PCD") || startsWith(head, "VERSION") || startsWith(head, "FIELDS")) return MapFormat::pcd;
  const std::string ext = extensionOf(path);
  if (ext == ".bt") return MapFormat::octomap_binary;
  if (ext == ".ot") return MapFormat::octomap_full;
  if (ext == ".pcd") return MapFormat::pcd;
  if (ext == ".ply") return MapFormat::ply;
  return MapFormat::unknown;
}

VoxelGrid loadMapBytes(ByteSpan bytes, const std::string& name, const MapLoadOptions& o) {
  if (bytes.empty()) throw DataError(name, 0, "empty file: expected a map");
  switch (detectFormat(bytes, name)) {
    case MapFormat::octomap_binary: return detail::gridFromOctomap(bytes, name, true, o);
    case MapFormat::octomap_full: return detail::gridFromOctomap(bytes, name, false, o);
    case MapFormat::pcd:
    case MapFormat::ply: {
      MapInfo info;
      const auto pts = detail::readPointCloud(bytes, name, detectFormat(bytes, name), info);
      return detail::gridFromPoints(pts, name, o);
    }
    case MapFormat::unknown: break;
  }
  throw DataError(name, 0, "not a map: expected OctoMap .bt/.ot, PCD or PLY");
}

void checkLoadOptions(const MapLoadOptions& o) {
  if (!(o.resolution >= 0.005 && o.resolution <= 10)) throw UsageError("--resolution must be between 0.005 and 10 m");
  if (!(o.inflate >= 0 && o.inflate <= 10)) throw UsageError("--inflate must be between 0 and 10 m");
}

VoxelGrid loadMap(const std::string& path, const MapLoadOptions& o) {
  const Bytes bytes = readInput(path);
  return loadMapBytes(bytes, isStdio(path) ? "<stdin>" : path, o);
}

MapInfo describeMap(ByteSpan bytes, const std::string& name, const MapLoadOptions& o) {
  if (bytes.empty()) throw DataError(name, 0, "empty file: expected a map");
  const MapFormat f = detectFormat(bytes, name);
  switch (f) {
    case MapFormat::octomap_binary: return detail::describeOctomap(bytes, name, true, o);
    case MapFormat::octomap_full: return detail::describeOctomap(bytes, name, false, o);
    case MapFormat::pcd:
    case MapFormat::ply: {
      MapInfo info;
      info.format = f;
      const auto pts = detail::readPointCloud(bytes, name, f, info);
      const VoxelGrid g = detail::gridFromPoints(pts, name, o);
      info.resolution = g.resolution();
      info.voxels_occupied = g.count(Occupancy::occupied);
      info.voxels_free = g.count(Occupancy::free);
      return info;
    }
    case MapFormat::unknown: break;
  }
  throw DataError(name, 0, "not a map: expected OctoMap .bt/.ot, PCD or PLY");
}

}  // namespace mmm::map
